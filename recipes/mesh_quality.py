"""Mesh quality figures: edge lengths, coincident vertices, zero-area faces (exact counts).

- Edges: every distinct undirected edge of the polygons (consecutive corners) and every loose
  edge; lengths in float64 from the given coordinates.
- Coincident vertices: how many vertices a merge within `tolerance` would remove: vertices
  minus clusters, where a cluster joins vertices at most `tolerance` apart (transitively;
  cKDTree pairs among the distinct positions, so exact duplicates cost nothing).
- Zero-area faces: polygons whose area (sum of fan triangles) is at most
  tolerance x longest edge / 2, i.e. a triangle whose least height is at most the tolerance
  (exactly zero area always counts).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .errors import LimitExceeded
from .mesh import MeshArrays, fan_triangles

#: Most pairs of distinct positions within the tolerance that are clustered.
MAX_CLOSE_PAIRS = 20_000_000


def face_edges(mesh: MeshArrays) -> np.ndarray:
    """(e, 2) int64 distinct undirected edges of the faces and loose edges (sorted rows)."""
    cv = mesh.corner_verts.astype(np.int64)
    starts = mesh.face_starts.astype(np.int64)
    sizes = mesh.face_sizes.astype(np.int64)
    nxt = np.arange(len(cv), dtype=np.int64) + 1
    if len(sizes):
        last = starts + sizes - 1
        nxt[last] = starts
    pairs = np.stack([cv, cv[nxt]], axis=1) if len(cv) else np.zeros((0, 2), np.int64)
    pairs = np.concatenate([pairs, mesh.edges.astype(np.int64)])
    pairs = np.sort(pairs, axis=1)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    return np.unique(pairs, axis=0) if len(pairs) else pairs


def coincident_vertices(vertices: np.ndarray, tolerance: float) -> int:
    """Vertices a merge by distance (tolerance, m) would remove (see the module)."""
    v = np.asarray(vertices, np.float64)
    if not len(v):
        return 0
    uniq = np.unique(v, axis=0)
    removed = len(v) - len(uniq)
    if tolerance > 0 and len(uniq) > 1:
        tree = cKDTree(uniq)
        n = (int(tree.count_neighbors(tree, tolerance)) - len(uniq)) // 2
        if n > MAX_CLOSE_PAIRS:
            raise LimitExceeded("tolerance", f"{n:,} vertex pairs within it; use a smaller one")
        if n:
            pr = tree.query_pairs(tolerance, output_type="ndarray")
            g = coo_matrix((np.ones(len(pr)), (pr[:, 0], pr[:, 1])), shape=(len(uniq),) * 2)
            clusters, _ = connected_components(g, directed=False)
            removed += len(uniq) - clusters
    return int(removed)


def quality(mesh: MeshArrays, tolerance: float = 1e-9) -> dict[str, Any]:
    """Edge length range, coincident vertices and zero-area faces of a mesh (see the module).

    Returns {"edges", "edge_min", "edge_max", "edge_mean" (m, None without edges),
    "coincident_vertices", "zero_area_faces"}."""
    v = mesh.vertices.astype(np.float64)
    e = face_edges(mesh)
    out: dict[str, Any] = {"edges": len(e), "edge_min": None, "edge_max": None}
    out["edge_mean"] = None
    if len(e):
        length = np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1)
        out.update(
            edge_min=float(length.min()), edge_max=float(length.max()),
            edge_mean=float(length.mean()),
        )  # fmt: skip
    out["coincident_vertices"] = coincident_vertices(v, tolerance)
    tris, face = fan_triangles(mesh)
    nf = len(mesh.face_sizes)
    area = np.zeros(nf)
    longest = np.zeros(nf)
    if len(tris):
        t = v[tris]
        a = 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
        np.add.at(area, face, a)
        for i in range(3):
            ln = np.linalg.norm(t[:, (i + 1) % 3] - t[:, i], axis=1)
            np.maximum.at(longest, face, ln)
    zero = area <= 0.5 * tolerance * longest
    out["zero_area_faces"] = int(np.count_nonzero(zero & (mesh.face_sizes >= 3)))
    return out
