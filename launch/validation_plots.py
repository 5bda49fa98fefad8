#!/usr/bin/python3
"""Makes the figures and the table of docs/validation.md from coupled runs' CSV output: the
two-body test (hc = 1e6, 1e7, 1e8) against the Robin-slab series and the perfect-contact test
against the effusivity formula. Runs the scenes through launch/cosim.py unless --runs DIR already
holds them (two_body_1e6/, two_body_1e7/, two_body_1e8/, perfect_contact/).

usage: launch/validation_plots.py [--runs DIR] [--fem cpu|gpu] [--out docs/validation]"""

import argparse
import csv
import math
import os
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "launch"))
from analytic import RobinSlab, contact_temperature, effusivity  # noqa: E402

PATCH = 0.3e-3
WC = (88.0, 15250.0, 292.0)  # k, rho, cp
TI = (6.8, 4430.0, 526.0)


def run(scene, out, fem, *settings):
    if (out / "fem" / "probes.csv").exists():
        return
    command = [sys.executable, str(ROOT / "launch" / "cosim.py"), scene, "--fem", fem, "--out", str(out)]
    for item in settings:
        command += ["--set", item]
    subprocess.run(command, check=True, stdin=subprocess.DEVNULL)


def rows(path):
    with open(path) as stream:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(stream)]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", default=str(ROOT / "runs" / "validation"))
    parser.add_argument("--fem", default="cpu")
    parser.add_argument("--out", default=str(ROOT / "docs" / "validation"))
    args = parser.parse_args()
    runs, out = Path(args.runs), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table = ["| case | probe | t [s] | computed [K] | analytic [K] | difference [K] | largest difference, every window [K] | "
             "largest difference, Fo >= 0.1 [K] |",
             "|---|---|---|---|---|---|---|---|"]

    k, rho, cp = WC
    alpha = k / (rho * cp)
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for hc, colour in ((1e6, "C0"), (1e7, "C1"), (1e8, "C2")):
        folder = runs / f"two_body_{hc:g}"
        run("two_body", folder, args.fem, f"contact.conductance={hc:g}")
        data = rows(folder / "fem" / "probes.csv")
        slab = RobinSlab(PATCH, k, alpha, hc, 20.0, 1000.0)
        times = [r["time [s]"] for r in data]
        fine = [i * times[-1] / 400 for i in range(1, 401)]
        for probe, depth, style in (("interface", 0.0, "-"), ("interior", PATCH / 2, "--")):
            axes[0].plot([1e3 * t for t in fine], [slab.temperature(depth, t) for t in fine], style,
                         color=colour, lw=1, label=f"series, hc = {hc:g}, {probe}")
            axes[0].plot([1e3 * t for t in times[::15]], [r[f"{probe} [K]"] for r in data[::15]], "o",
                         color=colour, ms=3, mfc="none")
            errors = [(r["time [s]"], r[f"{probe} [K]"] - slab.temperature(depth, r["time [s]"])) for r in data[1:]]
            axes[1].plot([1e3 * t for t, _ in errors], [e for _, e in errors], style, color=colour,
                         label=f"hc = {hc:g} W/(m2 K), {probe}")
            late = max(abs(e) for t, e in errors if alpha * t / PATCH**2 >= 0.1)
            every = max(abs(e) for _, e in errors)
            last = data[-1]
            exact = slab.temperature(depth, last["time [s]"])
            table.append(f"| two-body hc = {hc:g} W/(m2 K), Bi = {slab.biot:.4g} | {probe} | {last['time [s]']:.4g} | "
                         f"{last[f'{probe} [K]']:.4f} | {exact:.4f} | {last[f'{probe} [K]'] - exact:+.4f} | {every:.4f} | {late:.4f} |")
    axes[0].set_xlabel("time [ms]")
    axes[0].set_ylabel("tool temperature [K]")
    axes[0].set_title("two-body test: FEM nodes (circles) vs Robin-slab series (lines)")
    axes[0].legend(fontsize=6)
    axes[1].axhline(0.1, color="k", lw=0.5)
    axes[1].axhline(-0.1, color="k", lw=0.5)
    axes[1].axvline(1e3 * 0.1 * PATCH**2 / alpha, color="k", ls=":", lw=0.8)
    axes[1].text(1e3 * 0.1 * PATCH**2 / alpha, 0.11, " Fo = 0.1", fontsize=7)
    axes[1].set_ylim(-0.15, 0.15)
    axes[1].set_xlabel("time [ms]")
    axes[1].set_ylabel("computed - series [K]")
    axes[1].set_title("difference at every window (tolerance +-0.1 K)")
    axes[1].legend(fontsize=6)
    figure.tight_layout()
    figure.savefig(out / "two_body.png", dpi=120)

    folder = runs / "perfect_contact"
    run("perfect_contact", folder, args.fem)
    data = rows(folder / "fem" / "probes.csv")
    expected = contact_temperature(effusivity(*TI), 1000.0, effusivity(*WC), 300.0)
    figure, axis = plt.subplots(figsize=(6, 4))
    axis.plot([1e6 * r["time [s]"] for r in data[1:]], [r["interface [K]"] for r in data[1:]], label="FEM interface node")
    axis.axhline(expected, color="k", ls="--", label=f"(e1 T1 + e2 T2)/(e1 + e2) = {expected:.2f} K")
    axis.axhspan(0.99 * expected, 1.01 * expected, color="0.9", label="1 %")
    axis.set_xlabel("time [us]")
    axis.set_ylabel("interface temperature [K]")
    axis.set_ylim(0.97 * expected, 1.03 * expected)
    axis.set_title("perfect contact, Ti6Al4V 1000 K / WC 300 K, hc = 1e8 W/(m2 K)")
    axis.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(out / "perfect_contact.png", dpi=120)
    compared = [r for r in data if r["time [s]"] >= 1e-5]
    worst = max(abs(r["interface [K]"] - expected) for r in compared)
    last = data[-1]
    table.append(f"| perfect contact, hc = 1e8 W/(m2 K) | interface | {last['time [s]']:.4g} | {last['interface [K]']:.4f} | "
                 f"{expected:.4f} | {last['interface [K]'] - expected:+.4f} | | {worst:.4f} (t >= 1e-5 s, {100 * worst / expected:.2f} %) |")
    print("\n".join(table))


if __name__ == "__main__":
    main()
