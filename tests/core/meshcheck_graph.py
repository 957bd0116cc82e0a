"""Independent checks shared by the graph-core tests (brute force on small inputs)."""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import minimum_spanning_tree
from scipy.spatial.distance import cdist


def brute_pairs(points: np.ndarray, d_max: float) -> set[tuple[int, int]]:
    """Every pair (i < j) with distance < d_max, from the full distance matrix."""
    d = cdist(points, points)
    i, j = np.nonzero(np.triu(d < d_max, 1))
    return set(zip(i.tolist(), j.tolist(), strict=True))


def brute_mst_length(points: np.ndarray) -> float:
    """MST length of the complete graph (scipy on the dense distance matrix)."""
    return float(minimum_spanning_tree(cdist(points, points)).sum())


def edge_set(edges: np.ndarray) -> set[tuple[int, int]]:
    e = np.sort(np.asarray(edges), axis=1)
    return set(map(tuple, e.tolist()))


def triangle_volumes(vertices: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Signed volume (t,) of the tetrahedron of each triangle with the origin."""
    v = vertices.astype(np.float64)
    return np.einsum("ij,ij->i", v[tris[:, 0]], np.cross(v[tris[:, 1]], v[tris[:, 2]])) / 6.0
