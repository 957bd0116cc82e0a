"""Graphs of points: a small container, statistics, edge keys and an incremental KD index.

A graph here is two arrays: nodes (n, 3) float64 positions (model units) and edges (e, 2)
int64 node indices, undirected. Every recipe of the catalogue's Sez. 12-13 (server/catalogue/techniques/plexus.toml,
delaunay.toml, voronoi.toml, minimum-spanning-tree.toml, graph-loft.toml) (plexus, Delaunay,
Voronoi, MST, space colonization) returns one, and ``to_mesh`` turns it into a wire mesh.

Undirected edges are deduplicated through a 1-D integer key ``min * n + max`` (docs/facts.md:
~1 ms where ``np.unique(axis=0)`` on rows costs 45-97 ms for Delaunay-sized edge sets).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .errors import InvalidInput
from .mesh import MeshArrays


@dataclass
class Graph:
    """nodes (n, 3) float64 positions; edges (e, 2) int64 undirected, each pair once (i < j)."""

    nodes: np.ndarray
    edges: np.ndarray

    def __post_init__(self) -> None:
        self.nodes = np.ascontiguousarray(self.nodes, dtype=np.float64).reshape(-1, 3)
        self.edges = np.ascontiguousarray(self.edges, dtype=np.int64).reshape(-1, 2)

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    @property
    def n_edges(self) -> int:
        return len(self.edges)

    def lengths(self) -> np.ndarray:
        """Edge lengths (e,) float64, model units."""
        return edge_lengths(self.nodes, self.edges)

    def stats(self) -> dict[str, Any]:
        """graph_stats of this graph."""
        return graph_stats(self.nodes, self.edges)

    def to_mesh(self) -> MeshArrays:
        """A wire mesh: the nodes as vertices (float32), the edges as loose edges."""
        return MeshArrays(vertices=self.nodes, edges=self.edges)


def edge_lengths(nodes: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Euclidean length (e,) of each edge of (e, 2) indices into nodes (n, d)."""
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if len(e) == 0:
        return np.zeros(0)
    return np.linalg.norm(nodes[e[:, 1]] - nodes[e[:, 0]], axis=1)


def edge_keys(edges: np.ndarray, n_nodes: int) -> np.ndarray:
    """1-D int64 key ``min(i, j) * n_nodes + max(i, j)`` of each undirected edge (e, 2)."""
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    lo = np.minimum(e[:, 0], e[:, 1])
    hi = np.maximum(e[:, 0], e[:, 1])
    return lo * max(int(n_nodes), 1) + hi


