"""The thermal coupling's stability matrix: every coupling scheme x FEM scheme (forward Euler,
backward Euler, Crank-Nicolson; lumped and consistent mass) x window (1, 10, 100, 1000 SPH steps)
x hc (1e4 .. 1e8 W/(m2 K)) on the two-body scene, and the same at perfect contact (hc = 1e8) on
the perfect-contact scene, both processes started by launch/cosim.py on the CPU.

Each case must end in one of three documented ways: it runs (exit 0), finite, every temperature
within the initial temperatures up to the guards' stated slack (5% of their spread; backward Euler
with lumped mass, monotone by construction, to 1e-6 K), with the error against the analytic answer
reported (the Robin-slab series of launch/analytic.py from t = 5 us, the first window of the
shipped scene, when the front is 10 um deep: before it the series' front is thinner than the
mesh's 1.18 um face cells; the effusivity formula of two semi-infinite bodies from t = 10 us); or
it is refused at the door (exit 2, the message naming the key); or it is stopped as a numerical
failure (exit 4, the message calling it numerical). Anything else (exit 0 out of bounds, another
exit code, a crash) fails. The choice docs/stability.md recommends for a stiff contact (RECOMMENDED
below) must also be accurate: within 0.2 K of the series (two-body) and 1% of the contact
temperature (perfect contact).

  python3 tests/stability/coupling_matrix.py              # the representative part (ctest -L stability)
  python3 tests/stability/coupling_matrix.py --full --markdown runs/stability.md   (-L stability-full)
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "launch"))
from analytic import RobinSlab, contact_temperature, effusivity  # noqa: E402

BIN = Path(os.environ.get("COSIM_BIN", ROOT / "build" / "cpu" / "bin"))
WC = dict(density=15250.0, specific_heat=292.0, conductivity=88.0)
TI = dict(density=4430.0, specific_heat=526.0, conductivity=6.8)
PATCH = 0.3e-3  # [m] the two-body tool patch (launch/meshes/two_body_graded.geo)

# scene -> (file, SPH step [s], end [s] (1000 SPH steps: every window length divides it), the
# implicit schemes' FEM step [s] (the scene's), tool and workpiece initial temperatures [K]).
SCENES = {
    "two_body": ("two_body.toml", 5e-7, 5e-4, 1e-7, 20.0, 1000.0),
    "perfect_contact": ("perfect_contact.toml", 8e-8, 8e-5, 8e-8, 300.0, 1000.0),
}
COUPLINGS = ["serial_explicit", "parallel_explicit", "subcycling"]
FEM_SCHEMES = [("forward_euler", "lumped"), ("backward_euler", "lumped"), ("backward_euler", "consistent"),
               ("crank_nicolson", "lumped"), ("crank_nicolson", "consistent")]
WINDOWS = [1, 10, 100, 1000]
CONDUCTANCES = [1e4, 1e5, 1e6, 1e7, 1e8]
GUARD_SLACK = 0.05   # [1] of the initial temperatures' spread: the guards' (docs/stability.md)
MONOTONE_K = 1e-6    # [K] backward Euler with lumped mass: the discrete maximum principle holds
COMPARED_FROM_S = {"two_body": 5e-6, "perfect_contact": 1e-5}  # [s] the analytic comparison's start
# The choice for a stiff contact (docs/stability.md): serial windows of 1 to 10 SPH steps, the FEM
# by Crank-Nicolson with lumped mass; its largest error against the analytic answer [K]: two-body
# both probes; perfect contact the interface node, 1% of the contact temperature (417.2 K).
RECOMMENDED = dict(coupling="serial_explicit", fem_scheme="crank_nicolson", mass="lumped", windows=(1, 10))
RECOMMENDED_TOLERANCE_K = {"two_body": 0.2, "perfect_contact": 4.17}


@dataclass
class Case:
    scene: str
    coupling: str
    fem_scheme: str
    mass: str
    window: int
    conductance: float
    fem_time_step: float = 0.0
    outcome: str = ""       # "ran", "refused", "stopped", or "FAILED: ..."
    error_K: float = math.nan
    end_error_K: float = math.nan  # at the end time, common to every window length
    beyond_K: float = math.nan     # the farthest any temperature went beyond the initial range
    peak_K: float = math.nan
    message: str = ""
    problems: list[str] = field(default_factory=list)

    @property
    def name(self) -> str:
        return (f"{self.scene}_{self.coupling}_{self.fem_scheme}_{self.mass}_w{self.window}"
                f"_hc{self.conductance:.0e}")


def run(command: list[str], timeout: float = 600) -> subprocess.CompletedProcess:
    env = dict(os.environ, COSIM_BIN=str(BIN), OMP_NUM_THREADS="1")
    return subprocess.run(command, capture_output=True, text=True, env=env, timeout=timeout)


def cosim(scene_file: str, out: Path, settings: list[str], check: bool = False) -> subprocess.CompletedProcess:
    command = [sys.executable, str(ROOT / "launch" / "cosim.py"), str(ROOT / "launch" / "scenes" / scene_file),
               "--fem", "cpu", "--backend", "cpu", "--out", str(out)] + (["--check"] if check else [])
    for item in settings:
        command += ["--set", item]
    return run(command)


def explicit_bound(scene: str, conductance: float, scratch: Path) -> float:
    """[s] The forward-Euler bound fem_solver's --check names for this scene at full contact."""
    file, sph_dt, end, *_ = SCENES[scene]
    result = cosim(file, scratch / "bound", [f"contact.conductance={conductance:g}", "fem.scheme=forward_euler",
                                             "fem.mass=lumped", f"fem.time_step={sph_dt:.17g}",
                                             f"sph.time.end={end:.17g}"], check=True)
    match = re.search(r"stability bound ([0-9.e+-]+) (ns|us|ms|s)\b", result.stderr)
    if not match:
        raise RuntimeError(f"no forward-Euler bound in --check's refusal:\n{result.stderr[-2000:]}")
    return float(match.group(1)) * {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[match.group(2)]


def settings_of(case: Case, bounds: dict) -> list[str]:
    file, sph_dt, end, implicit_dt, *_ = SCENES[case.scene]
    window = case.window * sph_dt
    if case.coupling == "subcycling":
        fem_dt = window  # one FEM step a window, whatever it does to forward Euler
    elif case.fem_scheme == "forward_euler":
        fem_dt = sph_dt / math.ceil(sph_dt / bounds[(case.scene, case.conductance)] - 1e-12)
    else:
        fem_dt = min(implicit_dt, window)
    case.fem_time_step = fem_dt
    return [f"coupling.scheme={case.coupling}", f"coupling.window_steps={case.window}",
            f"contact.conductance={case.conductance:g}", f"fem.scheme={case.fem_scheme}",
            f"fem.mass={case.mass}", f"fem.time_step={fem_dt:.17g}", f"sph.time.end={end:.17g}",
            "fem.solver=direct"]


def rows(path: Path) -> list[dict]:
    with open(path) as stream:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(stream)]


