"""Reads the VTK XML files the solvers write (cosim::io): a .pvd series and .vtu point clouds or
triangle meshes, with their arrays in ASCII or in VTK's uncompressed "binary" format (base64 of a
UInt64 byte count and the little-endian values). Field names carry their unit: "temperature [K]".
"""

from __future__ import annotations

import base64
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np

_TYPES = {"Float32": np.float32, "Float64": np.float64, "Int64": np.int64, "UInt8": np.uint8,
          "Int32": np.int32, "UInt32": np.uint32}


def read_pvd(path: Path) -> list[tuple[float, Path]]:
    """The frames of a .pvd series: (time [s], .vtu path), in the file's order."""
    root = ElementTree.parse(path).getroot()
    return [(float(d.get("timestep")), Path(path).parent / d.get("file")) for d in root.iter("DataSet")]


def _values(array) -> np.ndarray:
    kind = _TYPES[array.get("type", "Float64")]
    text = array.text or ""
    if array.get("format", "ascii") == "ascii":
        return np.array(text.split(), dtype=kind)
    raw = base64.b64decode("".join(text.split()))
    size = int(np.frombuffer(raw[:8], dtype="<u8")[0])
    return np.frombuffer(raw[8:8 + size], dtype=np.dtype(kind).newbyteorder("<")).astype(kind)


def read_vtu(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Points (n x 3) [m] and the point fields by name ("temperature [K]" -> n, or n x k)."""
    root = ElementTree.parse(path).getroot()
    piece = root.find("UnstructuredGrid/Piece")
    if piece is None:
        raise ValueError(f"{path}: not a VTK UnstructuredGrid file")
    points_array = piece.find("Points/DataArray")
    if points_array is None:
        raise ValueError(f"{path}: no Points array")
    points = _values(points_array).astype(float).reshape(-1, 3)
    fields = {}
    point_data = piece.find("PointData")
    for array in point_data.iter("DataArray") if point_data is not None else []:
        components = int(array.get("NumberOfComponents", "1"))
        values = _values(array).astype(float)
        fields[array.get("Name", "")] = values.reshape(-1, components) if components > 1 else values
    return points, fields


def field(fields: dict[str, np.ndarray], name: str) -> np.ndarray:
    """The field called `name` (without its unit), e.g. field(fields, "temperature")."""
    for key, values in fields.items():
        if key.split(" [")[0] == name:
            return values
    raise KeyError(f"no field '{name}' (fields: {', '.join(k.split(' [')[0] for k in fields)})")
