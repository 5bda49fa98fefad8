"""The thermal coupling's stability matrix: every coupling scheme x FEM scheme (forward Euler,
backward Euler, Crank-Nicolson; lumped and consistent mass) x window (1, 10, 100, 1000 SPH steps)
x hc (1e4 .. 1e8 W/(m2 K)) on the two-body scene, and the same at perfect contact (hc = 1e8) on
the perfect-contact scene, both processes started by launch/cosim.py on the CPU.

Each case must end in one of three documented ways: it runs (exit 0) and every temperature stays
within the initial temperatures (the maximum principle, 1e-6 K), finite, with the error against
the analytic answer reported (the Robin-slab series of launch/analytic.py; the effusivity formula
of two semi-infinite bodies); or it is refused at the door (exit 2, the message naming the key);
or it is stopped as a numerical failure (exit 4, the message calling it numerical). Anything else
(exit 0 out of bounds, another exit code, a crash) fails. The choice docs/stability.md recommends
for a stiff contact, the serial scheme with windows of at most 10 SPH steps and an implicit FEM,
must also be accurate: within 1 K of the series (two-body) and 1% of the contact temperature
(perfect contact); the others' errors are reported.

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
BOUND_K = 1e-6  # [K] the maximum principle's slack for a run that goes through
# [K] the largest error against the analytic answer of the recommended choice (serial, window <= 10
# SPH steps, implicit FEM): two-body both probes; perfect contact the interface node from 1e-5 s,
# 1% of the contact temperature (417.2 K).
RECOMMENDED_TOLERANCE_K = {"two_body": 1.0, "perfect_contact": 4.17}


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


def analytic_error(case: Case, out: Path) -> float:
    probes = rows(out / "fem" / "probes.csv")
    if case.scene == "two_body":
        slab = RobinSlab(PATCH, WC["conductivity"], WC["conductivity"] / (WC["density"] * WC["specific_heat"]),
                         case.conductance, 20.0, 1000.0)
        return max(abs(p[f"{name} [K]"] - slab.temperature(depth, p["time [s]"]))
                   for p in probes[1:] for name, depth in (("interface", 0.0), ("interior", PATCH / 2)))
    expected = contact_temperature(effusivity(**TI), 1000.0, effusivity(**WC), 300.0)
    late = [p for p in probes if p["time [s]"] >= 1e-5]
    return max(abs(p["interface [K]"] - expected) for p in late) if late else math.nan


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
    lo, hi = tool_initial - BOUND_K, workpiece_initial + BOUND_K
    for w in rows(out / "sph" / "windows.csv"):
        for key in ("tool_boundary_temperature_min [K]", "tool_boundary_temperature_max [K]",
                    "workpiece_temperature_min [K]", "workpiece_temperature_max [K]"):
            if not (lo <= w[key] <= hi):
                case.problems.append(f"window {int(w['window [1]'])}: {key} = {w[key]:.6g} outside [{lo}, {hi}]")
    probes = rows(out / "fem" / "probes.csv")
    case.peak_K = max(p["peak_tool_temperature [K]"] for p in probes)
    if not (lo <= case.peak_K <= hi):
        case.problems.append(f"peak tool temperature {case.peak_K:.6g} K outside [{lo}, {hi}]")
    case.error_K = analytic_error(case, out)
    if not math.isfinite(case.error_K):
        case.problems.append("no finite error against the analytic answer")
    elif (case.coupling == "serial_explicit" and case.window <= 10 and case.fem_scheme != "forward_euler"
          and case.error_K > RECOMMENDED_TOLERANCE_K[case.scene]):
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
    serial windows."""
    picks = [("two_body", "serial_explicit", "backward_euler", "lumped", 10, 1e8),
             ("two_body", "serial_explicit", "crank_nicolson", "consistent", 1000, 1e6),
             ("two_body", "parallel_explicit", "forward_euler", "lumped", 10, 1e7),
             ("two_body", "parallel_explicit", "crank_nicolson", "lumped", 100, 1e4),
             ("two_body", "subcycling", "crank_nicolson", "consistent", 10, 1e8),
             ("two_body", "subcycling", "backward_euler", "consistent", 100, 1e8),
             ("two_body", "subcycling", "forward_euler", "lumped", 1, 1e5),
             ("perfect_contact", "serial_explicit", "crank_nicolson", "consistent", 1, 1e8),
             ("perfect_contact", "serial_explicit", "backward_euler", "consistent", 10, 1e8),
             ("perfect_contact", "parallel_explicit", "backward_euler", "lumped", 10, 1e8),
             ("perfect_contact", "subcycling", "crank_nicolson", "consistent", 100, 1e8)]
    return [Case(*p) for p in picks]


def markdown(cases: list[Case]) -> str:
    lines = ["| scene | coupling | FEM scheme, mass | window [SPH steps] | hc [W/(m2 K)] | FEM step [s] | "
             "outcome | max error vs analytic [K] | peak tool T [K] | message |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for c in cases:
        error = f"{c.error_K:.4g}" if math.isfinite(c.error_K) else ""
        peak = f"{c.peak_K:.2f}" if math.isfinite(c.peak_K) else ""
        message = "" if c.outcome == "ran" else c.message.replace("|", "/")[:160]
        lines.append(f"| {c.scene} | {c.coupling} | {c.fem_scheme}, {c.mass} | {c.window} | {c.conductance:.0e} | "
                     f"{c.fem_time_step:.4g} | {c.outcome} | {error} | {peak} | {message} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="the whole matrix (360 cases)")
    parser.add_argument("--jobs", type=int, default=2, help="cases run at once")
    parser.add_argument("--markdown", help="write the table of results to this file")
    parser.add_argument("--skip-unless-asked", action="store_true",
                        help="exit 77 (ctest: skipped) unless COSIM_STABILITY_FULL is set (tests/run -L stability-full)")
    args = parser.parse_args(argv)
    if args.skip_unless_asked and not os.environ.get("COSIM_STABILITY_FULL"):
        print("the whole matrix runs by ./tests/run -L stability-full", file=sys.stderr)
        return 77
    cases = all_cases() if args.full else representative_cases()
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
