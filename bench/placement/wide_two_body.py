"""The placement benchmark's scene: launch/scenes/two_body.toml widened K times (a K x 0.3 mm wide
FEM patch of 40 K x 40 squares, 120 K x 6 SPH particles), the same physics (insulated sides: the
Robin-slab answer of the two-body test still holds at the probes), written with its mesh."""

from __future__ import annotations

import shutil
import subprocess
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BASE_SCENE = ROOT / "launch" / "scenes" / "two_body.toml"
PATCH_HEIGHT_M = 0.3e-3  # launch/meshes/two_body_patch.geo: L
PATCH_SQUARES = 40  # squares along L

GEO = """// The two-body FEM patch widened {widen} times (bench/placement/wide_two_body.py): W x L,
// structured {nx} x {ny} squares (two triangles each), groups contact (y = 0), sides, top.
W = {width!r};
L = {height!r};
Point(1) = {{0, 0, 0}};
Point(2) = {{W, 0, 0}};
Point(3) = {{W, L, 0}};
Point(4) = {{0, L, 0}};
Line(1) = {{1, 2}};
Line(2) = {{2, 3}};
Line(3) = {{3, 4}};
Line(4) = {{4, 1}};
Curve Loop(1) = {{1, 2, 3, 4}};
Plane Surface(1) = {{1}};
Transfinite Curve {{1, 3}} = {nx} + 1;
Transfinite Curve {{2, 4}} = {ny} + 1;
Transfinite Surface {{1}};
Physical Curve("contact") = {{1}};
Physical Curve("sides") = {{2, 4}};
Physical Curve("top") = {{3}};
Physical Surface("tool") = {{1}};
"""


class PrepareError(Exception):
    """The scene or its mesh cannot be made here (bad argument, gmsh missing or failing)."""


def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(item) for item in value) + "]"
    raise PrepareError(f"cannot write {type(value).__name__} {value!r} as TOML")


def toml_text(table: dict, prefix: str = "") -> str:
    """A TOML document of `table` (scalars, arrays of scalars, tables, arrays of tables)."""
    scalars = {k: v for k, v in table.items() if not isinstance(v, dict) and not
               (isinstance(v, list) and v and all(isinstance(item, dict) for item in v))}
    lines = [f"{key} = {toml_value(value)}" for key, value in scalars.items()]
    for key, value in table.items():
        if key in scalars:
            continue
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            lines += ["", f"[{name}]", toml_text(value, name + ".")]
        else:
            for item in value:
                lines += ["", f"[[{name}]]", toml_text(item, name + ".")]
    return "\n".join(lines).strip("\n")


def widened_scene(widen: int, mesh: Path) -> dict:
    """two_body.toml's tables with the width scaled by `widen` and the tool mesh at `mesh`."""
    if widen < 1:
        raise PrepareError(f"--widen {widen}: must be a whole number >= 1")
    with BASE_SCENE.open("rb") as stream:
        scene = tomllib.load(stream)
    width = widen * PATCH_HEIGHT_M
    scene["name"] = f"two_body_wide{widen}"
    scene["scene"]["description"] = (f"two_body widened {widen}x (bench/placement): "
                                     f"{120 * widen} x 6 particles, {40 * widen} x 40 FEM squares")
    domain = scene["sph"]["domain"]
    domain["max"][0] = width + (domain["max"][0] - PATCH_HEIGHT_M)
    (body,) = scene["sph"]["body"]
    body["max"][0] = width - (PATCH_HEIGHT_M - body["max"][0])
    for boundary in scene["sph"].get("boundary", []):  # the region holding the patch at 1000 K
        region = boundary["region"]
        region["max"][0] = width + (region["max"][0] - PATCH_HEIGHT_M)
    scene["tool"]["mesh"] = str(mesh)
    return scene


def prepare(widen: int, folder: Path) -> Path:
    """Writes two_body_wide<K>.toml (every time) and its .msh (gmsh, only when the .msh is missing)
    into `folder`; returns the scene's path."""
    folder.mkdir(parents=True, exist_ok=True)
    mesh = folder / f"two_body_wide{widen}_patch.msh"
    scene_file = folder / f"two_body_wide{widen}.toml"
    # Relative to the repository when inside it (the solvers run there): the folder carried to
    # another host, whose checkout lies elsewhere, then still names its mesh.
    mesh_in_scene = mesh.resolve()
    if mesh_in_scene.is_relative_to(ROOT):
        mesh_in_scene = mesh_in_scene.relative_to(ROOT)
    scene_file.write_text("# Written by bench/placement/wide_two_body.py; do not edit.\n" +
                          toml_text(widened_scene(widen, mesh_in_scene)) + "\n")
    if mesh.exists():
        return scene_file
    # Not <mesh>.geo: the launcher would re-mesh from that wherever its time stamp is newer (as
    # after a copy to a host without gmsh).
    geo = mesh.with_name(mesh.stem + ".source.geo")
    geo.write_text(GEO.format(widen=widen, width=widen * PATCH_HEIGHT_M, height=PATCH_HEIGHT_M,
                              nx=PATCH_SQUARES * widen, ny=PATCH_SQUARES))
    gmsh = shutil.which("gmsh")
    if not gmsh:
        raise PrepareError(f"{mesh} is missing and gmsh is not installed here: run "
                           f"`python3 bench/placement/placement.py --widen {widen} --prepare-only` "
                           f"where gmsh is (the build machine) and carry {folder}")
    temporary = mesh.with_name(mesh.stem + ".partial.msh")
    result = subprocess.run([gmsh, "-2", "-format", "msh41", str(geo), "-o", str(temporary), "-v", "1"],
                            capture_output=True, text=True)
    if result.returncode != 0:
        raise PrepareError(f"gmsh failed on {geo}: {result.stderr.strip()}")
    temporary.replace(mesh)
    return scene_file
