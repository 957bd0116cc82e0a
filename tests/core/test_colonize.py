from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull, cKDTree

from recipes.colonize import space_colonization
from recipes.errors import InvalidInput
from recipes.scatter import in_ellipsoid, on_sphere


def _run(**kw):
    att = in_ellipsoid(3000, radii=(1.0, 0.8, 1.2), seed=4)
    args = dict(step=0.04, influence_radius=0.3, kill_distance=0.08)
    args.update(kw)
    return att, space_colonization(att, [[0.0, 0.0, -1.0]], **args)


def test_every_node_stays_within_the_attractor_hull_grown_by_one_step():
    # Claim: for each hull facet h.x <= c, a node with h.v <= c makes a child with
    # h.w <= c + D; a node beyond it (h.v > c) has every attractor behind the facet, so its
    # growth direction has h.dir < 0 and the child is no farther out. By induction from a
    # root inside the hull, every node satisfies h.x <= c + D on every facet.
    att, res = _run()
    eq = ConvexHull(att).equations
    slack = res.nodes @ eq[:, :3].T + eq[:, 3]
    assert slack.max() <= 0.04 + 1e-9
    assert res.stats["nodes"] > 500 and res.stats["branch_points"] > 50


def test_segments_have_length_step_and_parents_precede_children():
    _, res = _run()
    child = np.flatnonzero(res.parent >= 0)
    seg = np.linalg.norm(res.nodes[child] - res.nodes[res.parent[child]], axis=1)
    assert np.allclose(seg, 0.04)
    assert (res.parent[child] < child).all()
    assert (res.depth[child] == res.depth[res.parent[child]] + 1).all()
    assert (res.born[child] > res.born[res.parent[child]]).all()
    assert res.born.max() == res.stats["iterations"]


def test_sphere_shell_attractors_each_killed_only_by_a_node_within_the_kill_distance():
    att = on_sphere(1500, radius=1.0, seed=2)
    res = space_colonization(
        att, [[0.0, 0.0, 0.0]], step=0.02, influence_radius=0.25, kill_distance=0.05
    )
    killed = ~res.alive
    assert killed.mean() > 0.9  # the trunk reached the shell and the tree spread over it
    d, _ = cKDTree(res.nodes).query(att[killed])
    assert d.max() < 0.05
    kb = res.killed_by[killed]
    assert np.all(np.linalg.norm(res.nodes[kb] - att[killed], axis=1) < 0.05)
    assert (res.killed_by[res.alive] == -1).all()
    assert res.stats["attractors_left"] == int(res.alive.sum())
    # The trunk phase: the first nodes run straight, toward the attractors' centroid.
    c = att.mean(axis=0)
    expect = np.arange(1, 5)[:, None] * 0.02 * c / np.linalg.norm(c)
    assert np.allclose(res.nodes[1:5], expect)


def test_deterministic_and_stops_without_oscillating():
    _, a = _run(max_iterations=5000)
    _, b = _run(max_iterations=5000)
    assert np.array_equal(a.nodes, b.nodes) and np.array_equal(a.parent, b.parent)
    assert a.stats["stop_reason"] in ("no_progress", "attractors_exhausted", "no_growth")
    assert a.stats["iterations"] < 5000
    d, _ = cKDTree(a.nodes).query(a.nodes, k=2)
    assert d[:, 1].min() >= 0.004 - 1e-12  # the min_gap rule (D / 10): no regrown child


def test_full_tropism_points_every_grown_segment_along_g():
    _, res = _run(tropism=(0.0, 0.0, 1.0), tropism_weight=1.0, max_iterations=30)
    child = np.flatnonzero(res.parent >= 0)
    seg = res.nodes[child] - res.nodes[res.parent[child]]
    assert np.allclose(seg, [0.0, 0.0, 0.04])


def test_unlimited_influence_and_several_roots():
    att = in_ellipsoid(800, seed=9)
    res = space_colonization(
        att, [[-1.2, 0, 0], [1.2, 0, 0]], step=0.05, influence_radius=None, kill_distance=0.1
    )
    assert set(np.unique(res.root)) == {0, 1}
    assert res.stats["attractors_left"] < 80


def test_bad_input_is_refused():
    att = in_ellipsoid(100, seed=1)
    cases = [
        (dict(step=0.1, influence_radius=0.2, kill_distance=0.2), "kill_distance"),
        (dict(step=0.1, influence_radius=0.2, kill_distance=0.5), "kill_distance"),
        (dict(step=0.0), "step"),
        (dict(step=-1.0), "step"),
        (dict(step=0.1, tropism=(0, 0, 0), tropism_weight=0.5), "tropism"),
    ]
    for kw, field in cases:
        with pytest.raises(InvalidInput) as e:
            space_colonization(att, [[0, 0, 0]], **kw)
        assert e.value.field == field
    with pytest.raises(InvalidInput) as e:
        space_colonization(np.zeros((0, 3)), [[0, 0, 0]], step=0.1)
    assert e.value.field == "attractors"
