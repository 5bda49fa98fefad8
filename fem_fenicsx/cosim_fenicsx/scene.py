"""Scene files (TOML) checked at the door: --set overrides, the language-neutral canonical text
and its FNV-1a 64-bit hash (docs/protocol.md "Scene hash"), and typed, ranged reads whose errors
name file:line and key; keys of our own tables that nobody reads are errors."""

from __future__ import annotations

import datetime
import math
import re
import tomllib
from dataclasses import dataclass

from .errors import InputError
from .files import read_text

FNV_OFFSET = 14695981039346656037
FNV_PRIME = 1099511628211


def fnv1a64(data: bytes) -> int:
    value = FNV_OFFSET
    for byte in data:
        value ^= byte
        value = (value * FNV_PRIME) & 0xFFFFFFFFFFFFFFFF
    return value


# ------------------------------------------------------------------------------- canonical text


def _value_text(value, path: str) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "%.17g" % value
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
        return '"' + escaped + '"'
    if isinstance(value, list):
        if any(isinstance(element, dict) for element in value):
            raise InputError(f"scene: {path}: an array that mixes tables and other values")
        return "[" + ",".join(_value_text(element, path) for element in value) + "]"
    if isinstance(value, (datetime.date, datetime.time, datetime.datetime)):
        raise InputError(f"scene: {path}: date/time values are not allowed in a scene")
    raise InputError(f"scene: {path}: a value of unknown type {type(value).__name__}")


def _is_array_of_tables(value) -> bool:
    return isinstance(value, list) and len(value) > 0 and all(isinstance(e, dict) for e in value)


def _flatten(table: dict, prefix: str, lines: list[tuple[str, str]]) -> None:
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            if value:
                _flatten(value, path, lines)
            else:
                lines.append((path, "{}"))
        elif _is_array_of_tables(value):
            for index, element in enumerate(value):
                element_path = f"{path}[{index}]"
                if element:
                    _flatten(element, element_path, lines)
                else:
                    lines.append((element_path, "{}"))
        else:
            lines.append((path, _value_text(value, path)))


def canonical_text(root: dict) -> str:
    """Lines `path=value\\n` over every leaf, sorted by the UTF-8 bytes of the path."""
    lines: list[tuple[str, str]] = []
    _flatten(root, "", lines)
    lines.sort(key=lambda line: line[0].encode("utf-8"))
    return "".join(f"{path}={text}\n" for path, text in lines)


def canonical_hash(root: dict) -> int:
    return fnv1a64(canonical_text(root).encode("utf-8"))


# ------------------------------------------------------------------------------------ loading


def apply_override(root: dict, assignment: str) -> None:
    """`dotted.key=value`: the value parsed as TOML (`value = <text>`), else a plain string."""
    origin = f"--set {assignment}"
    equals = assignment.find("=")
    if equals <= 0:
        raise InputError(f"{origin}: expected key=value (for example fem.time_step=1e-7)")
    key, text = assignment[:equals], assignment[equals + 1 :]
    try:
        parsed = tomllib.loads("value = " + text)
        if set(parsed) != {"value"}:
            raise ValueError("more than one value")
        value = parsed["value"]
    except (tomllib.TOMLDecodeError, ValueError):
        value = text
    parts = key.split(".")
    table = root
    for depth, part in enumerate(parts):
        if not part:
            raise InputError(f"{origin}: empty key component")
        if depth == len(parts) - 1:
            table[part] = value
            return
        child = table.setdefault(part, {})
        if not isinstance(child, dict):
            raise InputError(f"{origin}: '{part}' is not a table in the scene")
        table = child


