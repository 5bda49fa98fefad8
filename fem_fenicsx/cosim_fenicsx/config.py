"""The scene's tables this partner owns ([tool], [fem], [coupling.channel]) read once, typed and
ranged, into plain settings; the workpiece's tables are left to the workpiece."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from .errors import InputError
from .scene import NON_NEGATIVE, POSITIVE, Range, Scene

THETA = {"backward_euler": 1.0, "crank_nicolson": 0.5, "forward_euler": 0.0}
OWNED_TABLES = ["tool", "fem", "coupling.channel"]
# Keys fem_solver reads for its own numerics or geometry mesher; accepted, not used here.
FEM_SOLVER_ONLY = ["side", "backend", "solver", "cg_tolerance", "cg_max_iterations", "end_time", "output_interval",
                   "frame_interval", "max_steps"]
MAX_STEPS_PER_WINDOW = 100000  # fem_solver's default of fem.max_steps_per_window
TOOL_GEOMETRY = ["rake_angle", "clearance_angle", "edge_radius", "height", "width", "mesh_size_edge",
                 "mesh_size_far", "mesh_grading", "mesh_cache"]


@dataclass
class Convection:
    groups: list[str]
    coefficient: float  # [W/(m2 K)]
    ambient_temperature: float  # [K]


@dataclass
class Probe:
    name: str
    position: tuple[float, float]  # [m] tool frame


@dataclass
class ChannelSettings:
    endpoint: str | None
    endpoint_named_by_scene: bool
    connect_deadline: float = 10.0  # [s]
    receive_deadline: float = 5.0  # [s]
    heartbeat_interval: float = 0.5  # [s]
    heartbeat_timeout: float = 2.0  # [s]
    max_message_bytes: int = 268435456


@dataclass
class ToolSettings:
    name: str
    mesh_file: str | None
    density: float
    specific_heat: float
    conductivity: float
    initial_temperature: float
    initial_position: tuple[float, float]
    velocity: tuple[float, float]
    scheme: str
    theta: float
    lumped_mass: bool
    time_step: float
    contact_groups: list[str]
    dirichlet_groups: list[str]
    dirichlet_temperature: float
    convection: list[Convection] = field(default_factory=list)
    probes: list[Probe] = field(default_factory=list)
    channel: ChannelSettings | None = None
    max_steps_per_window: int = MAX_STEPS_PER_WINDOW  # a partner's window of more is refused


def read_settings(scene: Scene, mesh_override: str | None = None) -> ToolSettings:
    """`mesh_override` (--mesh FILE) gives the mesh of a scene that describes the tool by geometry."""
    root = scene.section("")
    name = root.string("name", default=os.path.splitext(os.path.basename(scene.file))[0])
    tool = root.section("tool")
    if root.has("cutting"):
        # A cutting scene's keys are derived by the C++ solvers (docs/cutting.md); read as run
        # (with them written out), its [cutting] table is known and not needed here.
        if not tool.has("initial_position"):
            root.fail("cutting", "a [cutting] scene's tool placement, time step and windows are derived "
                      "by sph_solver and fem_solver: give the FEniCSx partner the scene as run "
                      "(launch/cosim writes it to RUN/scene.toml; sph_solver --scene S --check "
                      "--write-scene FILE)")
        root.skip_table("cutting")
    for key in TOOL_GEOMETRY:
        tool.skip(key)
    mesh_file = tool.string("mesh") if tool.has("mesh") else None
    material = tool.section("material")
    density = material.number("density", "kg/m3", POSITIVE)
    specific_heat = material.number("specific_heat", "J/(kg K)", POSITIVE)
    conductivity = material.number("conductivity", "W/(m K)", POSITIVE)
    initial_temperature = tool.number("initial_temperature", "K", POSITIVE, default=300.0)
    initial_position = tool.vector2("initial_position", "m", default=(0.0, 0.0))
    velocity = tool.vector2("velocity", "m/s", default=(0.0, 0.0))

    fem = root.section("fem")
    for key in FEM_SOLVER_ONLY:
        fem.skip(key)
    fem.skip_table("reference")  # fem_solver --reference's own settings ([fem.reference] scheme)
    scheme = fem.string("scheme", default="backward_euler", choices=tuple(THETA))
    mass = fem.string("mass", default="lumped" if scheme == "forward_euler" else "consistent",
                      choices=("consistent", "lumped"))
    if scheme == "forward_euler" and mass != "lumped":
        fem.fail("mass", "forward_euler needs fem.mass = \"lumped\" (an explicit step with a consistent "
                 "mass matrix is a solve)")
    time_step = fem.number("time_step", "s", POSITIVE)
    max_steps_per_window = fem.number("max_steps_per_window", "1", Range(1, 2.0**40), default=MAX_STEPS_PER_WINDOW)
    if max_steps_per_window != int(max_steps_per_window):
        fem.fail("max_steps_per_window", "must be a whole number")
    boundary = fem.section("boundary")
    contact_groups = boundary.group_list("contact", default="rake, edge, flank")
    dirichlet_groups = boundary.group_list("dirichlet", default="")
    dirichlet_temperature = boundary.number("dirichlet_temperature", "K", POSITIVE, default=initial_temperature)
    convection = [Convection(groups=entry.group_list("groups"),
                             coefficient=entry.number("coefficient", "W/(m2 K)", NON_NEGATIVE),
                             ambient_temperature=entry.number("ambient_temperature", "K", POSITIVE))
                  for entry in boundary.tables("convection")]
    for entry in fem.tables("prescribed_contact"):  # standalone runs only: the partner gets its
        for key in ("groups", "conductance", "workpiece_temperature", "friction_flux"):  # contact
            entry.skip(key)  # from the workpiece each window
    probes = [Probe(name=entry.string("name"), position=entry.vector2("position", "m"))
              for entry in fem.tables("probe")]
    names = [probe.name for probe in probes]
    if len(set(names)) != len(names):
        fem.fail("probe", "two probes have the same name")

    coupling = root.section("coupling")
    channel = coupling.section("channel")
    settings_channel = ChannelSettings(
        endpoint=channel.string("endpoint") if channel.has("endpoint") else None,
        endpoint_named_by_scene=channel.has("endpoint"),
        connect_deadline=channel.number("connect_deadline", "s", POSITIVE, default=10.0),
        receive_deadline=channel.number("receive_deadline", "s", POSITIVE, default=5.0),
        heartbeat_interval=channel.number("heartbeat_interval", "s", POSITIVE, default=0.5),
        heartbeat_timeout=channel.number("heartbeat_timeout", "s", POSITIVE, default=2.0),
        max_message_bytes=int(channel.number("max_message_bytes", "B", Range(1024, 2**40), default=268435456)))
    for key in ("curve_secret_key_file", "curve_partner_public_key_file"):
        if channel.has(key):
            channel.fail(key, "CURVE encryption is not supported by the FEniCSx partner: run it over "
                         "ipc:// or loopback tcp:// (fem_solver supports CURVE)")
    scene.check_all_keys_known(OWNED_TABLES)
    if mesh_override is not None:
        mesh_file = mesh_override
    if mesh_file is None:
        raise InputError(f"{scene.file}: tool.mesh: the FEniCSx partner reads the tool from a mesh file "
                         "(tool.mesh = \"file.msh\", MSH 4.1) or from --mesh FILE; this scene describes the "
                         "tool by its geometry only (fem_solver meshes that itself)")
    return ToolSettings(name=name, mesh_file=mesh_file, density=density, specific_heat=specific_heat,
                        conductivity=conductivity, initial_temperature=initial_temperature,
                        initial_position=initial_position, velocity=velocity, scheme=scheme,
                        theta=THETA[scheme], lumped_mass=(mass == "lumped"), time_step=time_step,
                        contact_groups=contact_groups, dirichlet_groups=dirichlet_groups,
                        dirichlet_temperature=dirichlet_temperature, convection=convection, probes=probes,
                        channel=settings_channel, max_steps_per_window=int(max_steps_per_window))
