"""Euclidean minimum spanning tree of a point cloud (catalogue Sez. 12.4:
server/catalogue/techniques/minimum-spanning-tree.toml).

The catalogue runs Kruskal (1956) with a heap over all N^2/2 pairs in Python (docs/facts.md:
1.35 s for 2,000 points). Every Euclidean MST is a subgraph of the Delaunay triangulation
(Shamos & Hoey 1975, in any dimension), so the MST of the Delaunay graph — O(n) edges — is the
EMST: Qhull (Barber et al. 1996) gives the Delaunay edges, scipy.sparse.csgraph's
minimum_spanning_tree (Kruskal) the tree, O(n log n) in all.

Degenerate clouds, where the full-dimensional Delaunay does not exist:
- exact duplicates are merged first (lexsort of the rows) and each copy is hung on its
  representative by a zero-length edge;
- points that span a lower-dimensional affine subspace (collinear, coplanar in 3D) are
  triangulated in that subspace (principal axes from an SVD): a line gives the sorted chain,
  a plane a 2D Delaunay — still exact, since the points lie in it;
- points Qhull drops as numerically coincident with another (within its tolerance) are hung
  on their nearest point; that edge is near zero and belongs to an EMST up to that tolerance.
A k-nearest-neighbour graph is not used: it is not guaranteed to contain the EMST (nor to be
connected).

csgraph treats explicit zeros as missing edges; every weight is therefore offset by a tiny
constant (1e-300), which keeps zero-length edges and does not change which tree is minimal
(all spanning trees have n-1 edges, and a constant offset preserves the edge order).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import minimum_spanning_tree

from .delaunay import delaunay_graph_edges
from .errors import InvalidInput, LimitExceeded, ToolError
from .graph import Graph, components, sort_edges

#: Most points for an EMST (3D Delaunay memory).
MAX_POINTS = 1_000_000


def _as_points(value: Any) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInput("points", f"must be a list of 2D or 3D points ({exc})") from None
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise InvalidInput("points", f"must be a list of 2D or 3D points, got shape {arr.shape}")
    if len(arr) < 1:
        raise InvalidInput("points", "needs at least 1 point, got 0")
    if len(arr) > MAX_POINTS:
        raise LimitExceeded("points", f"has {len(arr):,} points, at most {MAX_POINTS:,} allowed")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        raise InvalidInput(f"points[{int(np.argmax(bad))}]", "coordinates must be finite numbers")
    return arr


def euclidean_mst(points: Any) -> Graph:
    """Euclidean minimum spanning tree of points (n, 2) or (n, 3), 1 <= n <= 1,000,000.

    Returns Graph(nodes = points as (n, 3) float64 (2D input gets z = 0), edges (n-1, 2)
    int64 with i < j, sorted by (i, j)). graph.lengths().sum() is the tree's length (model
    units). Duplicates and lower-dimensional clouds are handled (see the module notes).
    """
    pts = _as_points(points)
    n, dims = pts.shape
    nodes = pts if dims == 3 else np.column_stack([pts, np.zeros(n)])
    if n == 1:
        return Graph(nodes=nodes, edges=np.zeros((0, 2), np.int64))
    rep, uniq_idx = _unique_rows(pts)
    upts = pts[uniq_idx]
    cand = delaunay_graph_edges(upts)
    tree_edges = _mst_of(upts, cand)
    edges = [uniq_idx[tree_edges]]
    dup = np.flatnonzero(rep != np.arange(n))
    if len(dup):
        edges.append(np.stack([rep[dup], dup], axis=1))
    e = sort_edges(np.concatenate(edges), n)
    if len(e) != n - 1 or components(n, e)[0] != 1:  # a guard: should never trigger
        raise ToolError(None, f"EMST construction failed: {len(e)} edges for {n} points")
    return Graph(nodes=nodes, edges=e)


def _unique_rows(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(representative per point (n,), sorted unique representatives' indices (u,)).

    Exact duplicates found by a lexsort of the rows (no np.unique(axis=0))."""
    n = len(pts)
    order = np.lexsort(pts.T[::-1])
    sp = pts[order]
    new = np.ones(n, bool)
    new[1:] = (sp[1:] != sp[:-1]).any(axis=1)
    group = np.cumsum(new) - 1
    first_of_group = order[new]
    rep = np.empty(n, np.int64)
    rep[order] = first_of_group[group]
    return rep, np.sort(first_of_group)


def _mst_of(pts: np.ndarray, cand: np.ndarray) -> np.ndarray:
    """MST edges (u-1, 2) of the candidate graph weighted by Euclidean length."""
    u = len(pts)
    if u == 1:
        return np.zeros((0, 2), np.int64)
    w = np.linalg.norm(pts[cand[:, 0]] - pts[cand[:, 1]], axis=1) + 1e-300
    g = coo_matrix((w, (cand[:, 0], cand[:, 1])), shape=(u, u)).tocsr()
    t = minimum_spanning_tree(g).tocoo()
    return np.stack([t.row.astype(np.int64), t.col.astype(np.int64)], axis=1)


def mst_length(points: Any) -> float:
    """Total length (model units) of the Euclidean MST of points (n, 2|3)."""
    g = euclidean_mst(points)
    return float(g.lengths().sum())