class _LineFinder:
    """Finds the line of a key in the file text (tomllib gives no positions): the header of its
    table (the i-th [[array]] header for an element), then the first `key =` after it."""

    def __init__(self, text: str):
        self.lines = text.splitlines()

    @staticmethod
    def _header(line: str):
        match = re.match(r"^\s*(\[\[?)\s*([^\]]+?)\s*\]\]?\s*(#.*)?$", line)
        if not match:
            return None
        return match.group(1) == "[[", re.sub(r"\s*\.\s*", ".", match.group(2)).replace('"', "")

    def line_of(self, table_path: str, key: str | None) -> int | None:
        # table_path like "fem.probe[1]" or "fem.boundary"; "" is the root.
        wanted = re.sub(r"\[\d+\]", "", table_path)
        index_match = re.findall(r"\[(\d+)\]$", table_path)
        wanted_index = int(index_match[0]) if index_match else None
        current, count, start = "", {}, 0 if table_path == "" else None
        for number, line in enumerate(self.lines):
            header = self._header(line)
            if header is not None:
                is_array, name = header
                if start is not None and current == wanted:
                    break  # left the wanted table
                current = name
                if name == wanted:
                    count[name] = count.get(name, -1) + 1
                    if wanted_index is None or count[name] == wanted_index:
                        start = number
                        if key is None:
                            return number + 1
                continue
            if start is not None and current == (wanted if table_path else "") and key is not None:
                if re.match(r"^\s*" + re.escape(key) + r"\s*=", line):
                    return number + 1
        return start + 1 if start is not None and table_path else None


@dataclass(frozen=True)
class Range:
    low: float = -math.inf
    high: float = math.inf
    low_inclusive: bool = True
    high_inclusive: bool = True

    def contains(self, value: float) -> bool:
        if not math.isfinite(value):
            return False
        above = value >= self.low if self.low_inclusive else value > self.low
        below = value <= self.high if self.high_inclusive else value < self.high
        return above and below

    def describe(self) -> str:
        def bound(v):
            return ("-inf" if v < 0 else "inf") if math.isinf(v) else f"{v:g}"

        left = "[" if self.low_inclusive and not math.isinf(self.low) else "("
        right = "]" if self.high_inclusive and not math.isinf(self.high) else ")"
        return f"{left}{bound(self.low)}, {bound(self.high)}{right}"


POSITIVE = Range(0.0, math.inf, low_inclusive=False)
NON_NEGATIVE = Range(0.0)
ANY = Range()


class Scene:
    """A parsed scene with its overrides applied; `root` hands out checked sections."""

    def __init__(self, file: str, overrides: list[str] | None = None):
        self.file = file
        text = read_text(file, "scene file", "utf-8")
        try:
            self.data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as error:
            raise InputError(f"{file}: {error}") from None
        self.overridden: set[str] = set()
        for assignment in overrides or []:
            apply_override(self.data, assignment)
            self.overridden.add(assignment.split("=", 1)[0])
        self._lines = _LineFinder(text)
        self.read_keys: set[str] = set()

    def canonical_text(self) -> str:
        return canonical_text(self.data)

    def canonical_hash(self) -> int:
        return canonical_hash(self.data)

    def section(self, path: str) -> "Section":
        table = self.data
        for part in path.split(".") if path else []:
            table = table.get(part, {})
            if not isinstance(table, dict):
                raise InputError(f"{self.file}: {path}: expected a table")
        return Section(self, table, path)

    def where(self, table_path: str, key: str | None) -> str:
        full = f"{table_path}.{key}" if table_path and key else (key or table_path)
        if any(o == full or o.startswith(full + ".") for o in self.overridden):
            return "--set"
        line = self._lines.line_of(table_path, key)
        return f"{self.file}:{line if line else '?'}"

    def check_all_keys_known(self, owned: list[str]) -> None:
        """Every key under the tables we own must have been read (misspelt keys are errors)."""
        problems: list[str] = []

        def visit(table: dict, path: str) -> None:
            for key, value in table.items():
                full = f"{path}.{key}" if path else key
                if full not in self.read_keys:
                    problems.append(f"{self.where(path, key)}: unknown key '{full}'")
                    continue
                if isinstance(value, dict):
                    visit(value, full)
                elif _is_array_of_tables(value):
                    for index, element in enumerate(value):
                        visit(element, f"{full}[{index}]")

        for path in owned:
            table = self.data
            for part in path.split("."):
                table = table.get(part) if isinstance(table, dict) else None
            if isinstance(table, dict):
                visit(table, path)
        if problems:
            raise InputError("; ".join(problems) + " (misspelt keys are errors)")


