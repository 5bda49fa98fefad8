#!/usr/bin/env python3
"""Meshes every launch/meshes/*.geo whose .msh is missing or older, with gmsh (the launcher does
the same for one scene before it starts it). Used by the test suite's `launch_meshes` fixture, so
tests that start a solver directly on a shipped scene find its mesh in a fresh clone."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import cosim  # noqa: E402  (launch/cosim.py)


def main() -> int:
    try:
        for geo in sorted((cosim.ROOT / "launch" / "meshes").glob("*.geo")):
            cosim.mesh_if_missing({"tool": {"mesh": str(geo.with_suffix(".msh"))}})
    except cosim.LaunchError as error:
        print(f"launch/make_meshes.py: error: {error}", file=sys.stderr)
        return error.code
    return 0


if __name__ == "__main__":
    sys.exit(main())
