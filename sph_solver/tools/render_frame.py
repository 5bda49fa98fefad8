#!/usr/bin/python3
"""Renders sph_solver particle frames (.vtu, listed in particles.pvd) to PNG with matplotlib:
one dot per particle, coloured by a point field (von Mises stress by default).

    sph_solver/tools/render_frame.py out/rings/particles.pvd --out out/rings/png
    sph_solver/tools/render_frame.py out/rings/particles.pvd --frame -1 --field temperature
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "launch"))
from vtk_files import read_pvd, read_vtu  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def pick_field(fields: dict[str, np.ndarray], wanted: str) -> tuple[str, np.ndarray]:
    for name, values in fields.items():
        if name.split(" [")[0] == wanted:
            if values.ndim == 2:  # a vector: its magnitude
                return f"|{name}|", np.linalg.norm(values, axis=1)
            return name, values
    known = ", ".join(n.split(" [")[0] for n in fields)
    raise SystemExit(f"no field '{wanted}' in the frame (fields: {known})")


def render(time: float, vtu: Path, field: str, png: Path, limits) -> None:
    points, fields = read_vtu(vtu)
    label, values = pick_field(fields, field)
    figure, axes = plt.subplots(figsize=(8, 6), dpi=120)
    # Marker diameter about one particle spacing (the median nearest-neighbour distance).
    sample = points[:: max(1, len(points) // 300), :2]
    gaps = np.linalg.norm(sample[:, None, :] - points[None, :, :2], axis=2)
    gaps[gaps == 0] = np.inf
    spacing = float(np.median(gaps.min(axis=1))) if len(points) > 1 else 1.0
    width_points = 0.75 * 8 * 72 * spacing / (limits[1] - limits[0]) if limits else 2.0
    size = max(0.5, width_points**2)
    scatter = axes.scatter(points[:, 0] * 1e3, points[:, 1] * 1e3, c=values, s=size,
                           cmap="viridis", linewidths=0)
    figure.colorbar(scatter, ax=axes, label=label)
    axes.set_aspect("equal")
    if limits is not None:
        axes.set_xlim(limits[0] * 1e3, limits[1] * 1e3)
        axes.set_ylim(limits[2] * 1e3, limits[3] * 1e3)
    axes.set_xlabel("x [mm]")
    axes.set_ylabel("y [mm]")
    axes.set_title(f"{vtu.name}: t = {time:.6g} s, {len(points)} particles")
    figure.tight_layout()
    figure.savefig(png)
    plt.close(figure)
    print(f"wrote {png}")


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pvd", type=Path, help="particles.pvd written by sph_solver")
    parser.add_argument("--frame", type=int, action="append",
                        help="frame index (negative from the end; repeatable); default: all")
    parser.add_argument("--field", default="von_mises", help="point field to colour by")
    parser.add_argument("--out", type=Path, help="folder for the PNG files (default: beside the .pvd)")
    args = parser.parse_args(argv)
    frames = read_pvd(args.pvd)
    if not frames:
        print(f"{args.pvd}: no frames", file=sys.stderr)
        return 2
    chosen = [frames[k] for k in args.frame] if args.frame else frames
    out = args.out or args.pvd.parent
    out.mkdir(parents=True, exist_ok=True)
    # One view for all frames: the bounding box of all of them, with a margin.
    boxes = [read_vtu(vtu)[0] for _, vtu in frames]
    both = np.vstack(boxes)
    low, high = both.min(axis=0), both.max(axis=0)
    margin = 0.05 * (high - low).max()
    limits = (low[0] - margin, high[0] + margin, low[1] - margin, high[1] + margin)
    for time, vtu in chosen:
        render(time, vtu, args.field, out / (vtu.stem + f"_{args.field}.png"), limits)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
