from __future__ import annotations

import numpy as np
import pytest

from recipes.colonize import space_colonization
from recipes.errors import InvalidInput
from recipes.murray import murray_radii, murray_residual
from recipes.scatter import in_ellipsoid


def _tree():
    att = in_ellipsoid(2000, seed=3)
    return space_colonization(
        att, [[0, 0, -1.1]], step=0.05, influence_radius=0.4, kill_distance=0.1
    ).parent


@pytest.mark.parametrize("n", [2.0, 2.5, 3.0])
def test_parent_power_equals_the_sum_of_children_powers(n):
    parent = _tree()
    r = murray_radii(parent, root_radius=0.2, exponent=n)
    assert r[0] == pytest.approx(0.2)
    kids = np.bincount(parent[parent >= 0], minlength=len(parent))
    sums = np.zeros(len(parent))
    np.add.at(sums, parent[parent >= 0], r[parent >= 0] ** n)
    fork = kids >= 2
    assert fork.sum() > 20
    assert np.allclose(sums[fork], r[fork] ** n, rtol=1e-9, atol=0)
    assert murray_residual(parent, r, n).max() < 1e-9


def test_symmetric_binary_tree_from_leaf_radius():
    depth = 5  # full binary tree, heap layout
    n = 2 ** (depth + 1) - 1
    parent = np.r_[-1, (np.arange(1, n) - 1) // 2]
    r = murray_radii(parent, leaf_radius=1.0, exponent=3.0)
    assert r[0] == pytest.approx(2 ** (depth / 3))  # r_parent = 2^(1/3) r_child per level
    assert np.allclose(r[-(2**depth) :], 1.0)


def test_chains_keep_their_radius_and_forests_scale_per_root():
    parent = np.array([-1, 0, 1, 2, -1, 4, 4])
    r = murray_radii(parent, root_radius=[3.0, 2.0], exponent=3.0)
    assert np.allclose(r[:4], 3.0)
    assert r[4] == pytest.approx(2.0)
    assert np.allclose(r[5:], 2.0 / 2 ** (1 / 3))


def test_bad_input():
    with pytest.raises(InvalidInput) as e:
        murray_radii(np.array([1, 0]))  # a cycle, no root
    assert e.value.field.startswith("parent")
    with pytest.raises(InvalidInput):
        murray_radii(np.array([-1, 0]), root_radius=1.0, leaf_radius=1.0)
    with pytest.raises(InvalidInput) as e:
        murray_radii(np.array([-1, 0]), exponent=0.5)
    assert e.value.field == "exponent"
    with pytest.raises(InvalidInput):
        murray_radii(np.array([-1, 0, 0]), leaf_radius=[1.0, 1.0, -1.0])
