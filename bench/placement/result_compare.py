"""Compares the results of two runs of the same coupled scene (probe temperatures, energies, the
per-window interface figures of both sides' CSV files), leaving out the columns that are timings:
two placements of the same kernels on the same kind of card must agree to round-off."""

from __future__ import annotations

import csv
import math
from pathlib import Path

# The result files of a coupled run (launch/cosim --out DIR) and the timing columns among them.
RESULT_FILES = ("fem/probes.csv", "fem/energy.csv", "sph/energy.csv", "sph/windows.csv")
TIMING_COLUMNS = frozenset({"exchange_wait [s]"})


class CompareError(Exception):
    """A result file is missing or unreadable."""


def read_columns(path: Path) -> dict[str, list[str]]:
    """The CSV file's columns by header, as text (so that "identical" means the same digits)."""
    try:
        with path.open(newline="") as stream:
            rows = list(csv.reader(stream))
    except OSError as error:
        raise CompareError(f"{path}: {error.strerror}") from None
    if not rows:
        raise CompareError(f"{path}: empty (no header)")
    header, body = rows[0], rows[1:]
    for number, row in enumerate(body, start=2):
        if len(row) != len(header):
            raise CompareError(f"{path}:{number}: {len(row)} fields, the header has {len(header)}")
    return {name: [row[i] for row in body] for i, name in enumerate(header)}


def compare_file(first: Path, second: Path) -> dict:
    """Largest differences between two runs' copies of one CSV file, over the result columns:
    max_abs_difference (in the column's unit), max_relative_difference (the difference over the
    column's largest magnitude in either run), the worst column, and `identical` (same text)."""
    a, b = read_columns(first), read_columns(second)
    if list(a) != list(b):
        return {"comparable": False, "reason": f"columns differ: {list(a)} vs {list(b)}"}
    rows_a, rows_b = len(next(iter(a.values()), [])), len(next(iter(b.values()), []))
    if rows_a != rows_b:
        return {"comparable": False, "reason": f"{rows_a} rows vs {rows_b} rows"}
    result = {"comparable": True, "rows": rows_a, "identical": True, "max_abs_difference": 0.0,
              "max_relative_difference": 0.0, "worst_column": None}
    for name in a:
        if name in TIMING_COLUMNS:
            continue
        values_a, values_b = [float(v) for v in a[name]], [float(v) for v in b[name]]
        if a[name] != b[name]:
            result["identical"] = False
        scale = max((abs(v) for v in values_a + values_b if math.isfinite(v)), default=0.0)
        for x, y in zip(values_a, values_b):
            if not (math.isfinite(x) and math.isfinite(y)):
                if not (x == y or (math.isnan(x) and math.isnan(y))):
                    return {"comparable": False, "reason": f"column {name}: {x} vs {y}"}
                continue
            difference = abs(x - y)
            relative = difference / scale if scale > 0 else 0.0
            if relative > result["max_relative_difference"] or (
                    relative == result["max_relative_difference"] and difference > result["max_abs_difference"]):
                result["worst_column"] = name
            result["max_abs_difference"] = max(result["max_abs_difference"], difference)
            result["max_relative_difference"] = max(result["max_relative_difference"], relative)
    return result


def compare_runs(first: Path, second: Path) -> dict:
    """compare_file for every result file of two run folders; "agree_within" is left to the caller."""
    files = {name: compare_file(first / name, second / name) for name in RESULT_FILES}
    comparable = all(entry["comparable"] for entry in files.values())
    return {
        "files": files,
        "comparable": comparable,
        "identical": comparable and all(entry["identical"] for entry in files.values()),
        "max_relative_difference":
            max(entry["max_relative_difference"] for entry in files.values()) if comparable else math.inf,
    }