def dedupe_edges(edges: np.ndarray, n_nodes: int, drop_loops: bool = True) -> np.ndarray:
    """Undirected edges (e, 2) each once, as (i < j) rows sorted by key; self-loops dropped.

    Uses the 1-D key of ``edge_keys``: one sort of int64 keys and a neighbour compare (not
    ``np.unique(axis=0)`` on rows).
    """
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if drop_loops:
        e = e[e[:, 0] != e[:, 1]]
    n = max(int(n_nodes), 1)
    keys = np.sort(edge_keys(e, n))
    if len(keys):
        keys = keys[np.r_[True, keys[1:] != keys[:-1]]]
    return np.stack([keys // n, keys % n], axis=1)


def sort_edges(edges: np.ndarray, n_nodes: int) -> np.ndarray:
    """Edges (e, 2) as (i < j) rows sorted by (i, j), via one sort of the 1-D keys (duplicates
    kept)."""
    n = max(int(n_nodes), 1)
    keys = np.sort(edge_keys(edges, n))
    return np.stack([keys // n, keys % n], axis=1)


def check_edges(edges: Any, n_nodes: int, field: str = "edges") -> np.ndarray:
    """edges as an (e, 2) int64 array of indices in 0..n_nodes-1 (else InvalidInput)."""
    try:
        e = np.asarray(edges)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(field, f"must be a list of index pairs ({exc})") from None
    if e.size == 0:
        return np.zeros((0, 2), np.int64)
    if e.ndim != 2 or e.shape[1] != 2:
        raise InvalidInput(field, f"must be a list of index pairs, got shape {e.shape}")
    is_int = np.issubdtype(e.dtype, np.integer)
    if not is_int and not (np.issubdtype(e.dtype, np.floating) and np.all(np.mod(e, 1) == 0)):
        raise InvalidInput(field, "indices must be integers")
    e = e.astype(np.int64)
    bad = ((e < 0) | (e >= n_nodes)).any(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidInput(
            f"{field}[{i}]", f"indices must be in 0..{n_nodes - 1}, got {e[i].tolist()}"
        )
    return e


def components(n_nodes: int, edges: np.ndarray) -> tuple[int, np.ndarray]:
    """(count, label per node) of the connected components (scipy csgraph)."""
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    g = coo_matrix((np.ones(len(e), np.int8), (e[:, 0], e[:, 1])), shape=(n_nodes, n_nodes))
    count, labels = connected_components(g, directed=False)
    return int(count), labels


def graph_stats(nodes: np.ndarray, edges: np.ndarray) -> dict[str, Any]:
    """Statistics of an undirected graph, JSON-ready.

    nodes (n, 3), edges (e, 2) (duplicates and self-loops are counted once / ignored).
    Returns: nodes, edges (unique, no loops), components, total_length (model units),
    mean_length, degree_histogram {degree: count}, max_degree, leaves (degree 1),
    junctions (degree >= 3), is_forest (no cycle), is_tree (a forest with one component),
    has_cycles, cycle_rank (edges - nodes + components: independent cycles).
    """
    pts = np.asarray(nodes, dtype=np.float64).reshape(-1, 3)
    n = len(pts)
    e = dedupe_edges(check_edges(edges, n), n)
    deg = np.bincount(e.ravel(), minlength=n)
    n_comp = components(n, e)[0] if n else 0
    lengths = edge_lengths(pts, e)
    values, counts = np.unique(deg, return_counts=True)
    rank = int(len(e) - n + n_comp)
    return {
        "nodes": int(n),
        "edges": len(e),
        "components": int(n_comp),
        "total_length": float(lengths.sum()),
        "mean_length": float(lengths.mean()) if len(lengths) else 0.0,
        "degree_histogram": {int(d): int(c) for d, c in zip(values, counts)},
        "max_degree": int(deg.max()) if n else 0,
        "leaves": int((deg == 1).sum()),
        "junctions": int((deg >= 3).sum()),
        "is_forest": rank == 0,
        "is_tree": rank == 0 and n_comp == 1,
        "has_cycles": rank > 0,
        "cycle_rank": rank,
    }


def tree_depths(parent: Any, field: str = "parent") -> np.ndarray:
    """Hops from each node to its root, (n,) int64, for a forest given by parent (n,) (-1 = root).

    Breadth-first by levels from the roots; refuses out-of-range parents and cycles.
    """
    p = np.asarray(parent)
    if p.ndim != 1 or (p.size and not np.issubdtype(p.dtype, np.integer)):
        raise InvalidInput(field, "must be a 1-D list of integer node indices (-1 for roots)")
    p = p.astype(np.int64)
    n = len(p)
    bad = (p < -1) | (p >= n) | (p == np.arange(n))
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidInput(f"{field}[{i}]", f"must be -1 or another node's index in 0..{n - 1}")
    depth = _depths_by_levels(p)
    if (depth < 0).any():
        i = int(np.argmax(depth < 0))
        raise InvalidInput(f"{field}[{i}]", "the parent links contain a cycle (not a forest)")
    return depth


def _depths_by_levels(p: np.ndarray) -> np.ndarray:
    """Depth by breadth-first levels from the roots; -1 for nodes no root reaches (cycles).

    One vectorized gather per level (not per node)."""
    n = len(p)
    depth = np.full(n, -1, np.int64)
    order = np.argsort(p, kind="stable")
    sp = p[order]
    # children of node k: order[start[k]:start[k+1]] among non-roots
    n_roots = int(np.searchsorted(sp, 0))
    kids = order[n_roots:]
    kid_parent = sp[n_roots:]
    start = np.searchsorted(kid_parent, np.arange(n + 1))
    level = order[:n_roots]
    d = 0
    while len(level):
        depth[level] = d
        counts = start[level + 1] - start[level]
        if counts.sum() == 0:
            break
        # gather all children of the level in one vectorized step
        first = np.repeat(start[level], counts)
        offs = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
        level = kids[first + offs]
        d += 1
    return depth


class GrowingKDTree:
    """Nearest-point queries over a point set that only grows (append in batches).

    The logarithmic method of Bentley & Saxe (1980): points live in contiguous blocks, each
    with its own cKDTree; a new batch is a block, and a block at least as large as the one
    before it is merged with it (one rebuild over their joint range). Appending costs
    O(log n) amortized rebuilds per point; a query asks each of the O(log n) blocks.
    """

    def __init__(self, dims: int = 3) -> None:
        self._buf = np.zeros((1024, dims))
        self._n = 0
        self._blocks: list[tuple[int, int, cKDTree]] = []

    def __len__(self) -> int:
        return self._n

    @property
    def points(self) -> np.ndarray:
        """The stored points (n, dims), a view (valid until the next add)."""
        return self._buf[: self._n]

    def add(self, pts: np.ndarray) -> None:
        """Append (k, dims) points; their indices continue from len(self)."""
        pts = np.asarray(pts, dtype=np.float64).reshape(-1, self._buf.shape[1])
        if len(pts) == 0:
            return
        start, end = self._n, self._n + len(pts)
        if end > len(self._buf):  # capacity doubling: amortized O(1) copies per point
            grown = np.zeros((max(end, 2 * len(self._buf)), self._buf.shape[1]))
            grown[:start] = self._buf[:start]
            self._buf = grown
        self._buf[start:end] = pts
        self._n = end
        self._blocks.append((start, end, cKDTree(pts.copy())))
        while len(self._blocks) >= 2:
            s1, e1, _ = self._blocks[-2]
            s2, e2, _ = self._blocks[-1]
            if e2 - s2 < e1 - s1:
                break
            self._blocks[-2:] = [(s1, e2, cKDTree(self._buf[s1:e2].copy()))]

    def nearest(self, x: np.ndarray, upper: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
        """(distance (m,), index (m,)) of the nearest stored point to each query (m, dims);
        inf / -1 where none is within `upper`."""
        x = np.asarray(x, dtype=np.float64).reshape(-1, self._buf.shape[1])
        best_d = np.full(len(x), np.inf)
        best_i = np.full(len(x), -1, np.int64)
        for s, _e, tree in self._blocks:
            d, i = tree.query(x, k=1, distance_upper_bound=upper)
            better = d < best_d
            best_d[better] = d[better]
            best_i[better] = i[better] + s
        return best_d, best_i
