"""What differential growth starts from when no object is given, and a mesh's one loop.

Growth needs irregular input: a perfectly regular mesh feels zero net force (docs/facts.md), so the
presets are jittered, seeded and reproducible. Units are the caller's (metres in the tools).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay

from .errors import InvalidInput
from .mesh import MeshArrays
from .meshops import edge_topology, triangulate


def disc_preset(radius: float, rings: int, seed: int) -> MeshArrays:
    """A triangulated disc of the given radius in the XY plane (normal +Z, counter-clockwise
    triangles): the centre and rings of 6 i points (i = 1..rings), jittered except the
    outer ring, Delaunay-triangulated; 1 + 3 rings (rings + 1) vertices."""
    rng = np.random.default_rng(seed)
    pts = [np.zeros((1, 2))]
    h = radius / rings
    for i in range(1, rings + 1):
        m = 6 * i
        t = 2 * np.pi * (np.arange(m) + rng.uniform(-0.15, 0.15, m) * (i < rings)) / m
        r = h * i + (rng.uniform(-0.12, 0.12, m) * h if i < rings else 0.0)
        pts.append(np.c_[r * np.cos(t), r * np.sin(t)])
    P = np.concatenate(pts)
    tri = Delaunay(P).simplices.astype(np.int64)
    a, b, c = P[tri[:, 0]], P[tri[:, 1]], P[tri[:, 2]]
    cw = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0] < 0
    tri[cw] = tri[cw][:, [0, 2, 1]]
    return MeshArrays.from_faces(np.c_[P, np.zeros(len(P))], tri)


def circle_preset(radius: float, points: int, seed: int) -> np.ndarray:
    """A closed jittered circle (points, 3) in the XY plane: angles jittered by up to 0.2 of
    a step, radii by up to 2 %."""
    rng = np.random.default_rng(seed)
    t = 2 * np.pi * (np.arange(points) + rng.uniform(-0.2, 0.2, points)) / points
    r = radius * (1.0 + rng.uniform(-0.02, 0.02, points))
    return np.c_[r * np.cos(t), r * np.sin(t), np.zeros(points)]


def curve_loop(mesh: MeshArrays, field: str) -> np.ndarray:
    """The one closed loop of a mesh: its wire edges, or else its faces' boundary; (m, 3)
    float64 in order along the loop. InvalidInput naming field for anything that is not
    exactly one simple closed loop."""
    E = mesh.edges.astype(np.int64)
    if mesh.n_faces:
        F, _ = triangulate(mesh)
        Ef, _, count = edge_topology(F, mesh.n_vertices)
        E = Ef[count == 1]
        if not len(E):
            raise InvalidInput(field, "the surface is closed: no boundary loop to grow as a curve")
    if len(E) < 3:
        raise InvalidInput(field, "needs a closed loop of at least 3 edges")
    used = np.unique(E)
    deg = np.bincount(E.ravel(), minlength=mesh.n_vertices)[used]
    if (deg != 2).any():
        raise InvalidInput(field, "is not one simple closed loop (a vertex joins != 2 edges)")
    nbr: dict[int, list[int]] = {}
    for u, v in E.tolist():
        nbr.setdefault(u, []).append(v)
        nbr.setdefault(v, []).append(u)
    start = int(E[0, 0])
    order, prev, cur = [start], -1, start
    while True:
        a, b = nbr[cur]
        nxt = a if a != prev else b
        if nxt == start:
            break
        order.append(nxt)
        prev, cur = cur, nxt
    if len(order) != len(used):
        raise InvalidInput(field, f"holds {len(used)} loop vertices in several loops; needs one")
    return mesh.vertices[np.array(order)].astype(np.float64)
