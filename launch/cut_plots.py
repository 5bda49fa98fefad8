#!/usr/bin/python3
"""The PNG plots of a cut's run folder (launch/cosim writes them at the end of a cutting scene):
forces against cut length, the temperature along the rake face, the tool's probe histories,
the chip coloured by temperature and by plastic strain, the chip thickness and the energy
balance. Reads the CSV files and particle frames of docs/cutting.md.

    launch/cut_plots.py runs/cutting_ti6al4v-20261219-120000
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from vtk_files import field, read_pvd, read_vtu  # noqa: E402

# Table 4 of the seed paper (Sima et al.): the experiment the cut is compared with.
EXPERIMENT = {"cutting_force_N_per_mm": 193.48, "passive_force_N_per_mm": 122.47,
              "chip_thickness_max_um": 160.0, "chip_thickness_min_um": 87.0}


def rows(path: Path) -> list[dict[str, float]]:
    with path.open() as stream:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(stream)]


def column(table: list[dict[str, float]], name: str) -> np.ndarray:
    return np.array([row[name] for row in table])


def save(figure, path: Path) -> Path:
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return path


def plot_forces(run: Path, results: dict) -> Path | None:
    path = run / "sph" / "forces.csv"
    if not path.exists():
        return None
    table = rows(path)
    cut = column(table, "cut_length [m]") * 1e3
    figure, axes = plt.subplots(figsize=(8, 4.5))
    for name, label, colour in (("cutting_force [N/m]", "Fc", "tab:blue"),
                                ("passive_force [N/m]", "Fp", "tab:orange")):
        axes.plot(cut, column(table, name) * 1e-3, color=colour, lw=0.8, label=f"{label} (window mean)")
    for key, label, colour in (("cutting_force_N_per_mm", "Fc", "tab:blue"),
                               ("passive_force_N_per_mm", "Fp", "tab:orange")):
        value = results.get(key)
        if value is not None and math.isfinite(value) and len(cut):
            axes.hlines(value, 0.5 * cut[-1], cut[-1], colors=colour, lw=2,
                        label=f"{label} steady mean {value:.1f} N/mm")
        axes.axhline(EXPERIMENT[key], color=colour, ls="--", lw=1, label=f"{label} experiment {EXPERIMENT[key]} N/mm")
    axes.set_xlabel("cut length [mm]")
    axes.set_ylabel("specific force on the tool [N/mm]")
    axes.set_xlim(left=0)
    axes.legend(fontsize=7, loc="lower right")
    axes.set_title("forces on the tool")
    return save(figure, run / "forces.png")


def plot_rake_face(run: Path) -> Path | None:
    path = run / "sph" / "rake_face.csv"
    if not path.exists():
        return None
    table = rows(path)
    if not table:
        return None
    figure, axes = plt.subplots(figsize=(7, 4))
    axes.plot(column(table, "distance_from_edge_point [m]") * 1e6, column(table, "tool_temperature [K]"), "o-", ms=2)
    axes.set_xlabel("distance from the edge point along the rake face [um]")
    axes.set_ylabel("tool temperature [K]")
    axes.set_xlim(0, min(300, axes.get_xlim()[1]))
    axes.set_title("temperature along the rake face at the end of the cut")
    return save(figure, run / "rake_face_temperature.png")


def plot_probes(run: Path) -> Path | None:
    path = run / "fem" / "probes.csv"
    if not path.exists():
        return None
    table = rows(path)
    figure, axes = plt.subplots(figsize=(7, 4))
    time = column(table, "time [s]") * 1e6
    for name in table[0]:
        if name.endswith("[K]") and name != "peak_tool_temperature [K]":
            axes.plot(time, column(table, name), label=name.split(" [")[0])
    if "peak_tool_temperature [K]" in table[0]:
        axes.plot(time, column(table, "peak_tool_temperature [K]"), "k--", lw=0.8, label="tool peak")
    axes.set_xlabel("time [us]")
    axes.set_ylabel("temperature [K]")
    axes.legend(fontsize=8)
    axes.set_title("tool temperature histories")
    return save(figure, run / "tool_probes.png")


def scene_value(run: Path, *keys):
    """A value of the scene as run (scene.toml in the run folder), or None."""
    import tomllib

    try:
        value = tomllib.loads((run / "scene.toml").read_text())
        for key in keys:
            value = value[key]
        return value
    except (OSError, KeyError, IndexError, TypeError, ValueError):
        return None


def particle_spacing(run: Path) -> float | None:
    """sph.dx [m]."""
    value = scene_value(run, "sph", "dx")
    return float(value) if value is not None else None


def uncut_surface(run: Path) -> float | None:
    """The workpiece's top at t = 0 [m] (a cut's derived body)."""
    value = scene_value(run, "sph", "body", 0, "max")
    return float(value[1]) if value is not None else None


def plot_chip(run: Path, name: str, label: str) -> Path | None:
    pvd = run / "sph" / "particles.pvd"
    if not pvd.exists():
        return None
    frames = [f for f in read_pvd(pvd) if f[1].name != "particles_last_good.vtu"] or read_pvd(pvd)
    time, vtu = frames[-1]
    points, fields = read_vtu(vtu)
    values = field(fields, name)
    forces = run / "sph" / "forces.csv"
    x_tool = rows(forces)[-1]["tool_position_x [m]"] if forces.exists() else float(np.median(points[:, 0]))
    # The cutting zone and the whole chip: from 0.3 mm behind the tool's edge point to 0.5 mm
    # ahead, from 0.25 mm below the uncut surface to the chip's top.
    ahead = points[:, 0] > x_tool - 0.3e-3
    top = points[ahead, 1].max() if ahead.any() else points[:, 1].max()
    surface = min(uncut_surface(run) or top, top)
    window = (x_tool - 0.3e-3, x_tool + 0.5e-3, max(points[:, 1].min(), surface - 0.25e-3), top + 0.02e-3)
    near = ((points[:, 0] > window[0]) & (points[:, 0] < window[1]) & (points[:, 1] > window[2])
            & (points[:, 1] < window[3]))
    aspect = (window[3] - window[2]) / (window[1] - window[0])
    width = 7.0
    figure, axes = plt.subplots(figsize=(width, min(12.0, max(3.0, 0.85 * width * aspect + 0.8))))
    spacing = particle_spacing(run) or 0.01 * (window[1] - window[0])
    size = max(0.2, (0.7 * width * 72 * spacing / (window[1] - window[0])) ** 2)  # a dot per spacing
    scatter = axes.scatter(points[near, 0] * 1e3, points[near, 1] * 1e3, c=values[near], s=size,
                           cmap="inferno" if name == "temperature" else "viridis", linewidths=0)
    figure.colorbar(scatter, ax=axes, label=label)
    axes.axvline(x_tool * 1e3, color="0.5", lw=0.5, ls=":")
    axes.set_aspect("equal")
    axes.set_xlim(window[0] * 1e3, window[1] * 1e3)
    axes.set_ylim(window[2] * 1e3, window[3] * 1e3)
    axes.set_xlabel("x [mm]")
    axes.set_ylabel("y [mm]")
    axes.set_title(f"t = {time * 1e6:.1f} us ({vtu.name}); dotted: the tool's edge point", fontsize=9)
    return save(figure, run / f"chip_{name}.png")


def plot_chip_thickness(run: Path) -> Path | None:
    path = run / "sph" / "chip.csv"
    if not path.exists():
        return None
    table = [r for r in rows(path) if math.isfinite(r["chip_thickness_max [m]"])]
    if not table:
        return None
    figure, axes = plt.subplots(figsize=(7, 4))
    cut = column(table, "cut_length [m]") * 1e3
    for name, label in (("chip_thickness_max [m]", "max"), ("chip_thickness_min [m]", "min"),
                        ("chip_thickness_mean [m]", "mean")):
        axes.plot(cut, column(table, name) * 1e6, "o-", ms=3, label=label)
    axes.axhline(EXPERIMENT["chip_thickness_max_um"], color="tab:blue", ls="--", lw=1, label="experiment max")
    axes.axhline(EXPERIMENT["chip_thickness_min_um"], color="tab:orange", ls="--", lw=1, label="experiment min")
    axes.set_xlabel("cut length [mm]")
    axes.set_ylabel("chip thickness [um]")
    axes.legend(fontsize=8)
    axes.set_title("chip thickness (from the free surface, docs/cutting_measures.md)")
    return save(figure, run / "chip_thickness.png")


def plot_energy(run: Path) -> Path | None:
    path = run / "sph" / "energy.csv"
    if not path.exists():
        return None
    table = rows(path)
    if "tool_work [J/m]" not in table[0]:
        return None
    time = column(table, "time [s]") * 1e6
    figure, axes = plt.subplots(figsize=(7, 4))
    axes.plot(time, column(table, "tool_work [J/m]"), "k", label="work of the tool")
    axes.plot(time, column(table, "heat_made [J/m]"), label="heat made (plastic + friction)")
    axes.plot(time, column(table, "workpiece_heat [J/m]") + column(table, "tool_heat [J/m]"),
              label="heat in both bodies")
    axes.plot(time, column(table, "kinetic [J/m]") + column(table, "elastic [J/m]"), label="kinetic + elastic")
    axes.plot(time, column(table, "balance_residual [J/m]"), ":", label="residual")
    axes.set_xlabel("time [us]")
    axes.set_ylabel("energy per unit depth [J/m]")
    axes.legend(fontsize=8)
    axes.set_title("energy balance")
    return save(figure, run / "energy_balance.png")


def make_plots(run: Path) -> list[Path]:
    summary_path = run / "sph" / "summary.json"
    results = json.loads(summary_path.read_text()).get("results", {}) if summary_path.exists() else {}
    made = [plot_forces(run, results), plot_rake_face(run), plot_probes(run),
            plot_chip(run, "temperature", "temperature [K]"),
            plot_chip(run, "plastic_strain", "plastic strain [1]"), plot_chip_thickness(run),
            plot_energy(run)]
    return [p for p in made if p is not None]


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="the run folder (with sph/ and, coupled, fem/)")
    args = parser.parse_args(argv)
    if not (args.run / "sph").is_dir():
        print(f"{args.run}: no sph/ folder (not a run of launch/cosim)", file=sys.stderr)
        return 2
    for path in make_plots(args.run):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
