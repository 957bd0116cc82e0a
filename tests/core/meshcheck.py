"""Independent watertightness check for tests: every undirected edge is used by exactly two
faces, once in each direction; volume by the divergence theorem over fan triangles."""

from __future__ import annotations

from collections import Counter

import numpy as np

from recipes.mesh import MeshArrays


def directed_edges(mesh: MeshArrays) -> list[tuple[int, int]]:
    out = []
    for face in mesh.face_list():
        out += [(face[i], face[(i + 1) % len(face)]) for i in range(len(face))]
    return out


def is_watertight(mesh: MeshArrays) -> bool:
    """True when each directed edge appears once and its reverse once (closed, oriented)."""
    count = Counter(directed_edges(mesh))
    return all(c == 1 and count.get((b, a), 0) == 1 for (a, b), c in count.items())


def signed_volume(mesh: MeshArrays) -> float:
    v = mesh.vertices.astype(np.float64)
    total = 0.0
    for face in mesh.face_list():
        p0 = v[face[0]]
        for i in range(1, len(face) - 1):
            total += float(np.dot(p0, np.cross(v[face[i]], v[face[i + 1]]))) / 6.0
    return total
