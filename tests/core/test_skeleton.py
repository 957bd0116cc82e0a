from __future__ import annotations

import itertools

import numpy as np
import pytest

from recipes import primitives
from recipes.colonize import space_colonization
from recipes.errors import InvalidInput
from recipes.measure import mesh_stats
from recipes.murray import murray_radii
from recipes.scatter import on_sphere
from recipes.skeleton import (
    Branch,
    edge_branches,
    graph_branches,
    junction_spheres,
    resample_branch,
    smooth_branch,
    sweep_branches,
    tree_branches,
)


@pytest.fixture(scope="module")
def tree():
    att = on_sphere(600, seed=5)
    res = space_colonization(att, [[0, 0, 0]], step=0.05, influence_radius=0.4, kill_distance=0.1)
    return res, murray_radii(res.parent, root_radius=0.04)


def _edges(chains):
    return sorted(tuple(sorted(p)) for c in chains for p in itertools.pairwise(c))


def test_tree_branches_cover_every_edge_once_between_forks_and_leaves(tree):
    res, r = tree
    br = tree_branches(res.nodes, res.parent, r)
    assert len(br) == res.stats["segments"]
    expect = sorted(tuple(sorted(e)) for e in res.edges().tolist())
    assert _edges([b.nodes.tolist() for b in br]) == expect
    kids = np.bincount(res.parent[res.parent >= 0], minlength=len(res.parent))
    for b in br:
        assert (kids[b.nodes[1:-1]] == 1).all()  # interior nodes: one child
        assert kids[b.nodes[-1]] != 1  # ends at a leaf or a fork
        assert (res.depth[b.nodes] == res.depth[b.nodes[0]] + np.arange(len(b.nodes))).all()
        assert b.extend_start == (res.parent[b.nodes[0]] >= 0 or kids[b.nodes[0]] >= 2)
        if b.extend_start:
            assert b.radii[0] == b.radii[1]  # the child's own radius at the fork


def test_graph_branches_of_a_ring_with_a_tail_and_a_lone_loop():
    ang = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    ring = np.c_[np.cos(ang), np.sin(ang), np.zeros(8)]
    tail = np.array([[2.0, 0, 0], [3.0, 0, 0]])
    loop = ring + np.array([10.0, 0, 0])
    pts = np.vstack([ring, tail, loop])
    e = np.vstack(
        [
            np.c_[np.arange(8), (np.arange(8) + 1) % 8],
            [[0, 8], [8, 9]],
            np.c_[np.arange(8), (np.arange(8) + 1) % 8] + 10,
        ]
    )
    br = graph_branches(pts, e, 0.1)
    ring_chain = [b for b in br if not b.closed and len(b.nodes) == 9]
    assert len(ring_chain) == 1  # the ring runs from the junction (node 0) back to it
    assert ring_chain[0].nodes[0] == ring_chain[0].nodes[-1] == 0
    assert ring_chain[0].extend_start and ring_chain[0].extend_end
    closed = [b for b in br if b.closed]
    assert len(closed) == 1 and sorted(closed[0].nodes.tolist()) == list(range(10, 18))
    open_ = [b for b in br if not b.closed]
    assert sorted(len(b.nodes) for b in open_) == [3, 9]
    n_edges = sum(len(b.nodes) - 1 for b in open_) + len(closed[0].nodes)
    assert n_edges == len(e)
    assert len(edge_branches(pts, e, 0.1)) == len(e)


def test_chaikin_keeps_the_ends_and_resampling_the_spacing():
    t = np.linspace(0, np.pi, 6)
    b = Branch(
        nodes=np.arange(6), points=np.c_[np.cos(t), np.sin(t), t * 0], radii=np.linspace(1, 2, 6)
    )
    s = smooth_branch(b, 2)
    assert len(s.points) == 24  # k points -> 2 (k - 1) cut points + 2 ends = 2k, twice
    assert np.allclose(s.points[[0, -1]], b.points[[0, -1]])
    assert np.allclose(s.radii[[0, -1]], [1, 2])
    rs = resample_branch(b, 0.05)
    step = np.linalg.norm(np.diff(rs.points, axis=0), axis=1)
    assert step.max() <= 0.05 * 1.01 and np.allclose(rs.points[[0, -1]], b.points[[0, -1]])
    # The interpolating spline through 6 points of a unit half circle stays near the arc.
    assert np.abs(np.linalg.norm(rs.points, axis=1) - 1).max() < 0.01


def test_swept_branches_are_closed_and_overlap_their_parent(tree):
    res, r = tree
    br = [resample_branch(b, 0.02) for b in tree_branches(res.nodes, res.parent, r)]
    tubes = sweep_branches(br, segments=8, extend=0.5)
    assert len(tubes) == len(br)
    for m in tubes:
        s = mesh_stats(m)
        assert s["watertight"] and s["volume"] > 0
    # A child's start was pushed 0.5 r into the fork, inside the parent's tube/sphere there.
    for b, m in zip(br, tubes, strict=True):
        if b.extend_start:
            ring0 = m.vertices[:8].astype(float).mean(axis=0)
            assert np.linalg.norm(ring0 - b.points[0]) == pytest.approx(0.5 * b.radii[0], rel=1e-4)


def test_junction_spheres_are_closed_shells(tree):
    res, r = tree
    sph = junction_spheres(res.nodes, r, parent=res.parent, subdivisions=1)
    n_forks = res.stats["branch_points"]
    s = mesh_stats(sph)
    assert s["closed_shells"] == n_forks and s["watertight"]
    with pytest.raises(InvalidInput):
        junction_spheres(res.nodes, r)


@pytest.mark.parametrize(
    ("mesh", "volume"),
    [
        (primitives.icosphere(2.0, 5), 4 / 3 * np.pi * 8),
        (primitives.uv_sphere(2.0, 256, 128), 4 / 3 * np.pi * 8),
        (primitives.cylinder(1.0, 3.0, 64), 0.5 * 64 * np.sin(2 * np.pi / 64) * 3.0),
    ],
)
def test_primitives_are_closed_and_outward(mesh, volume):
    s = mesh_stats(mesh)
    assert s["watertight"] and s["non_manifold_vertices"] == 0
    assert s["volume"] == pytest.approx(volume, rel=2e-3)


def test_icosphere_counts():
    for k in range(4):
        m = primitives.icosphere(1.0, k)
        assert m.n_vertices == 10 * 4**k + 2 and m.n_faces == 20 * 4**k
        assert np.allclose(np.linalg.norm(m.vertices, axis=1), 1.0, atol=1e-6)
