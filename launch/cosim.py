#!/usr/bin/env python3
"""The launcher: starts the FEM side and the SPH side of a scene (or a mock in place of either)
on a fresh private endpoint, shows progress, and stops both cleanly if either fails.

Called by launch/cosim after the build. Exit codes are the project's: 0 success, 1 internal
error, 2 bad input, 3 partner or protocol failure, 4 numerical failure; 128 + N when stopped by
signal N (SIGINT, SIGTERM, SIGHUP), which is forwarded to both sides.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from supervision import Side, Stopped, Supervisor, Watchdog  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "launch" / "scenes"
EXIT_INTERNAL, EXIT_BAD_INPUT, EXIT_PARTNER = 1, 2, 3

# The FEM sides the launcher knows: name -> (executable, extra arguments). Without --fem the
# scene's fem.side names one of "fem_solver" (on the scene's fem.backend), "reference", "fenicsx".
FEM_SIDES = {
    "fem_solver": ("fem_solver", []),
    "gpu": ("fem_solver", ["--backend", "cuda"]),
    "cpu": ("fem_solver", ["--backend", "cpu"]),
    "auto": ("fem_solver", ["--backend", "auto"]),
    "reference": ("fem_solver", ["--reference"]),  # CPU, consistent mass, direct Cholesky
    "fenicsx": ("fenicsx_partner", []),  # the FEniCSx partner (fem_fenicsx/)
    "mock": ("mock_fem", []),
    "none": (None, []),  # no FEM partner: the SPH side cuts with a rigid tool of the same shape
}
SCENE_FEM_SIDES = ("fem_solver", "reference", "fenicsx")  # the values of the scene's fem.side
FENICSX_PYTHON = "/usr/bin/python3"  # Debian's Python, the one python3-dolfinx is built for
PLOT_PYTHON = "/usr/bin/python3"  # Debian's Python, with python3-matplotlib
FENICSX_PACKAGES = ROOT / "tools" / "debian-packages-fenicsx.txt"
SPH_SIDES = {
    "solver": ("sph_solver", []),
    "mock": ("mock_sph", []),
}
# With no scene: the paper's cut at its coarsest spacing, long enough for a chip to form (the
# tool's first 0.4 mm: about 6 minutes on 2 CPU cores, docs/validation.md).
DEFAULT_SCENE, DEFAULT_SETTINGS = "cutting_ti6al4v", ["cutting.cut_length=0.4e-3"]
# Table 4 of the seed paper (Sima et al.): the experiment a cut of this scene is compared with.
EXPERIMENT = (("Fc", "cutting_force_N_per_mm", 193.48, "N/mm"),
              ("Fp", "passive_force_N_per_mm", 122.47, "N/mm"),
              ("chip thickness max", "thickness_max_um", 160.0, "um"),
              ("chip thickness min", "thickness_min_um", 87.0, "um"))


DEVICES_FORM = ("--devices sph=N,fem=M, N and M CUDA device numbers among the visible ones "
                "(CUDA_VISIBLE_DEVICES applies), e.g. sph=0,fem=1; a side left out stays on 0")


class LaunchError(Exception):
    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code = code


def bin_dir() -> Path:
    preset = os.environ.get("COSIM_PRESET", "release")
    return Path(os.environ.get("COSIM_BIN", ROOT / "build" / preset / "bin"))


def parse_devices(text: str | None) -> dict[str, int]:
    """`--devices sph=0,fem=1` -> {"sph": 0, "fem": 1}; default (None): both sides on device 0."""
    devices = {"sph": 0, "fem": 0}
    if text is None:
        return devices
    named: set[str] = set()
    for item in text.split(","):
        side, equals, number = item.strip().partition("=")
        if not equals or side not in devices or side in named or not number.isdigit():
            what = (f"'{side}' named twice" if side in named else
                    f"unknown side '{side}'" if equals and side not in devices else f"bad item '{item}'")
            raise LaunchError(EXIT_BAD_INPUT, f"--devices {text}: {what}; expected {DEVICES_FORM}")
        named.add(side)
        devices[side] = int(number)
    return devices


# Other names a shipped scene is known by (the issues' and the paper's names).
SCENE_ALIASES = {"thermal_contact_two_body": "two_body", "perfect_thermal_contact": "perfect_contact"}


def scene_path(name: str) -> Path:
    path = Path(name)
    if path.suffix == ".toml" and path.exists():
        return path.resolve()
    candidate = SCENES / f"{SCENE_ALIASES.get(name, name)}.toml"
    if candidate.exists():
        return candidate
    known = ", ".join(sorted(p.stem for p in SCENES.glob("*.toml"))) or "(none)"
    raise LaunchError(EXIT_BAD_INPUT, f"unknown scene '{name}': not a .toml file and not one of: {known}")


MAX_SCENE_BYTES = 16 << 20  # as the solvers (cosim::Scene::max_scene_bytes): more is not a scene


def read_scene(path: Path) -> dict:
    try:
        with path.open("rb") as stream:
            data = stream.read(MAX_SCENE_BYTES + 1)
        if len(data) > MAX_SCENE_BYTES:
            raise LaunchError(EXIT_BAD_INPUT, f"{path}: larger than {MAX_SCENE_BYTES} bytes: not a scene")
        return tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as error:
        line = data[:error.start].count(b"\n") + 1
        raise LaunchError(EXIT_BAD_INPUT, f"{path}:{line}: not UTF-8 text (byte {error.start}: "
                                          f"{error.reason})") from None
    except tomllib.TOMLDecodeError as error:
        raise LaunchError(EXIT_BAD_INPUT, f"{path}: {error}") from None
    except OSError as error:
        raise LaunchError(EXIT_BAD_INPUT, f"{path}: cannot read: {error.strerror}") from None


def mesh_if_missing(scene: dict) -> None:
    """Meshes a tool given as `tool.mesh = "x.msh"` from the x.geo beside it when x.msh is missing
    (the cutting tool's own mesh is made and cached by fem_solver itself)."""
    mesh = scene.get("tool", {}).get("mesh")
    if not mesh:
        return
    path = Path(mesh) if Path(mesh).is_absolute() else ROOT / mesh
    geo = path.with_suffix(".geo")
    if not geo.exists() or (path.exists() and path.stat().st_mtime >= geo.stat().st_mtime):
        return
    gmsh = shutil.which("gmsh")
    if not gmsh:
        raise LaunchError(EXIT_BAD_INPUT, f"{path} is missing and gmsh is not installed to make it from {geo}")
    temporary = path.with_name(f".{path.stem}.{os.getpid()}.msh")
    result = subprocess.run([gmsh, "-2", "-format", "msh41", str(geo), "-o", str(temporary), "-v", "1"],
                            capture_output=True, text=True)
    if result.returncode != 0:
        raise LaunchError(EXIT_BAD_INPUT, f"gmsh failed on {geo}: {result.stderr.strip()}")
    os.replace(temporary, path)  # atomic: two launchers meshing at once both end with a whole file
    print(f"cosim: meshed {geo.name} -> {path.name}", file=sys.stderr)


def fem_side_of_scene(scene: dict, overrides: list[str]) -> str:
    """The FEM side a scene asks for (fem.side, after --set overrides), as a FEM_SIDES name."""
    side = scene.get("fem", {}).get("side", "fem_solver")
    for item in overrides:
        if item.startswith("fem.side="):
            side = item.split("=", 1)[1].strip().strip('"')
    if side not in SCENE_FEM_SIDES:
        raise LaunchError(EXIT_BAD_INPUT, f"fem.side = {side!r}: allowed values are {', '.join(SCENE_FEM_SIDES)}")
    return side


def ensure_fenicsx() -> None:
    """The FEniCSx partner's Debian packages, installed when it is first asked for."""
    probe = [FENICSX_PYTHON, "-c", "import dolfinx, zmq, flatbuffers"]
    if subprocess.run(probe, capture_output=True).returncode == 0:
        return
    print("cosim: the FEniCSx partner needs python3-dolfinx, python3-zmq, python3-flatbuffers: installing",
          file=sys.stderr)
    installed = subprocess.run([str(ROOT / "tools" / "install-deps"), str(FENICSX_PACKAGES)])
    if installed.returncode != 0 or subprocess.run(probe, capture_output=True).returncode != 0:
        raise LaunchError(EXIT_INTERNAL, f"--fem fenicsx: {FENICSX_PYTHON} cannot import dolfinx, zmq and "
                          f"flatbuffers; install the packages of {FENICSX_PACKAGES.relative_to(ROOT)} "
                          f"(tools/install-deps {FENICSX_PACKAGES.relative_to(ROOT)})")


def check_scene(path: Path, sides: list[Side], overrides: list[str], record: Path | None,
                endpoint: str | None) -> list[str]:
    """Runs `--check` of each real solver on the scene before anything starts (exit 2 + reason).
    A FEniCSx side also gets fem_solver's check: the scene's FEM tables are one contract. The SPH
    side checks for the run it will do (with the endpoint when coupled) and writes the scene as it
    will run to `record`. Returns what the SPH side derived of a cutting scene (its plan lines)."""
    checkers = []
    for side in sides:
        executable = Path(side.command[0])
        if executable.name == "fenicsx_partner":
            checkers.append((executable.with_name("fem_solver"), []))
        if executable.name in ("fem_solver", "fenicsx_partner"):
            checkers.append((executable, []))
        if executable.name == "sph_solver":
            extra = ["--endpoint", endpoint] if endpoint else []
            extra += ["--rigid-tool"] if "--rigid-tool" in side.command else []
            checkers.append((executable, extra + (["--write-scene", str(record)] if record else [])))
    plan: list[str] = []
    for executable, extra in checkers:
        result = subprocess.run([str(executable), "--scene", str(path), "--check"] + extra + overrides,
                                capture_output=True, text=True, cwd=ROOT)
        if result.returncode != 0:
            text = (result.stdout + result.stderr).strip()
            errors = [l for l in text.splitlines() if "error" in l]
            message = "\n".join(text.splitlines()[text.splitlines().index(errors[0]):]) if errors else text
            raise LaunchError(result.returncode, message or f"{executable.name} --check failed")
        if executable.name == "sph_solver":
            plan = [line.split("info: ", 1)[1] for line in (result.stdout + result.stderr).splitlines()
                    if "info: " in line and line.split("info: ", 1)[1].split(":")[0] in
                    ("cut", "workpiece", "tool", "time", "channel", "memory")]
    return plan


def list_scenes() -> int:
    for path in sorted(SCENES.glob("*.toml")):
        try:
            scene = read_scene(path)
            description = scene.get("scene", {}).get("description", "(no description)")
        except LaunchError as error:
            description = f"(unreadable: {error})"
        aliases = [alias for alias, target in SCENE_ALIASES.items() if target == path.stem]
        also = f" (also: {', '.join(aliases)})" if aliases else ""
        print(f"{path.stem:32s} {description}{also}")
    return 0


def report_two_body(out: Path, scene: dict, overrides: list[str]) -> None:
    """Prints the two-body run's probe temperatures against the Robin-slab series."""
    import csv

    sys.path.insert(0, str(ROOT / "launch"))
    from analytic import RobinSlab

    conductance = scene["contact"]["conductance"]
    for item in overrides:
        if item.startswith("contact.conductance="):
            conductance = float(item.split("=", 1)[1])
    tool = scene["tool"]["material"]
    size = 0.3e-3  # the patch of launch/meshes/two_body_patch.geo
    slab = RobinSlab(size, tool["conductivity"], tool["conductivity"] / (tool["density"] * tool["specific_heat"]),
                     conductance, scene["tool"]["initial_temperature"], scene["sph"]["body"][0]["temperature"])
    rows = list(csv.DictReader((out / "fem" / "probes.csv").open()))
    last = rows[-1]
    t = float(last["time [s]"])
    for probe, depth in (("interface", 0.0), ("interior", size / 2)):
        computed, exact = float(last[f"{probe} [K]"]), slab.temperature(depth, t)
        print(f"two_body hc = {conductance:g} W/(m2 K), t = {t:.4g} s: {probe} node {computed:.4f} K, "
              f"analytic {exact:.4f} K, difference {computed - exact:+.4f} K")


def report_cut(out: Path) -> None:
    """Prints a cut's headline results beside the experiment's (Table 4) and makes its plots."""
    import json

    results = json.loads((out / "sph" / "summary.json").read_text()).get("results", {})
    chip = results.get("chip", {})
    values = {"cutting_force_N_per_mm": results.get("cutting_force_N_per_mm"),
              "passive_force_N_per_mm": results.get("passive_force_N_per_mm"),
              "thickness_max_um": chip.get("thickness_max_um"), "thickness_min_um": chip.get("thickness_min_um")}
    cut = results.get("cut_length_m")
    print(f"cut of {cut * 1e3:.3f} mm (forces: mean over its second half; chip: at the last frame)"
          if cut else "cut:", file=sys.stderr)
    for label, key, experiment, unit in EXPERIMENT:
        value = values.get(key)
        if value is None:
            shown = "not measured" + (f" ({chip.get('reason')})" if "thickness" in key and chip.get("reason") else "")
        else:
            shown = f"{value:8.2f} {unit} (experiment {experiment:.2f} {unit}, {value / experiment - 1:+.1%})"
        print(f"  {label:19s} {shown}", file=sys.stderr)
    peak = results.get("tool_peak_temperature_K")
    fem_summary = out / "fem" / "summary.json"
    if fem_summary.exists():
        peak = json.loads(fem_summary.read_text()).get("peak_tool_temperature_K", peak)
    if peak is not None:
        print(f"  {'peak tool temp.':19s} {peak:8.1f} K", file=sys.stderr)
    balance = results.get("energy_balance", {})
    if balance.get("tool_work_J_per_m"):
        print(f"  {'energy balance':19s} tool work {balance['tool_work_J_per_m']:.4g} J/m, heat made "
              f"{balance['heat_made_J_per_m']:.4g} J/m, residual {balance['residual_over_tool_work']:+.2%} of the "
              f"work (docs/cutting.md)", file=sys.stderr)
    # The plots, by Debian's Python (python3-matplotlib, installed by tools/install-deps); a
    # convenience: the run's files are complete without them.
    made = None
    for python in dict.fromkeys((PLOT_PYTHON, sys.executable)):  # Debian's, else this one
        if Path(python).exists():
            made = subprocess.run([python, str(ROOT / "launch" / "cut_plots.py"), str(out)],
                                  capture_output=True, text=True)
            if made.returncode == 0 or "No module named" not in made.stderr:
                break
    if made.returncode == 0:
        names = [Path(line.split(" ", 1)[1]).name for line in made.stdout.splitlines() if line.startswith("wrote ")]
        print(f"cosim: plots in {out}: {', '.join(names)}", file=sys.stderr)
    else:
        print(f"cosim: no plots: {(made.stderr.strip().splitlines() or ['?'])[-1]}", file=sys.stderr)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="launch/cosim", add_help=True,
                                     description="Runs a scene's SPH and FEM sides as two coupled processes.")
    parser.add_argument("scene", nargs="?", help="scene name in launch/scenes/ or a .toml path")
    parser.add_argument("--fem", default=None,
                        help=f"the FEM side: {', '.join(FEM_SIDES)} (default: the scene's fem.side; "
                             "fem_solver runs on the scene's fem.backend)")
    parser.add_argument("--sph", default="solver", help=f"the SPH side: {', '.join(SPH_SIDES)}")
    parser.add_argument("--backend", default="auto", choices=["cpu", "cuda", "auto"],
                        help="the SPH side's backend")
    parser.add_argument("--devices", metavar="sph=N,fem=M",
                        help="CUDA devices of the two sides (default: both on device 0)")
    parser.add_argument("--out", help="output folder (default runs/<scene>-<time>)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scene value (repeatable)")
    parser.add_argument("--list", action="store_true", help="list the shipped scenes")
    parser.add_argument("--check", action="store_true",
                        help="validate the scene with both solvers (--check) and exit")
    parser.add_argument("--no-check", action="store_true",
                        help="start the sides without running their --check first (stand-ins in tests)")
    parser.add_argument("--fem-arg", action="append", default=[], metavar="ARG",
                        help="extra argument for the FEM side, e.g. --fem-arg=--misbehave=die (repeatable)")
    parser.add_argument("--sph-arg", action="append", default=[], metavar="ARG",
                        help="extra argument for the SPH side (repeatable)")
    parser.add_argument("--partner-grace", type=float, default=10.0, metavar="SECONDS",
                        help="how long one side may outlive the other's successful end")
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_request:
        return EXIT_BAD_INPUT if exit_request.code else 0

    if args.list:
        return list_scenes()
    default_run = not args.scene
    if default_run:
        # No scene: the paper's coarse cut on the best backend found, against the experiment.
        args.scene = DEFAULT_SCENE
        args.set = DEFAULT_SETTINGS + args.set
    if args.fem is not None and args.fem not in FEM_SIDES:
        raise LaunchError(EXIT_BAD_INPUT, f"--fem {args.fem}: allowed values are {', '.join(FEM_SIDES)}")
    if args.sph not in SPH_SIDES:
        raise LaunchError(EXIT_BAD_INPUT, f"--sph {args.sph}: allowed values are {', '.join(SPH_SIDES)}")

    devices = parse_devices(args.devices)
    path = scene_path(args.scene)
    scene = read_scene(path)
    name = path.stem
    out = Path(args.out).resolve() if args.out else ROOT / "runs" / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"
    out.mkdir(parents=True, exist_ok=True)

    overrides = [item for assignment in args.set for item in ("--set", assignment)]
    needs_fem, needs_sph = "fem" in scene, "sph" in scene
    if not needs_fem and not needs_sph:
        raise LaunchError(EXIT_BAD_INPUT, f"{path}: the scene has neither an [sph] nor a [fem] section")
    if args.fem == "none":
        if not needs_sph or "tool" not in scene or "contact" not in scene:
            raise LaunchError(EXIT_BAD_INPUT, f"--fem none: {path} has no workpiece with a [tool] and a "
                              "[contact] for a rigid tool to cut (--fem none runs the SPH side alone "
                              "with a rigid tool of the scene's shape)")
        needs_fem = False
        print("cosim: --fem none: no FEM partner; the SPH side cuts with a rigid tool held at its initial "
              "temperature ([fem] and the tool's mesh and material are not used)", file=sys.stderr)
    coupled = needs_fem and needs_sph
    cutting = "cutting" in scene

    # The stop signals are taken from here on: before the sides run they end the launch (the
    # private folder removed), after they are forwarded to the sides (launch/supervision.py).
    supervisor = Supervisor()
    supervisor.install_handlers()
    private_dir = Path(tempfile.mkdtemp(prefix="cosim-"))  # mode 0700: the endpoint is ours alone
    endpoint = f"ipc://{private_dir}/channel"
    sides = supervisor.sides
    watchdog: Watchdog | None = None
    try:
        if needs_fem:
            fem_side = args.fem or fem_side_of_scene(scene, args.set)
            executable, extra = FEM_SIDES[fem_side]
            if executable == "fenicsx_partner":
                ensure_fenicsx()
            command = [str(bin_dir() / executable), "--scene", str(path), "--out", str(out / "fem")] + extra
            if coupled:
                command += ["--endpoint", endpoint]
            # The mocks take the overrides too: the scene's hash is of the scene with them.
            sides.append(Side("fem", command + overrides + args.fem_arg, out / "fem.log"))
        if needs_sph:
            executable, extra = SPH_SIDES[args.sph]
            mock = executable.startswith("mock_")
            command = [str(bin_dir() / executable), "--scene", str(path), "--out", str(out / "sph")]
            command += ([] if mock else ["--backend", args.backend]) + extra
            if coupled:
                command += ["--endpoint", endpoint]
            elif args.fem == "none" and not mock:
                command += ["--rigid-tool"]  # the scene's FEM tables, knowingly not used
            sides.append(Side("sph", command + overrides + args.sph_arg, out / "sph.log"))
        for side in sides:  # the placement: real solvers take --device (ignored on the CPU)
            if Path(side.command[0]).name in ("fem_solver", "sph_solver"):
                side.command += ["--device", str(devices[side.name])]
        for side in sides:
            if not Path(side.command[0]).exists():
                raise LaunchError(EXIT_INTERNAL, f"{side.command[0]} is not built")
        mesh_if_missing(scene)
        if not args.no_check:
            plan = check_scene(path, sides, overrides, out / "scene.toml" if needs_sph else None,
                               endpoint if coupled else None)
            for line in plan:
                print(f"cosim: {line}", file=sys.stderr)
        if args.check:
            print(f"cosim: {path.name} is valid", file=sys.stderr)
            return 0
        (out / "commands.txt").write_text("\n".join(" ".join(s.command) for s in sides) + "\n")
        watchdog = Watchdog(private_dir, out / "summary.json")
        supervisor.running = True  # a stop signal is forwarded from now on
        for side in sides:
            # The SPH solver's progress comes through a pipe of its own, not from its log (where
            # a partner's strings may be quoted).
            side.start(progress_pipe=Path(side.command[0]).name == "sph_solver")
            watchdog.watch(side)
        code = supervisor.supervise(sys.stderr.isatty(), args.partner_grace)
        supervisor.record(out / "summary.json", code, watchdog.since)
        watchdog.recorded()
        if code == 0:
            print(f"cosim: {name} finished; outputs in {out}", file=sys.stderr)
            if name == "two_body" and (out / "fem" / "probes.csv").exists():
                report_two_body(out, scene, args.set)
            if cutting and (out / "sph" / "summary.json").exists():
                report_cut(out)
        return code
    except Stopped as stop:
        print(f"cosim: {stop} before the run started", file=sys.stderr)
        return 128 + stop.number
    finally:
        for side in sides:
            side.stop()
            side.close()
        shutil.rmtree(private_dir, ignore_errors=True)
        if watchdog:
            watchdog.release()

if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except LaunchError as error:
        print(f"launch/cosim: error: {error}", file=sys.stderr)
        sys.exit(error.code)
    except Stopped as stop:
        print(f"launch/cosim: {stop}", file=sys.stderr)
        sys.exit(128 + stop.number)
    except BrokenPipeError:
        # The reader of our output went away (`launch/cosim --list | head`): not an error.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(0)
