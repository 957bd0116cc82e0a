from __future__ import annotations

import numpy as np
import pytest

from recipes.errors import InvalidInput
from recipes.graph import Graph, GrowingKDTree, dedupe_edges, edge_keys, graph_stats, tree_depths


def test_stats_of_a_triangle_with_a_tail_and_an_isolated_node():
    nodes = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 3, 0], [9, 9, 9]], float)
    edges = np.array([[0, 1], [1, 2], [2, 0], [2, 3], [1, 0], [3, 3]])  # a duplicate, a loop
    s = graph_stats(nodes, edges)
    assert s["nodes"] == 5 and s["edges"] == 4
    assert s["components"] == 2
    assert s["total_length"] == pytest.approx(1 + np.sqrt(2) + 1 + 2)
    assert s["degree_histogram"] == {0: 1, 1: 1, 2: 2, 3: 1}
    assert s["has_cycles"] and not s["is_tree"] and s["cycle_rank"] == 1
    assert s["leaves"] == 1 and s["junctions"] == 1


def test_a_path_is_a_tree():
    nodes = np.c_[np.arange(6.0), np.zeros(6), np.zeros(6)]
    g = Graph(nodes, np.c_[np.arange(5), np.arange(1, 6)])
    s = g.stats()
    assert s["is_tree"] and s["is_forest"] and not s["has_cycles"]
    assert s["total_length"] == pytest.approx(5.0)
    assert g.to_mesh().edges.shape == (5, 2)


def test_dedupe_edges_matches_a_python_set():
    rng = np.random.default_rng(0)
    e = rng.integers(0, 50, size=(2000, 2))
    expect = {tuple(sorted(r)) for r in e.tolist() if r[0] != r[1]}
    got = dedupe_edges(e, 50)
    assert set(map(tuple, got.tolist())) == expect
    assert (got[:, 0] < got[:, 1]).all()
    assert len(np.unique(edge_keys(got, 50))) == len(got)


def test_tree_depths_by_hand_and_cycles_refused():
    parent = np.array([-1, 0, 1, 1, -1, 4, 2])
    assert tree_depths(parent).tolist() == [0, 1, 2, 2, 0, 1, 3]
    with pytest.raises(InvalidInput) as e:
        tree_depths(np.array([-1, 2, 1]))
    assert e.value.field.startswith("parent[")
    with pytest.raises(InvalidInput):
        tree_depths(np.array([-1, 5]))


def test_growing_kdtree_equals_brute_force_nearest():
    rng = np.random.default_rng(1)
    idx = GrowingKDTree()
    allp = []
    for k in [1, 5, 3, 40, 7, 100, 2]:
        p = rng.random((k, 3))
        idx.add(p)
        allp.append(p)
    pts = np.concatenate(allp)
    q = rng.random((300, 3))
    d, i = idx.nearest(q)
    brute = np.linalg.norm(q[:, None] - pts[None], axis=2)
    assert np.allclose(d, brute.min(axis=1))
    assert (i == brute.argmin(axis=1)).all()
    d2, i2 = idx.nearest(q, upper=0.05)
    assert ((d2 < 0.05) == (brute.min(axis=1) < 0.05)).all()
    assert (i2[d2 == np.inf] == -1).all()
