"""A small reader of Gmsh MSH 4.1 ASCII files: nodes, 3-node triangles, 2-node lines and their
physical groups (by name), with every defect an InputError naming file:line or the entity tag."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import InputError
from .files import read_text

TRIANGLE, LINE, POINT = 2, 1, 15


@dataclass
class MshMesh:
    file: str
    node_tags: np.ndarray  # [n] int64, the file's node tags
    points: np.ndarray  # [n, 2] float64 [m]
    triangles: np.ndarray  # [t, 3] int64 indices into points
    triangle_tags: np.ndarray  # [t] element tags
    lines: np.ndarray  # [l, 2] int64 indices into points
    line_groups: list[set[str]] = field(default_factory=list)  # per line: its physical group names
    group_dims: dict[str, int] = field(default_factory=dict)


class _Cursor:
    def __init__(self, file: str, lines: list[str]):
        self.file, self.lines, self.index = file, lines, 0

    def where(self) -> str:
        return f"{self.file}:{self.index}"

    def next(self) -> str:
        while self.index < len(self.lines):
            line = self.lines[self.index].strip()
            self.index += 1
            if line:
                return line
        raise InputError(f"{self.file}: unexpected end of file")

    def numbers(self, kind=int, count: int | None = None) -> list:
        line = self.next()
        try:
            values = [kind(word) for word in line.split()]
        except ValueError:
            raise InputError(f"{self.where()}: malformed number in '{line[:60]}'") from None
        if count is not None and len(values) != count:
            raise InputError(f"{self.where()}: expected {count} numbers, found {len(values)}")
        return values

    def expect(self, marker: str) -> None:
        line = self.next()
        if line != marker:
            raise InputError(f"{self.where()}: expected {marker}, found '{line[:60]}'")


def read_msh(file: str) -> MshMesh:
    text = read_text(file, "mesh file", "ascii")  # binary MSH is refused here (not ASCII)
    cursor = _Cursor(file, text.splitlines())

    names: dict[tuple[int, int], str] = {}
    entity_groups: dict[tuple[int, int], list[int]] = {}
    node_tags, coordinates = [], []
    triangles, triangle_tags, lines, line_entities = [], [], [], []
    seen_format = False
    while True:
        try:
            section = cursor.next()
        except InputError:
            break
        if section == "$MeshFormat":
            words = cursor.next().split()
            if len(words) < 3 or words[0] != "4.1":
                raise InputError(f"{cursor.where()}: MSH version {words[0] if words else '?'}: only 4.1 is read")
            if words[1] != "0":
                raise InputError(f"{cursor.where()}: binary MSH is not supported (file-type {words[1]})")
            cursor.expect("$EndMeshFormat")
            seen_format = True
        elif section == "$PhysicalNames":
            (count,) = cursor.numbers(int, 1)
            for _ in range(count):
                line = cursor.next()
                parts = line.split(maxsplit=2)
                if len(parts) != 3 or not parts[2].startswith('"'):
                    raise InputError(f"{cursor.where()}: malformed physical name '{line[:60]}'")
                try:
                    names[(int(parts[0]), int(parts[1]))] = parts[2].strip().strip('"')
                except ValueError:
                    raise InputError(f"{cursor.where()}: malformed physical name '{line[:60]}'") from None
            cursor.expect("$EndPhysicalNames")
        elif section == "$Entities":
            counts = cursor.numbers(int, 4)
            for dim, count in enumerate(counts):
                for _ in range(count):
                    words = cursor.next().split()
                    try:
                        tag = int(words[0])
                        first = 4 if dim == 0 else 7  # point: tag x y z; else tag + bounding box
                        ngroups = int(words[first])
                        groups = [int(w) for w in words[first + 1 : first + 1 + ngroups]]
                    except (ValueError, IndexError):
                        raise InputError(f"{cursor.where()}: malformed entity line") from None
                    entity_groups[(dim, tag)] = groups
            cursor.expect("$EndEntities")
        elif section == "$Nodes":
            blocks, total, _, _ = cursor.numbers(int, 4)
            for _ in range(blocks):
                _, _, parametric, count = cursor.numbers(int, 4)
                if parametric:
                    raise InputError(f"{cursor.where()}: parametric nodes are not supported")
                tags = [cursor.numbers(int, 1)[0] for _ in range(count)]
                coords = [cursor.numbers(float, 3) for _ in range(count)]
                node_tags += tags
                coordinates += coords
            if len(node_tags) != total:
                raise InputError(f"{cursor.where()}: $Nodes announces {total} nodes, holds {len(node_tags)}")
            cursor.expect("$EndNodes")
        elif section == "$Elements":
            blocks, _, _, _ = cursor.numbers(int, 4)
            for _ in range(blocks):
                dim, entity, kind, count = cursor.numbers(int, 4)
                if kind not in (TRIANGLE, LINE, POINT):
                    raise InputError(f"{cursor.where()}: element type {kind} (entity {dim}:{entity}): "
                                     "only P1 (3-node triangles, 2-node lines, points) is supported")
                width = {TRIANGLE: 4, LINE: 3, POINT: 2}[kind]
                for _ in range(count):
                    values = cursor.numbers(int, width)
                    if kind == TRIANGLE:
                        triangle_tags.append(values[0])
                        triangles.append(values[1:])
                    elif kind == LINE:
                        lines.append(values[1:])
                        line_entities.append(entity)
            cursor.expect("$EndElements")
        elif section.startswith("$"):
            end = "$End" + section[1:]
            while cursor.next() != end:  # a section we do not need ($Periodic, $NodeData, ...)
                pass
        else:
            raise InputError(f"{cursor.where()}: unexpected line '{section[:60]}' outside a section")
    if not seen_format:
        raise InputError(f"{file}: no $MeshFormat section: not an MSH file")
    if not triangles:
        raise InputError(f"{file}: the mesh has no triangles")

    tags = np.asarray(node_tags, dtype=np.int64)
    if len(np.unique(tags)) != len(tags):
        raise InputError(f"{file}: duplicate node tags")
    index_of = {int(tag): i for i, tag in enumerate(tags)}

    def to_index(element_nodes, what):
        try:
            return np.asarray([[index_of[n] for n in nodes] for nodes in element_nodes], dtype=np.int64)
        except KeyError as missing:
            raise InputError(f"{file}: {what} uses node {missing.args[0]}, which the file does not define") from None

    line_groups = [{names.get((1, g), str(g)) for g in entity_groups.get((1, e), [])} for e in line_entities]
    group_dims = {name: dim for (dim, _), name in names.items()}
    return MshMesh(file=file, node_tags=tags, points=np.asarray(coordinates, dtype=np.float64)[:, :2].copy(),
                   triangles=to_index(triangles, "a triangle"),
                   triangle_tags=np.asarray(triangle_tags, dtype=np.int64),
                   lines=to_index(lines, "a line") if lines else np.zeros((0, 2), dtype=np.int64),
                   line_groups=line_groups, group_dims=group_dims)
