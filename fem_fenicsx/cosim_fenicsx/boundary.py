"""The tool mesh's checks and its boundary: counter-clockwise segments (interior on the left),
the physical groups of each segment, and the InterfaceDefinition arrays built from them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .msh import MshMesh


@dataclass
class Boundary:
    node_index: np.ndarray  # [N] mesh point index of boundary node k
    segments: np.ndarray  # [S, 2] boundary node indices (a, b): interior on the left
    segment_groups: list[set[str]]  # per segment: its physical group names


def check_mesh(mesh: MshMesh) -> None:
    """Orientation and degeneracy of every triangle, nodes used by no triangle (InputError)."""
    p = mesh.points[mesh.triangles]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    twice_area = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    longest = np.max(np.stack([np.sum(e1**2, 1), np.sum(e2**2, 1), np.sum((p[:, 2] - p[:, 1]) ** 2, 1)]), 0)
    degenerate = np.abs(twice_area) <= 2e-10 * longest
    if degenerate.any():
        raise InputError(f"{mesh.file}: triangle {mesh.triangle_tags[np.argmax(degenerate)]} is degenerate")
    if (twice_area < 0).any():
        raise InputError(f"{mesh.file}: triangle {mesh.triangle_tags[np.argmax(twice_area < 0)]} is clockwise "
                         "(inverted); the tool mesh must be counter-clockwise")
    used = np.zeros(len(mesh.points), dtype=bool)
    used[mesh.triangles.ravel()] = True
    if not used.all():
        raise InputError(f"{mesh.file}: node {mesh.node_tags[np.argmin(used)]} is used by no triangle")


def extract_boundary(mesh: MshMesh) -> Boundary:
    """Edges in one triangle only, directed as in their (counter-clockwise) triangle, chained
    into loops from the node of lowest tag; the groups come from the file's line elements."""
    t = mesh.triangles
    directed = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    undirected = np.sort(directed, axis=1)
    keys, inverse, counts = np.unique(undirected, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    if (counts > 2).any():
        a, b = keys[np.argmax(counts > 2)]
        raise InputError(f"{mesh.file}: the edge between nodes {mesh.node_tags[a]} and {mesh.node_tags[b]} "
                         "belongs to more than two triangles")
    edges = directed[counts[inverse] == 1]
    following = {}
    for a, b in edges:
        if int(a) in following:
            raise InputError(f"{mesh.file}: the boundary is pinched at node {mesh.node_tags[a]}")
        following[int(a)] = int(b)
    # Chain the edges into closed loops, each from its node of lowest tag.
    order, remaining = [], set(following)
    while remaining:
        start = min(remaining, key=lambda i: mesh.node_tags[i])
        node = start
        while True:
            remaining.discard(node)
            order.append(node)
            node = following[node]
            if node == start:
                break
            if node not in remaining:
                raise InputError(f"{mesh.file}: the boundary is not closed at node {mesh.node_tags[node]}")
    position = {node: k for k, node in enumerate(order)}
    segments = np.asarray([[position[a], position[following[a]]] for a in order], dtype=np.int64)

    groups_of_edge: dict[tuple[int, int], set[str]] = {}
    for (a, b), names in zip(mesh.lines, mesh.line_groups):
        groups_of_edge.setdefault((min(a, b), max(a, b)), set()).update(names)
    boundary_edges = {(min(a, b), max(a, b)) for a, b in edges}
    for (a, b), names in groups_of_edge.items():
        if (a, b) not in boundary_edges:
            raise InputError(f"{mesh.file}: group {', '.join(sorted(names))}: the line between nodes "
                             f"{mesh.node_tags[a]} and {mesh.node_tags[b]} is not on the boundary")
    node_index = np.asarray(order, dtype=np.int64)
    segment_groups = []
    for a, b in segments:
        i, j = node_index[a], node_index[b]
        segment_groups.append(groups_of_edge.get((min(i, j), max(i, j)), set()))
    return Boundary(node_index=node_index, segments=segments, segment_groups=segment_groups)


def require_groups(mesh: MshMesh, names: list[str], key: str) -> None:
    known = sorted(name for name, dim in mesh.group_dims.items() if dim == 1)
    for name in names:
        if name not in known:
            raise InputError(f"{mesh.file}: {key}: group '{name}' is not in the mesh "
                             f"(its line groups: {', '.join(known) or 'none'})")


def segments_in(boundary: Boundary, names: list[str]) -> np.ndarray:
    """Mask of the segments that belong to any of the groups."""
    wanted = set(names)
    return np.asarray([bool(groups & wanted) for groups in boundary.segment_groups], dtype=bool)