class Section:
    """One table of the scene; every read marks its key as known and checks type and range."""

    def __init__(self, scene: Scene, table: dict, path: str):
        self.scene, self.table, self.path = scene, table, path
        if path:
            scene.read_keys.add(path)

    def _full(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def fail(self, key: str | None, message: str):
        raise InputError(f"{self.scene.where(self.path, key)}: {self._full(key) if key else self.path}: {message}")

    def has(self, key: str) -> bool:
        self.scene.read_keys.add(self._full(key))
        return key in self.table

    def number(self, key: str, unit: str, allowed: Range = ANY, default: float | None = None) -> float:
        if not self.has(key):
            if default is None:
                self.fail(key, f"required number [{unit}] is missing, allowed range {allowed.describe()}")
            return default
        value = self.table[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"expected a number [{unit}]")
        value = float(value)
        if not allowed.contains(value):
            self.fail(key, f"{value:g} [{unit}] is outside the allowed range {allowed.describe()}")
        return value

    def string(self, key: str, default: str | None = None, choices: tuple[str, ...] | None = None) -> str:
        if not self.has(key):
            if default is None:
                self.fail(key, "required string is missing")
            return default
        value = self.table[key]
        if not isinstance(value, str):
            self.fail(key, "expected a string")
        if choices is not None and value not in choices:
            self.fail(key, f"'{value}' is not one of: {', '.join(choices)}")
        return value

    def group_list(self, key: str, default: str | None = None) -> list[str]:
        """A comma-separated list of mesh group names ("rake, edge")."""
        text = self.string(key, default)
        return [name.strip() for name in text.split(",") if name.strip()]

    def vector2(self, key: str, unit: str, default: tuple[float, float] | None = None) -> tuple[float, float]:
        if not self.has(key):
            if default is None:
                self.fail(key, f"required pair of numbers [{unit}] is missing")
            return default
        value = self.table[key]
        if (not isinstance(value, list) or len(value) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)
                or not all(math.isfinite(float(v)) for v in value)):
            self.fail(key, f"expected two finite numbers [{unit}], e.g. [0.0, 1e-4]")
        return float(value[0]), float(value[1])

    def section(self, key: str) -> "Section":
        self.scene.read_keys.add(self._full(key))
        value = self.table.get(key, {})
        if not isinstance(value, dict):
            self.fail(key, "expected a table")
        return Section(self.scene, value, self._full(key))

    def tables(self, key: str) -> list["Section"]:
        """An array of tables ([[fem.probe]]); absent is empty."""
        if not self.has(key):
            return []
        value = self.table[key]
        if not isinstance(value, list) or not all(isinstance(e, dict) for e in value):
            self.fail(key, f"expected an array of tables ([[{self._full(key)}]])")
        return [Section(self.scene, element, f"{self._full(key)}[{i}]") for i, element in enumerate(value)]

    def skip(self, key: str) -> None:
        """A key that fem_solver reads for its own numerics and this partner does not need."""
        self.scene.read_keys.add(self._full(key))

    def skip_table(self, key: str) -> None:
        """A whole table that belongs to another program (every key under it is known)."""
        def mark(value, path):
            self.scene.read_keys.add(path)
            if isinstance(value, dict):
                for child, item in value.items():
                    mark(item, f"{path}.{child}")
            elif _is_array_of_tables(value):
                for index, element in enumerate(value):
                    mark(element, f"{path}[{index}]")

        mark(self.table.get(key), self._full(key))