def analytic_errors(case: Case, out: Path) -> tuple[float, float]:
    """[K] the largest error from COMPARED_FROM_S on, and the error at the end time."""
    probes = [p for p in rows(out / "fem" / "probes.csv") if p["time [s]"] >= COMPARED_FROM_S[case.scene] * (1 - 1e-9)]
    if not probes:
        return math.nan, math.nan
    if case.scene == "two_body":
        slab = RobinSlab(PATCH, WC["conductivity"], WC["conductivity"] / (WC["density"] * WC["specific_heat"]),
                         case.conductance, 20.0, 1000.0)
        errors = [max(abs(p[f"{name} [K]"] - slab.temperature(depth, p["time [s]"]))
                      for name, depth in (("interface", 0.0), ("interior", PATCH / 2))) for p in probes]
    else:
        expected = contact_temperature(effusivity(**TI), 1000.0, effusivity(**WC), 300.0)
        errors = [abs(p["interface [K]"] - expected) for p in probes]
    return max(errors), errors[-1]


def is_recommended(case: Case) -> bool:
    r = RECOMMENDED
    return (case.coupling == r["coupling"] and case.fem_scheme == r["fem_scheme"] and case.mass == r["mass"]
            and case.window in r["windows"])


def judge(case: Case, result: subprocess.CompletedProcess, out: Path) -> None:
    *_, tool_initial, workpiece_initial = SCENES[case.scene]
    text = result.stderr
    lines = [line for line in text.splitlines() if "error" in line.lower()]
    case.message = (lines[-1] if lines else text.strip().splitlines()[-1] if text.strip() else "")[:400]
    code = result.returncode
    if code == 2:
        case.outcome = "refused"
        if not re.search(r"(fem|coupling|contact|sph)\.[a-z_]+", case.message):
            case.problems.append("a refusal that names no key")
        return
    if code == 4:
        case.outcome = "stopped"
        if "numerical" not in case.message:
            case.problems.append("exit 4 without calling it numerical")
        return
    if code != 0:
        case.outcome = "FAILED"
        case.problems.append(f"exit code {code}")
        return
    case.outcome = "ran"
    monotone = case.fem_scheme == "backward_euler" and case.mass == "lumped"
    slack = MONOTONE_K if monotone else GUARD_SLACK * (workpiece_initial - tool_initial)
    peaks = [p["peak_tool_temperature [K]"] for p in rows(out / "fem" / "probes.csv")]
    values = list(peaks)
    for w in rows(out / "sph" / "windows.csv"):
        values += [w[key] for key in ("tool_boundary_temperature_min [K]", "tool_boundary_temperature_max [K]",
                                      "workpiece_temperature_min [K]", "workpiece_temperature_max [K]")]
    if not all(math.isfinite(v) for v in values):
        case.problems.append("a temperature that is not finite")
        return
    case.peak_K = max(peaks)
    case.beyond_K = max(0.0, max(tool_initial - v for v in values), max(v - workpiece_initial for v in values))
    if case.beyond_K > slack:
        case.problems.append(f"a temperature {case.beyond_K:.4g} K beyond [{tool_initial}, {workpiece_initial}] K "
                             f"(allowed {slack:.3g} K)")
    case.error_K, case.end_error_K = analytic_errors(case, out)
    if not math.isfinite(case.error_K):
        case.problems.append("no finite error against the analytic answer")
    elif is_recommended(case) and case.error_K > RECOMMENDED_TOLERANCE_K[case.scene]:
        case.problems.append(f"error {case.error_K:.4g} K above {RECOMMENDED_TOLERANCE_K[case.scene]} K "
                             "for the recommended choice")


