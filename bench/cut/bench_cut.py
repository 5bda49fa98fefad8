#!/usr/bin/env python3
"""The speed of the cut (issue: the coupled 1.44 um cut at or below 150 us per step on the H100,
the whole 1 mm cut in under 10 minutes): runs launch/cosim on the paper's cut at the given rows
and cut length and prints, from both sides' summary.json, the SPH side's time per step (its
solver alone), the exchange's share, the wall time per step and of the whole run.

    bench/cut/bench_cut.py --rows 210 --cut-length 1e-3 --backend cuda --fem gpu --out runs/cut-210
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=30, help="particles across the workpiece height")
    parser.add_argument("--cut-length", type=float, default=1e-3, help="[m]")
    parser.add_argument("--backend", default="auto", help="the SPH side's backend")
    parser.add_argument("--fem", default="auto", help="the FEM side (launch/cosim --fem)")
    parser.add_argument("--scene", default="cutting_ti6al4v")
    parser.add_argument("--set", action="append", default=[], help="more scene overrides")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    settings = [f"cutting.rows={args.rows}", f"cutting.cut_length={args.cut_length!r}"] + args.set
    command = [sys.executable, str(ROOT / "launch" / "cosim.py"), args.scene, "--backend", args.backend,
               "--fem", args.fem, "--out", str(args.out)] + [x for s in settings for x in ("--set", s)]
    started = time.monotonic()
    result = subprocess.run(command, capture_output=True, text=True)
    wall = time.monotonic() - started
    (args.out / "launcher.log").write_text(result.stdout + result.stderr)
    if result.returncode != 0:
        print(f"bench_cut: the run failed ({result.returncode}):\n{result.stderr[-3000:]}", file=sys.stderr)
        return result.returncode
    sph = json.loads((args.out / "sph" / "summary.json").read_text())
    fem_path = args.out / "fem" / "summary.json"
    fem = json.loads(fem_path.read_text()) if fem_path.exists() else {}
    steps = sph["steps"]
    results = sph.get("results", {})
    chip = results.get("chip", {})
    print(f"cut rows {args.rows}: {sph['particles']:,} particles on {sph['device']} ({sph['backend']}), "
          f"{steps:,} steps, {sph['windows']:,} windows; SPH {1e6 * sph['time_per_step_s']:.1f} us/step, "
          f"exchange {1e3 * sph['exchange_wait_per_window_s']:.3f} ms/window "
          f"({100 * sph['exchange_wait_s'] / max(1e-30, sph['wall_time_s']):.1f}% of the SPH side's wall), "
          f"SPH side wall {sph['wall_time_s']:.1f} s = {1e6 * sph['wall_time_s'] / steps:.1f} us/step; "
          f"launcher wall {wall:.1f} s; FEM {fem.get('device', '-')} {1e6 * fem.get('time_per_step_s', 0):.1f} us/step; "
          f"Fc {results.get('cutting_force_N_per_mm', float('nan')):.1f} N/mm, "
          f"Fp {results.get('passive_force_N_per_mm', float('nan')):.1f} N/mm, chip "
          f"{chip.get('thickness_max_um', float('nan')):.1f} / {chip.get('thickness_min_um', float('nan')):.1f} um "
          f"(max / min), tool peak "
          f"{fem.get('peak_tool_temperature_K', results.get('tool_peak_temperature_K', float('nan'))):.1f} K")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
