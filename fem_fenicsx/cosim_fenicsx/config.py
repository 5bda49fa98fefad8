"""The scene's tables this partner owns ([tool], [fem], [coupling.channel]) read once, typed and
ranged, into plain settings; the workpiece's tables are left to the workpiece."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

from .errors import InputError
from .scene import NON_NEGATIVE, POSITIVE, Range, Scene

THETA = {"backward_euler": 1.0, "crank_nicolson": 0.5, "forward_euler": 0.0}
MASS_CHOICES = ("consistent", "lumped")
OWNED_TABLES = ["tool", "fem", "coupling.channel"]
# Keys fem_solver reads for its own numerics or geometry mesher; accepted, not used here.
FEM_SOLVER_ONLY = ["side", "backend", "solver", "cg_tolerance", "cg_max_iterations", "end_time", "output_interval",
                   "frame_interval", "max_steps"]
# The defaults and ranges of the keys this partner reads: fem_solver's (docs/scene_keys.md), so
# that a scene runs the same on either FEM side; tests/reference/test_fenicsx_keys.py compares
# them with `fem_solver --print-keys json`.
CHANNEL_SECONDS = Range(1e-3, 86400.0)
DEFAULTS = {
    "tool.initial_temperature": 300.0,
    "tool.material.density": 15250.0,
    "tool.material.specific_heat": 292.0,
    "tool.material.conductivity": 88.0,
    "fem.scheme": "forward_euler",
    "fem.mass": "lumped",
    "fem.max_steps_per_window": 100000,
    "fem.boundary.contact": "rake, edge, flank",
    "fem.boundary.dirichlet": "top, back",
    "coupling.channel.connect_deadline": 10.0,
    "coupling.channel.receive_deadline": 5.0,
    "coupling.channel.heartbeat_interval": 0.5,
    "coupling.channel.heartbeat_timeout": 2.0,
    "coupling.channel.max_message_bytes": 268435456,
}
RANGES = {
    "tool.initial_temperature": POSITIVE,
    "tool.material.density": POSITIVE,
    "tool.material.specific_heat": POSITIVE,
    "tool.material.conductivity": POSITIVE,
    "fem.time_step": Range(0.0, 1e3, low_inclusive=False),
    "fem.max_steps_per_window": Range(1, 2.0**40),
    "fem.boundary.dirichlet_temperature": POSITIVE,
    "fem.boundary.convection[].coefficient": NON_NEGATIVE,
    "fem.boundary.convection[].ambient_temperature": POSITIVE,
    "coupling.channel.connect_deadline": CHANNEL_SECONDS,
    "coupling.channel.receive_deadline": CHANNEL_SECONDS,
    "coupling.channel.heartbeat_interval": CHANNEL_SECONDS,
    "coupling.channel.heartbeat_timeout": CHANNEL_SECONDS,
    "coupling.channel.max_message_bytes": Range(1024, 2.0**34),
}
# The workpiece's keys that fix the coupling windows both sides agree on (read as sph_solver
# reads them: its declarations' defaults and ranges, compared by test_fenicsx_keys.py).
WINDOW_DEFAULTS = {"coupling.window_steps": 1}
WINDOW_RANGES = {"coupling.window_steps": Range(1, 1000000), "sph.time.max_dt": POSITIVE,
                 "sph.time.end": POSITIVE}
MAX_STEPS_PER_WINDOW = DEFAULTS["fem.max_steps_per_window"]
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
class SceneWindows:
    """The coupling windows of a scene that states them (sph.time.max_dt present): length
    coupling.window_steps x sph.time.max_dt, count sph.time.end / length (fem_solver's rule)."""

    length: float  # [s]
    count: int  # [1]
    steps: int  # coupling.window_steps, for messages


@dataclass
class ChannelSettings:
    endpoint: str | None
    endpoint_named_by_scene: bool
    connect_deadline: float = DEFAULTS["coupling.channel.connect_deadline"]  # [s]
    receive_deadline: float = DEFAULTS["coupling.channel.receive_deadline"]  # [s]
    heartbeat_interval: float = DEFAULTS["coupling.channel.heartbeat_interval"]  # [s]
    heartbeat_timeout: float = DEFAULTS["coupling.channel.heartbeat_timeout"]  # [s]
    max_message_bytes: int = DEFAULTS["coupling.channel.max_message_bytes"]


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
    scene_windows: SceneWindows | None = None  # None: windows bounded by their step count only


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
    def number(section, key: str, unit: str, path: str, **default) -> float:
        return section.number(key, unit, RANGES[path], **default)

    if not tool.has("material"):  # as fem_solver: a tool of unstated material is a scene error
        tool.fail("material", "the tool's material table [tool.material] is missing (density [kg/m3], "
                              "specific_heat [J/(kg K)], conductivity [W/(m K)]; an empty table takes WC/Co "
                              "of PHYSICS.md)")
    material = tool.section("material")
    density = number(material, "density", "kg/m3", "tool.material.density",
                     default=DEFAULTS["tool.material.density"])
    specific_heat = number(material, "specific_heat", "J/(kg K)", "tool.material.specific_heat",
                           default=DEFAULTS["tool.material.specific_heat"])
    conductivity = number(material, "conductivity", "W/(m K)", "tool.material.conductivity",
                          default=DEFAULTS["tool.material.conductivity"])
    initial_temperature = number(tool, "initial_temperature", "K", "tool.initial_temperature",
                                 default=DEFAULTS["tool.initial_temperature"])
    initial_position = tool.vector2("initial_position", "m", default=(0.0, 0.0))
    velocity = tool.vector2("velocity", "m/s", default=(0.0, 0.0))

    fem = root.section("fem")
    for key in FEM_SOLVER_ONLY:
        fem.skip(key)
    fem.skip_table("reference")  # fem_solver --reference's own settings ([fem.reference] scheme)
    scheme = fem.string("scheme", default=DEFAULTS["fem.scheme"], choices=tuple(THETA))
    mass = fem.string("mass", default=DEFAULTS["fem.mass"], choices=MASS_CHOICES)
    if scheme == "forward_euler" and mass != "lumped":
        fem.fail("mass", "forward_euler needs fem.mass = \"lumped\" (an explicit step with a consistent "
                 "mass matrix is a solve)")
    time_step = number(fem, "time_step", "s", "fem.time_step")
    max_steps_per_window = number(fem, "max_steps_per_window", "1", "fem.max_steps_per_window",
                                  default=MAX_STEPS_PER_WINDOW)
    if max_steps_per_window != int(max_steps_per_window):
        fem.fail("max_steps_per_window", "must be a whole number")
    boundary = fem.section("boundary")
    contact_groups = boundary.group_list("contact", default=DEFAULTS["fem.boundary.contact"])
    dirichlet_groups = boundary.group_list("dirichlet", default=DEFAULTS["fem.boundary.dirichlet"])
    dirichlet_temperature = number(boundary, "dirichlet_temperature", "K", "fem.boundary.dirichlet_temperature",
                                   default=initial_temperature)
    convection = [Convection(groups=entry.group_list("groups"),
                             coefficient=number(entry, "coefficient", "W/(m2 K)",
                                                "fem.boundary.convection[].coefficient"),
                             ambient_temperature=number(entry, "ambient_temperature", "K",
                                                        "fem.boundary.convection[].ambient_temperature"))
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
    scene_windows = read_scene_windows(root, coupling)
    channel = coupling.section("channel")
    def channel_number(key: str, unit: str) -> float:
        path = "coupling.channel." + key
        return number(channel, key, unit, path, default=DEFAULTS[path])

    settings_channel = ChannelSettings(
        endpoint=channel.string("endpoint") if channel.has("endpoint") else None,
        endpoint_named_by_scene=channel.has("endpoint"),
        connect_deadline=channel_number("connect_deadline", "s"),
        receive_deadline=channel_number("receive_deadline", "s"),
        heartbeat_interval=channel_number("heartbeat_interval", "s"),
        heartbeat_timeout=channel_number("heartbeat_timeout", "s"),
        max_message_bytes=int(channel_number("max_message_bytes", "B")))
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
                        channel=settings_channel, max_steps_per_window=int(max_steps_per_window),
                        scene_windows=scene_windows)


def read_scene_windows(root, coupling) -> SceneWindows | None:
    """The windows the workpiece will send, when the scene states them (sph.time.max_dt); a scene
    without it (a tool alone, a test's workpiece) bounds them by fem.max_steps_per_window only."""
    steps = coupling.number("window_steps", "1", WINDOW_RANGES["coupling.window_steps"],
                            default=WINDOW_DEFAULTS["coupling.window_steps"])
    if steps != int(steps):
        coupling.fail("window_steps", "must be a whole number")
    if not root.has("sph"):
        return None
    time = root.section("sph").section("time")
    if not time.has("max_dt"):
        return None
    max_dt = time.number("max_dt", "s", WINDOW_RANGES["sph.time.max_dt"])
    end = time.number("end", "s", WINDOW_RANGES["sph.time.end"])
    length = int(steps) * max_dt
    return SceneWindows(length=length, count=max(1, math.floor(end / length + 0.5)), steps=int(steps))
