from __future__ import annotations

import numpy as np
import pytest

from recipes.errors import InvalidInput
from recipes.graph import graph_stats
from recipes.mst import euclidean_mst
from tests.core.meshcheck_graph import brute_mst_length


def _assert_tree(g, n):
    s = graph_stats(g.nodes, g.edges)
    assert g.n_edges == n - 1
    assert s["components"] == 1 and s["is_tree"]


@pytest.mark.parametrize("dims", [2, 3])
def test_length_equals_the_brute_force_mst(dims):
    pts = np.random.default_rng(dims).random((200, dims))
    g = euclidean_mst(pts)
    _assert_tree(g, 200)
    assert g.lengths().sum() == pytest.approx(brute_mst_length(pts), rel=1e-12)
    assert g.nodes.shape == (200, 3)


def test_duplicates_hang_on_with_zero_length_edges():
    base = np.random.default_rng(1).random((60, 3))
    pts = np.vstack([base, base[:25], base[:5]])
    g = euclidean_mst(pts)
    _assert_tree(g, len(pts))
    assert (g.lengths() == 0).sum() == 30
    assert g.lengths().sum() == pytest.approx(brute_mst_length(base), rel=1e-12)


def test_all_points_equal():
    g = euclidean_mst(np.ones((7, 3)))
    _assert_tree(g, 7)
    assert g.lengths().sum() == 0


def test_collinear_and_coplanar_clouds():
    rng = np.random.default_rng(2)
    t = rng.random(80)
    line = np.c_[t, 2 * t, -t] + 1.0
    g = euclidean_mst(line)
    _assert_tree(g, 80)
    assert g.lengths().sum() == pytest.approx(np.ptp(t) * np.sqrt(6), rel=1e-12)
    uv = rng.random((150, 2))
    plane = np.c_[uv[:, 0], uv[:, 1], 0.3 * uv[:, 0] - 0.2 * uv[:, 1]]
    g = euclidean_mst(plane)
    _assert_tree(g, 150)
    assert g.lengths().sum() == pytest.approx(brute_mst_length(plane), rel=1e-12)


def test_tiny_inputs():
    assert euclidean_mst([[0, 0, 0]]).n_edges == 0
    g = euclidean_mst([[0, 0, 0], [3, 4, 0]])
    assert g.lengths().sum() == pytest.approx(5.0)
    g = euclidean_mst([[0, 0, 0], [1, 0, 0], [0, 1, 0]])  # 3 points in 3D: fewer than a simplex
    assert g.lengths().sum() == pytest.approx(2.0)


def test_bad_input_refused():
    for bad in ([], np.zeros((3, 4)), [[0, 0, np.nan]]):
        with pytest.raises(InvalidInput) as e:
            euclidean_mst(bad)
        assert e.value.field.startswith("points")
