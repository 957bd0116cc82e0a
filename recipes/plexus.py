"""Plexus: connect every pair of points closer than a threshold (catalogue Sez. 12.1:
server/catalogue/techniques/plexus.toml).

The catalogue's ``plexus_effect`` tests all N^2/2 pairs in Python (docs/facts.md: 818 ms for 2,000
points). Here a KD-tree (scipy.spatial.cKDTree, Maneewongvatana & Mount's sliding-midpoint
kd-tree) reports the pairs directly: ``query_pairs(r, output_type='ndarray')`` costs
O(n log n + pairs). An optional per-point cap keeps each point's k shortest edges,
vectorized with one lexsort over the half-edges.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from . import checks
from .errors import InvalidInput, LimitExceeded
from .graph import Graph, sort_edges

#: Most points a plexus accepts.
MAX_POINTS = 2_000_000
#: Most edges a plexus may return (an (e, 2) int64 array of 20M edges is 320 MB).
MAX_EDGES = 20_000_000


def plexus(
    points: Any,
    d_max: float,
    max_neighbors: int | None = None,
    neighbor_rule: str = "both",
    max_edges: int = MAX_EDGES,
) -> Graph:
    """Edges between every pair of points at distance < d_max.

    points:        (n, 3) positions (model units), 2 <= n <= 2,000,000.
    d_max:         distance threshold (model units), > 0. Pairs at exactly d_max are left out
                   (strict "<", as in the catalogue).
    max_neighbors: optional cap k >= 1 on neighbours per point: each point ranks its edges by
                   length and keeps its k shortest.
    neighbor_rule: with a cap, "both" keeps an edge that both endpoints keep (every degree
                   <= k) or "either" one that at least one endpoint keeps (every point keeps
                   its k nearest within d_max; degrees may exceed k).
    max_edges:     refuse (LimitExceeded) an output larger than this; checked on a sampled
                   estimate before the pairs are built, and exactly after.
    Returns Graph(nodes = points, edges (e, 2) int64 with i < j, sorted by (i, j)).
    """
    pts = checks.points(points, "points", min_count=2)
    if len(pts) > MAX_POINTS:
        raise LimitExceeded("points", f"has {len(pts):,} points, at most {MAX_POINTS:,} allowed")
    r = checks.number(d_max, "d_max", lo=0.0, lo_open=True)
    k = None if max_neighbors is None else checks.integer(max_neighbors, "max_neighbors", 1, 10_000)
    if neighbor_rule not in ("both", "either"):
        raise InvalidInput("neighbor_rule", f"must be 'both' or 'either', got {neighbor_rule!r}")
    tree = cKDTree(pts)
    _refuse_dense(tree, pts, r, int(max_edges))
    pairs = tree.query_pairs(r, output_type="ndarray").astype(np.int64)
    if len(pairs) > max_edges:
        raise LimitExceeded("d_max", f"gives {len(pairs):,} edges, over the cap of {max_edges:,}")
    length = np.linalg.norm(pts[pairs[:, 0]] - pts[pairs[:, 1]], axis=1)
    keep = length < r  # query_pairs includes distance == r
    pairs, length = pairs[keep], length[keep]
    if k is not None and len(pairs):
        pairs = pairs[cap_neighbors(pairs, length, len(pts), k, neighbor_rule)]
    return Graph(nodes=pts, edges=sort_edges(pairs, len(pts)))


def cap_neighbors(
    pairs: np.ndarray, length: np.ndarray, n_nodes: int, k: int, rule: str = "both"
) -> np.ndarray:
    """Mask (e,) of the edges kept when every node keeps only its k shortest edges.

    pairs (e, 2), length (e,). Each edge is two half-edges (one per endpoint); sorting the
    half-edges by (node, length, edge id) gives each one its rank at its node; a half-edge is
    kept when its rank < k. rule "both": both half-edges kept; "either": at least one.
    """
    e = len(pairs)
    node = np.concatenate([pairs[:, 0], pairs[:, 1]])
    eid = np.concatenate([np.arange(e), np.arange(e)])
    ln = np.concatenate([length, length])
    order = np.lexsort((eid, ln, node))
    sorted_node = node[order]
    first = np.searchsorted(sorted_node, np.arange(n_nodes))
    rank = np.arange(2 * e) - first[sorted_node]
    kept = np.bincount(eid[order][rank < k], minlength=e)
    return kept == 2 if rule == "both" else kept >= 1


def _refuse_dense(tree: cKDTree, pts: np.ndarray, r: float, max_edges: int) -> None:
    """Estimate the pair count from a sample of points; refuse before building the pairs."""
    n = len(pts)
    m = min(n, 2000)
    sample = pts[np.linspace(0, n - 1, m).astype(np.int64)]
    counts = tree.query_ball_point(sample, r, return_length=True)
    estimate = float(np.mean(counts) - 1.0) * n / 2.0
    if estimate > 2.0 * max_edges:
        raise LimitExceeded(
            "d_max",
            f"would give about {estimate:,.0f} edges (about {estimate * 2 / n:,.0f} per point), "
            f"over the cap of {max_edges:,}; lower d_max",
        )