def run_case(case: Case, bounds: dict, scratch: Path) -> Case:
    out = scratch / case.name
    try:
        result = cosim(SCENES[case.scene][0], out, settings_of(case, bounds))
        judge(case, result, out)
    except subprocess.TimeoutExpired:
        case.outcome = "FAILED"
        case.problems.append("timed out")
    finally:
        shutil.rmtree(out, ignore_errors=True)
    if case.problems and case.outcome != "FAILED":
        case.outcome = "FAILED: " + case.outcome
    return case


def all_cases() -> list[Case]:
    cases = [Case("two_body", c, s, m, w, hc) for c in COUPLINGS for (s, m) in FEM_SCHEMES for w in WINDOWS
             for hc in CONDUCTANCES]
    cases += [Case("perfect_contact", c, s, m, w, 1e8) for c in COUPLINGS for (s, m) in FEM_SCHEMES for w in WINDOWS]
    return cases


def representative_cases() -> list[Case]:
    """Every coupling and FEM scheme once, the stiff contact, short and long windows, the cases
    the issue found: CN sub-cycling at hc = 1e8, perfect contact at one-step windows, 1000-step
    serial windows; and the one that left the range most while the returned heat was not bounded
    (parallel, CN lumped, one-step windows at perfect contact: 204 K below the tool's start)."""
    picks = [("two_body", "serial_explicit", "crank_nicolson", "lumped", 1, 1e8),
             ("two_body", "serial_explicit", "crank_nicolson", "lumped", 10, 1e7),
             ("perfect_contact", "serial_explicit", "crank_nicolson", "lumped", 10, 1e8),
             ("two_body", "serial_explicit", "backward_euler", "lumped", 10, 1e8),
             ("two_body", "serial_explicit", "crank_nicolson", "consistent", 1000, 1e6),
             ("two_body", "parallel_explicit", "forward_euler", "lumped", 10, 1e7),
             ("two_body", "parallel_explicit", "crank_nicolson", "lumped", 100, 1e4),
             ("two_body", "subcycling", "crank_nicolson", "consistent", 10, 1e8),
             ("two_body", "subcycling", "backward_euler", "consistent", 100, 1e8),
             ("two_body", "subcycling", "forward_euler", "lumped", 1, 1e5),
             ("perfect_contact", "serial_explicit", "crank_nicolson", "consistent", 1, 1e8),
             ("perfect_contact", "serial_explicit", "backward_euler", "consistent", 10, 1e8),
             ("perfect_contact", "parallel_explicit", "backward_euler", "lumped", 10, 1e8),
             ("perfect_contact", "parallel_explicit", "crank_nicolson", "lumped", 1, 1e8),
             ("perfect_contact", "subcycling", "crank_nicolson", "consistent", 100, 1e8)]
    return [Case(*p) for p in picks]


