from __future__ import annotations

import numpy as np
import pytest

from recipes.errors import InvalidInput, LimitExceeded
from recipes.plexus import plexus
from tests.core.meshcheck_graph import brute_pairs, edge_set


def test_edges_equal_the_brute_force_pair_set():
    pts = np.random.default_rng(3).random((400, 3))
    g = plexus(pts, 0.12)
    assert edge_set(g.edges) == brute_pairs(pts, 0.12)
    assert len(g.edges) == len(edge_set(g.edges))
    assert (g.edges[:, 0] < g.edges[:, 1]).all()


def test_threshold_is_strict():
    grid = np.stack(np.meshgrid(np.arange(4.0), np.arange(4.0), [0.0]), -1).reshape(-1, 3)
    assert plexus(grid, 1.0).n_edges == 0
    assert plexus(grid, 1.0 + 1e-9).n_edges == 2 * 4 * 3


def _ranks(pts, edges):
    """For each edge, its rank by length at each endpoint (brute force)."""
    d = np.linalg.norm(pts[edges[:, 0]] - pts[edges[:, 1]], axis=1)
    rank = np.zeros((len(edges), 2), int)
    for side in (0, 1):
        for k, (node, ln) in enumerate(zip(edges[:, side], d, strict=True)):
            mine = (edges[:, 0] == node) | (edges[:, 1] == node)
            rank[k, side] = int((d[mine] < ln).sum())
    return rank


def test_neighbor_cap_keeps_each_points_k_shortest():
    pts = np.random.default_rng(4).random((120, 3))
    full = plexus(pts, 0.3)
    rank = _ranks(pts, full.edges)
    both = plexus(pts, 0.3, max_neighbors=3, neighbor_rule="both")
    either = plexus(pts, 0.3, max_neighbors=3, neighbor_rule="either")
    expect_both = {tuple(e) for e, r in zip(full.edges.tolist(), rank, strict=True) if r.max() < 3}
    expect_either = {
        tuple(e) for e, r in zip(full.edges.tolist(), rank, strict=True) if r.min() < 3
    }
    assert edge_set(both.edges) == expect_both
    assert edge_set(either.edges) == expect_either
    assert np.bincount(both.edges.ravel(), minlength=120).max() <= 3


def test_bad_input_is_refused_with_the_field():
    pts = np.random.default_rng(0).random((50, 3))
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(InvalidInput) as e:
            plexus(pts, bad)
        assert e.value.field == "d_max"
    with pytest.raises(InvalidInput) as e:
        plexus(pts[:1], 0.1)
    assert e.value.field == "points"
    with pytest.raises(LimitExceeded):
        plexus(np.random.default_rng(0).random((5000, 3)), 10.0, max_edges=100_000)
