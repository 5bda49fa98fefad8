#!/usr/bin/env python3
"""Placement benchmark: the same coupled scene (two_body widened, bench/placement/wide_two_body.py)
with both solvers on one GPU (shared) and, where two are visible, on two (split), in one call:
time per step of each side, the exposed channel time per window, the wall time, and the results
of the placements compared (they must agree to round-off). Writes placement.json and
placement.csv into --out.

    python3 bench/placement/placement.py --out runs/placement            # on the GPU machine
    python3 bench/placement/placement.py --prepare-only                  # mesh here (gmsh), carry
                                                                         # runs/placement-scenes
Exit codes: 0 fine, 2 bad input, 4 the placements' results differ beyond --tolerance, else the
failing run's code.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "launch"))
from result_compare import CompareError, compare_runs  # noqa: E402
from wide_two_body import PATCH_HEIGHT_M, PrepareError, prepare  # noqa: E402

EXIT_BAD_INPUT, EXIT_NUMERICAL = 2, 4
VISIBLE = re.compile(r"cuda devices visible: (\d+)")


def bin_dir(explicit: str | None) -> Path:
    preset = os.environ.get("COSIM_PRESET", "release")
    return Path(explicit or os.environ.get("COSIM_BIN", ROOT / "build" / preset / "bin"))


def visible_devices(binaries: Path) -> tuple[int, str]:
    """How many CUDA devices the solvers see (their own --list-devices) and its full text."""
    result = subprocess.run([str(binaries / "sph_solver"), "--list-devices"], capture_output=True, text=True)
    match = VISIBLE.search(result.stdout)
    if result.returncode != 0 or not match:
        raise PrepareError(f"sph_solver --list-devices failed ({result.returncode}): {result.stderr.strip()}")
    return int(match.group(1)), result.stdout.strip()


def placements(backend: str, count: int, repeat_shared: bool) -> list[dict]:
    """The placements to run and, for those that cannot run here, why not."""
    plan = [{"name": "shared", "sph": 0, "fem": 0}]
    if repeat_shared:
        plan.append({"name": "shared_again", "sph": 0, "fem": 0})
    split = {"name": "split", "sph": 0, "fem": 1}
    if backend == "cpu":
        split["not_run"] = "backend cpu"
    elif count < 2:
        split["not_run"] = f"{count} device" + ("" if count == 1 else "s")
    return plan + [split]


def analytic_interface(scene: dict, time_s: float) -> float:
    """The Robin-slab temperature of the interface probe (the two-body test's reference) [K]."""
    from analytic import RobinSlab

    tool = scene["tool"]["material"]
    slab = RobinSlab(PATCH_HEIGHT_M, tool["conductivity"], tool["conductivity"] / (tool["density"] * tool["specific_heat"]),
                     scene["contact"]["conductance"], scene["tool"]["initial_temperature"],
                     scene["sph"]["body"][0]["temperature"])
    return slab.temperature(0.0, time_s)


def run_placement(entry: dict, scene_file: Path, args, binaries: Path, out: Path) -> dict:
    """Runs the pair through launch/cosim.py in this placement; the figures from its summaries."""
    folder = out / entry["name"]
    fem_side = "gpu" if args.backend == "cuda" else "cpu"
    command = [sys.executable, str(ROOT / "launch" / "cosim.py"), str(scene_file), "--fem", fem_side,
               "--backend", args.backend, "--devices", f"sph={entry['sph']},fem={entry['fem']}",
               "--out", str(folder), "--set", f"coupling.scheme={args.scheme}"]
    if args.end is not None:
        command += ["--set", f"sph.time.end={args.end!r}"]
    print(f"placement {entry['name']}: sph on device {entry['sph']}, fem on device {entry['fem']} ...",
          file=sys.stderr, flush=True)
    began = time.monotonic()
    result = subprocess.run(command, env=dict(os.environ, COSIM_BIN=str(binaries)), capture_output=True,
                            text=True)
    record = dict(entry, wall_s=time.monotonic() - began, exit_code=result.returncode, folder=str(folder))
    if result.returncode != 0:
        record["error"] = result.stderr.strip().splitlines()[-3:]
        return record
    sph = json.loads((folder / "sph" / "summary.json").read_text())
    fem = json.loads((folder / "fem" / "summary.json").read_text())
    with (folder / "fem" / "probes.csv").open(newline="") as stream:
        last = list(csv.DictReader(stream))[-1]
    record.update({
        "sph_placement": sph["placement"], "fem_placement": fem["placement"],
        "particles": sph["particles"], "nodes": fem["nodes"], "windows": sph["windows"],
        "sph_steps": sph["steps"], "fem_steps": fem["steps"],
        "sph_time_per_step_s": sph["time_per_step_s"], "fem_time_per_step_s": fem["time_per_step_s"],
        "exposed_exchange_per_window_s": sph["exchange_wait_per_window_s"],
        "end_time_s": float(last["time [s]"]), "interface_temperature_K": float(last["interface [K]"]),
    })
    return record


def card(record: dict, side: str) -> str:
    where = record.get(f"{side}_placement")
    if not where:
        return "-"
    if where["backend"] == "cpu":
        return f"cpu ({where['device_name']})"
    return f"cuda:{where['device_index']} {where['device_name']} PCI {where['pci_bus_id']}"


def write_outputs(out: Path, report: dict) -> None:
    (out / "placement.json").write_text(json.dumps(report, indent=2) + "\n")
    columns = ["placement", "status", "sph_device [1]", "fem_device [1]", "sph_card", "fem_card", "particles [1]",
               "nodes [1]", "windows [1]", "wall [s]", "sph_time_per_step [s]", "fem_time_per_step [s]",
               "exposed_exchange_per_window [s]", "interface_temperature [K]",
               "analytic_interface_temperature [K]", "max_relative_difference_to_shared [1]"]
    with (out / "placement.csv").open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(columns)
        for r in report["placements"]:
            status = "not run: " + r["not_run"] if "not_run" in r else (
                "ran" if r.get("exit_code") == 0 else f"failed ({r.get('exit_code')})")
            writer.writerow([r["name"], status, r["sph"], r["fem"], card(r, "sph"), card(r, "fem"),
                             r.get("particles", ""), r.get("nodes", ""), r.get("windows", ""),
                             r.get("wall_s", ""), r.get("sph_time_per_step_s", ""), r.get("fem_time_per_step_s", ""),
                             r.get("exposed_exchange_per_window_s", ""), r.get("interface_temperature_K", ""),
                             r.get("analytic_interface_temperature_K", ""),
                             r.get("comparison", {}).get("max_relative_difference", "")])


def print_report(report: dict) -> None:
    print(f"placement benchmark: {report['scene']} ({report['scheme']}), {report['visible_devices']}")
    for r in report["placements"]:
        if "not_run" in r:
            print(f"  {r['name']:13s} sph={r['sph']} fem={r['fem']}: not run: {r['not_run']}")
            continue
        if r["exit_code"] != 0:
            print(f"  {r['name']:13s} failed with exit code {r['exit_code']}: {' / '.join(r['error'])}")
            continue
        print(f"  {r['name']:13s} sph: {card(r, 'sph')}; fem: {card(r, 'fem')}")
        print(f"  {'':13s} {r['particles']} particles, {r['nodes']} nodes, {r['windows']} windows: "
              f"wall {r['wall_s']:.2f} s, SPH {r['sph_time_per_step_s'] * 1e6:.1f} us/step, "
              f"FEM {r['fem_time_per_step_s'] * 1e6:.1f} us/step, exposed exchange "
              f"{r['exposed_exchange_per_window_s'] * 1e6:.1f} us/window")
        print(f"  {'':13s} interface probe {r['interface_temperature_K']:.6f} K at {r['end_time_s']:.4g} s "
              f"(Robin slab {r['analytic_interface_temperature_K']:.6f} K)")
        if "comparison" in r:
            c = r["comparison"]
            verdict = ("bitwise identical" if c["identical"] else
                       f"largest relative difference {c['max_relative_difference']:.3g}"
                       if c["comparable"] else "NOT comparable")
            print(f"  {'':13s} against shared: {verdict} (tolerance {report['tolerance']:g})")


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="bench/placement/placement.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--widen", type=int, default=64, help="scene width in two_body widths (default 64)")
    parser.add_argument("--end", type=float, help="simulated time [s] (default the scene's 1.5e-3: 300 windows)")
    parser.add_argument("--scheme", default="parallel_explicit", choices=["serial_explicit", "parallel_explicit"],
                        help="coupling scheme (default parallel_explicit: the sides overlap)")
    parser.add_argument("--backend", default="cuda", choices=["cuda", "cpu"],
                        help="both sides' backend (cpu: the logic only; the split placement is not run)")
    parser.add_argument("--out", help="output folder (default runs/placement-<time>)")
    parser.add_argument("--scene-dir", default=str(ROOT / "runs" / "placement-scenes"),
                        help="where the widened scene and its mesh are written (carry it to a host without gmsh)")
    parser.add_argument("--prepare-only", action="store_true", help="write the scene and mesh, run nothing")
    parser.add_argument("--repeat-shared", action="store_true",
                        help="run the shared placement twice (the run-to-run floor of the comparison)")
    parser.add_argument("--tolerance", type=float, default=1e-9,
                        help="largest relative difference between placements (default 1e-9)")
    parser.add_argument("--bin", help="folder of the built solvers (default $COSIM_BIN or build/release/bin)")
    try:
        args = parser.parse_args(argv)
    except SystemExit as request:
        return EXIT_BAD_INPUT if request.code else 0
    if args.end is not None and not args.end > 0:
        raise PrepareError(f"--end {args.end}: must be > 0 [s]")
    scene_file = prepare(args.widen, Path(args.scene_dir))
    print(f"scene {scene_file}", file=sys.stderr)
    if args.prepare_only:
        return 0
    binaries = bin_dir(args.bin)
    count, listing = visible_devices(binaries)
    out = Path(args.out or ROOT / "runs" / f"placement-{time.strftime('%Y%m%d-%H%M%S')}").resolve()
    out.mkdir(parents=True, exist_ok=True)
    import tomllib

    scene = tomllib.loads(scene_file.read_text())
    report = {"scene": scene["name"], "scheme": args.scheme, "backend": args.backend, "widen": args.widen,
              "visible_devices": listing.splitlines()[0], "device_list": listing.splitlines()[1:],
              "tolerance": args.tolerance, "written_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
              "placements": []}
    code = 0
    reference = None
    for entry in placements(args.backend, count, args.repeat_shared):
        if "not_run" in entry:
            report["placements"].append(entry)
            continue
        record = run_placement(entry, scene_file, args, binaries, out)
        report["placements"].append(record)
        if record["exit_code"] != 0:
            code = code or record["exit_code"]
            continue
        record["analytic_interface_temperature_K"] = analytic_interface(scene, record["end_time_s"])
        if reference is None:
            reference = record
            continue
        comparison = compare_runs(Path(reference["folder"]), Path(record["folder"]))
        record["comparison"] = comparison
        if not comparison["comparable"] or comparison["max_relative_difference"] > args.tolerance:
            code = code or EXIT_NUMERICAL
    write_outputs(out, report)
    print_report(report)
    print(f"written {out / 'placement.json'} and {out / 'placement.csv'}", file=sys.stderr)
    if code == EXIT_NUMERICAL:
        print("placement.py: error: the placements' results differ beyond the tolerance", file=sys.stderr)
    return code


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except (PrepareError, CompareError) as error:
        print(f"placement.py: error: {error}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)