def markdown(cases: list[Case]) -> str:
    lines = ["| scene | coupling | FEM scheme, mass | window [SPH steps] | hc [W/(m2 K)] | FEM step [s] | "
             "outcome | largest error [K] | error at the end [K] | beyond the range [K] | message |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    number = lambda v, f: format(v, f) if math.isfinite(v) else ""
    for c in cases:
        message = "" if c.outcome == "ran" else c.message.replace("|", "/")[:160]
        lines.append(f"| {c.scene} | {c.coupling} | {c.fem_scheme}, {c.mass} | {c.window} | {c.conductance:.0e} | "
                     f"{c.fem_time_step:.4g} | {c.outcome} | {number(c.error_K, '.4g')} | "
                     f"{number(c.end_error_K, '.4g')} | {number(c.beyond_K, '.3g')} | {message} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="the whole matrix (360 cases)")
    parser.add_argument("--jobs", type=int, default=2, help="cases run at once")
    parser.add_argument("--scene", choices=sorted(SCENES), help="only this scene's cases")
    parser.add_argument("--markdown", help="write the table of results to this file")
    parser.add_argument("--skip-unless-asked", action="store_true",
                        help="exit 77 (ctest: skipped) unless COSIM_STABILITY_FULL is set (tests/run -L stability-full)")
    args = parser.parse_args(argv)
    if args.skip_unless_asked and not os.environ.get("COSIM_STABILITY_FULL"):
        print("the whole matrix runs by ./tests/run -L stability-full", file=sys.stderr)
        return 77
    cases = all_cases() if args.full else representative_cases()
    cases = [c for c in cases if args.scene in (None, c.scene)]
    scratch = Path(tempfile.mkdtemp(prefix="cosim-stability-"))
    try:
        bounds = {(scene, hc): explicit_bound(scene, hc, scratch)
                  for scene, hc in {(c.scene, c.conductance) for c in cases if c.fem_scheme == "forward_euler"}}
        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            done = list(pool.map(lambda c: run_case(c, bounds, scratch), cases))
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    table = markdown(done)
    if args.markdown:
        Path(args.markdown).write_text(table)
    print(table)
    failed = [c for c in done if c.outcome.startswith("FAILED")]
    for c in failed:
        print(f"FAILED {c.name}: {'; '.join(c.problems)}; {c.message}", file=sys.stderr)
    counts = {o: sum(c.outcome == o for c in done) for o in ("ran", "refused", "stopped")}
    print(f"{len(done)} cases: {counts['ran']} ran within bounds, {counts['refused']} refused at the door, "
          f"{counts['stopped']} stopped as numerical failures, {len(failed)} failed", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
