"""Euclidean minimum spanning tree of a point cloud (catalogue Sez. 12.4:
server/catalogue/techniques/minimum-spanning-tree.toml).

The catalogue runs Kruskal (1956) with a heap over all N^2/2 pairs in Python (docs/facts.md:
1.35 s for 2,000 points). Here: Boruvka (1926) over k-nearest-neighbour lists from a KD-tree
(scipy cKDTree), with a certificate that makes it exact:

- Each round, every component takes its shortest edge to another component (the cut
  property: that edge is in the MST). Ties are broken by the pair's indices, so the order of
  edges is strict, the MST unique and the rounds never close a cycle.
- A point whose k nearest neighbours include a point of another component knows its shortest
  such edge exactly (the list is sorted, and complete up to its k-th distance d_k). A point
  whose k neighbours all lie in its own component only knows that its shortest outgoing edge
  is at least d_k. A component's best known edge is certified when every such point of it has
  d_k above that edge's length; otherwise those points are asked the tree exactly (a growing
  k, bounded by the best known length), so the answer is always the exact MST. Points of a
  component far from all others (a cluster wholly inside its own neighbour lists) are asked
  against trees of other components' points only (one pair per bit of the label: _far_best).
- Every Euclidean MST is also a subgraph of the Delaunay graph (Shamos & Hoey 1975): the
  previous method, :func:`delaunay_mst` (Qhull + csgraph), is kept as the reference the tests
  compare against (same total length to 1e-12 relative; benchmarks/bench_graph.py).

Exact duplicates are merged first (lexsort of the rows) and each copy is hung on its
representative by a zero-length edge. Lower-dimensional clouds (collinear, coplanar) need no
special case: distances are the same in any dimension.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, minimum_spanning_tree
from scipy.spatial import cKDTree

from . import checks
from .delaunay import delaunay_graph_edges
from .errors import InvalidInput, LimitExceeded, ToolError
from .graph import Graph, components, sort_edges
from .sets import unique

#: Most points for an EMST (neighbour lists and tree: 0.49 GB peak at 1M points, measured by
#: benchmarks/bench_emst.py --million).
MAX_POINTS = 1_000_000

#: Neighbours listed per point. The first Boruvka rounds are answered from these lists;
#: more only costs memory and query time, fewer more exact re-queries.
K_NEIGHBOURS = 8

#: Neighbours asked at most in one growing re-query before a component's points are asked
#: against a tree of the other components' points instead.
K_REQUERY_MAX = 512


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
    i = checks.first_nonfinite_row(arr)
    if i is not None:
        raise InvalidInput(f"points[{i}]", "coordinates must be finite numbers")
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
    tree_edges = knn_boruvka_mst(pts[uniq_idx])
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


def delaunay_mst(points: np.ndarray) -> np.ndarray:
    """MST edges (u-1, 2) int64 of distinct points (u, 2|3), u >= 2, as the MST of their
    Delaunay graph (Qhull, then csgraph's Kruskal): the reference for knn_boruvka_mst."""
    return _mst_of(points, delaunay_graph_edges(points))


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


def _pair_keys(p: np.ndarray, q: np.ndarray, u: int) -> np.ndarray:
    """The tie-breaking key min(p, q) * u + max(p, q) of index pairs (any shape), int64."""
    return np.minimum(p, q) * u + np.maximum(p, q)


def _min_per_group(
    group: np.ndarray, w: np.ndarray, key: np.ndarray, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """(best w (n,), best key (n,)): each group's least (w, key) in lexicographic order
    (inf and -1 for a group without entries)."""
    bw = np.full(n, np.inf)
    np.minimum.at(bw, group, w)
    at_best = w == bw[group]
    bk = np.full(n, np.iinfo(np.int64).max)
    np.minimum.at(bk, group[at_best], key[at_best])
    bk[~np.isfinite(bw)] = -1
    return bw, bk


def _nearest_foreign(
    tree: cKDTree,
    pts: np.ndarray,
    comp: np.ndarray,
    query: np.ndarray,
    bound: np.ndarray,
    k: int,
    ids: np.ndarray | None = None,
    k_max: int = K_REQUERY_MAX,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each query point's least (distance, pair key) edge to a point of another component
    within bound (inclusive), asking the tree for k, 4k, 16k... neighbours (up to k_max)
    until the answer is certain (distance inf, key -1: none within bound).

    tree holds pts[ids] (all of pts when ids is None); comp (u,) component labels; query
    (m,) point indices; bound (m,). Returns (w (m,), key (m,), undecided (m,) bool: rows
    still open when k would pass k_max)."""
    u = len(pts)
    m = len(query)
    big = np.iinfo(np.int64).max
    w = np.full(m, np.inf)
    key = np.full(m, -1, np.int64)
    todo = np.arange(m)
    n_tree = tree.n
    while len(todo) and k <= k_max:
        kk = min(k, n_tree)
        step = max(1, 2**21 // kk)  # rows per query: ~32 MB of answers at a time
        still = []
        for s in range(0, len(todo), step):
            t = todo[s : s + step]
            q = query[t]
            r = bound[t]
            top = float(r.max())
            dub = np.inf if not np.isfinite(top) else top * (1 + 1e-9) + 1e-300
            dd, ii = tree.query(pts[q], k=kk, distance_upper_bound=dub, workers=-1)
            dd, ii = dd.reshape(len(q), kk), ii.reshape(len(q), kk)
            found = ii < n_tree
            jj = np.where(found, ii, 0)
            if ids is not None:
                jj = ids[jj]
            foreign = found & (comp[jj] != comp[q][:, None]) & (dd <= r[:, None])
            has = foreign.any(axis=1)
            first = foreign.argmax(axis=1)
            wf = np.where(has, dd[np.arange(len(q)), first], np.inf)
            complete = ~found[:, -1] | (kk == n_tree)  # every point within the bound listed
            done = complete | (has & (wf < dd[:, -1]))  # ties at the list's end need more
            tie = foreign & (dd == wf[:, None])
            kf = np.where(tie, _pair_keys(q[:, None], jj, u), big).min(axis=1)
            sel = done & has
            w[t[sel]] = wf[sel]
            key[t[sel]] = kf[sel]
            still.append(t[~done])
        todo = np.concatenate(still)
        if kk == n_tree:
            break
        k *= 4
    undecided = np.zeros(m, bool)
    undecided[todo] = True
    return w, key, undecided


def _far_best(
    pts: np.ndarray, comp: np.ndarray, query: np.ndarray, bound: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """_nearest_foreign for points whose neighbour lists stay inside their component far
    beyond K_REQUERY_MAX (a cluster far from the rest): for each bit of the component label,
    the points whose label has the other bit value form a tree that holds only foreign
    points; two distinct labels differ in some bit, so the least answer over the bits is
    each point's least edge to another component (within bound)."""
    w = np.full(len(query), np.inf)
    key = np.full(len(query), -1, np.int64)
    for bit in range(int(comp.max()).bit_length()):
        side = (comp >> bit) & 1
        for s in (0, 1):
            mine = np.flatnonzero(side[query] == s)
            others = np.flatnonzero(side != s)
            if not len(mine) or not len(others):
                continue
            tree = cKDTree(pts[others])
            bw, bk, _ = _nearest_foreign(
                tree, pts, comp, query[mine], bound[mine], 2, others, k_max=len(others)
            )
            better = (bw < w[mine]) | (
                (bw == w[mine]) & (bk >= 0) & ((key[mine] < 0) | (bk < key[mine]))
            )
            w[mine[better]] = bw[better]
            key[mine[better]] = bk[better]
    return w, key


def knn_boruvka_mst(points: np.ndarray, k: int = K_NEIGHBOURS) -> np.ndarray:
    """Exact Euclidean MST edges (u-1, 2) int64 of distinct points (u, 2|3) (module notes:
    Boruvka over certified k-nearest-neighbour lists). Memory ~ u * k * 16 bytes."""
    pts = np.ascontiguousarray(points, dtype=np.float64)
    u = len(pts)
    if u < 2:
        return np.zeros((0, 2), np.int64)
    k = min(k, u - 1)
    tree = cKDTree(pts, balanced_tree=False)  # median splits: 3x slower to build here
    # Asked in the tree's own order (neighbouring queries touch the same nodes: ~3x faster).
    order = tree.indices
    d = np.empty((u, k))
    nb = np.empty((u, k), np.int64)
    dq, iq = tree.query(pts[order], k=k + 1, workers=-1)
    d[order], nb[order] = dq[:, 1:], iq[:, 1:]  # column 0: the point itself (distinct points)
    del dq, iq
    lower = d[:, -1].copy()  # what a point without a foreign neighbour listed knows
    comp = np.arange(u)
    n_comp = u
    act = np.arange(u)  # points whose list may still reach another component
    inner = np.zeros(0, np.int64)  # the others: their lists lie inside their component
    inner_lower = np.zeros(0)  # lower[inner], kept beside it (the repair's first filter)
    inner_min = np.full(u, np.inf)  # per component: least d_k of its inner points
    tree_edges: list[np.ndarray] = []
    ptr = np.zeros(u, np.int64)  # per point: its first listed neighbour not (yet) known
    # to share its component; every entry before it does (components only merge)
    big = np.iinfo(np.int64).max
    while n_comp > 1:
        # Advance the pointers past neighbours that joined the point's component: each list
        # is walked once over all rounds, not rescanned every round.
        walk = act
        gone_parts = [np.zeros(0, np.int64)]
        while len(walk):
            same = comp[nb[walk, ptr[walk]]] == comp[walk]
            walk = walk[same]
            ptr[walk] += 1
            full = ptr[walk] >= k
            gone_parts.append(walk[full])
            walk = walk[~full]
        gone = np.concatenate(gone_parts)
        if len(gone):
            np.minimum.at(inner_min, comp[gone], lower[gone])
            inner = np.concatenate([inner, gone])
            inner_lower = np.concatenate([inner_lower, lower[gone]])
            act = act[ptr[act] < k]
        j = ptr[act]
        w = d[act, j]
        key = _pair_keys(act, nb[act, j], u)
        # Equal distances further down the list: the least key among the foreign ones.
        tied = np.flatnonzero((j < k - 1) & (d[act, np.minimum(j + 1, k - 1)] == w))
        if len(tied):
            a = act[tied]
            foreign = (comp[nb[a]] != comp[a][:, None]) & (d[a] == w[tied][:, None])
            t = np.where(foreign, _pair_keys(a[:, None], nb[a], u), big)
            key[tied] = t.min(axis=1)
        # A tie at the list's end (w == d_k) may hide a lesser key: w is then only a bound.
        unsure = act[w >= lower[act]]
        best_w, best_k = _min_per_group(comp[act], w, key, n_comp)
        # Certificate: every point that knows only a lower bound must lie strictly above its
        # component's best edge; the others are asked exactly, within that edge's length.
        doubt = inner_min <= best_w
        doubt[comp[unsure[lower[unsure] <= best_w[comp[unsure]]]]] = True
        if doubt.any():
            top = float(best_w[doubt].max())
            cand = np.concatenate([inner[inner_lower <= top], unsure])
            cand = cand[doubt[comp[cand]] & (lower[cand] <= best_w[comp[cand]])]
            bound = best_w[comp[cand]]
            rw, rk, left = _nearest_foreign(tree, pts, comp, cand, bound, 4 * k)
            if left.any():  # far from everything: asked against the other components
                rw[left], rk[left] = _far_best(pts, comp, cand[left], bound[left])
            ok = np.isfinite(rw)
            have = np.flatnonzero(np.isfinite(best_w))
            best_w, best_k = _min_per_group(
                np.concatenate([have, comp[cand[ok]]]),
                np.concatenate([best_w[have], rw[ok]]),
                np.concatenate([best_k[have], rk[ok]]),
                n_comp,
            )
        keys = unique(best_k[best_k >= 0])
        if not len(keys):  # a guard: some component always has an edge to another
            raise ToolError(None, f"EMST construction failed: no edge among {n_comp} parts")
        lo, hi = keys // u, keys % u
        tree_edges.append(np.stack([lo, hi], axis=1))
        g = coo_matrix((np.ones(len(lo), np.int8), (comp[lo], comp[hi])), shape=(n_comp,) * 2)
        n_comp, lab = connected_components(g, directed=False)
        comp = lab[comp]
        merged = np.full(n_comp, np.inf)
        np.minimum.at(merged, lab, inner_min[: len(lab)])
        inner_min = merged
    return np.concatenate(tree_edges)
