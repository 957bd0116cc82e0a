"""recipes.coronary's pure stages on hand-made trees and a sphere whose projection is known."""

from __future__ import annotations

import numpy as np
import pytest

from recipes.coronary import attractors_on, compact, prune_twigs, trunk_path
from recipes.ellipsoid import ellipsoid
from recipes.errors import InvalidInput

# A trunk 0-1-2-3 (fixed), a long side branch 1-4-5-6 (0.3 m) and a twig 2-7 (0.05 m), and a
# twig 5-8 (0.02 m) on the side branch.
NODES = np.array(
    [
        [0, 0, 0], [0, 0, 1], [0, 0, 2], [0, 0, 3],
        [0.1, 0, 1], [0.2, 0, 1], [0.3, 0, 1],
        [0.05, 0, 2],
        [0.2, 0.02, 1],
    ],
    float,
)  # fmt: skip
PARENT = np.array([-1, 0, 1, 2, 1, 4, 5, 2, 5])


def test_prune_twigs_cuts_short_terminal_branches_only():
    keep = prune_twigs(NODES, PARENT, 4, 0.08)
    # The twigs 2-7 (0.05) and 5-8 (0.02) go; the side branch 5-6 (0.1) stays.
    assert keep.tolist() == [True] * 7 + [False, False]
    keep = prune_twigs(NODES, PARENT, 4, 0.03)
    assert keep.tolist() == [True] * 8 + [False]
    assert prune_twigs(NODES, PARENT, 4, 0.0).all()
    assert prune_twigs(NODES, PARENT, 9, 1.0).all()  # every node fixed


def test_prune_twigs_keeps_fixed_nodes():
    # Everything but the trunk is fixed: the short twigs at the trunk stay.
    assert prune_twigs(NODES, PARENT, 9, 10.0).all()
    keep = prune_twigs(NODES, PARENT, 1, 10.0)
    # Chains from the root: 0-1, 1-2, ...; the leaf chains are cut, the fixed root stays.
    assert keep[0] and not keep[3] and not keep[6] and not keep[7]


def test_compact_renumbers_parent_links():
    keep = prune_twigs(NODES, PARENT, 4, 0.08)
    nodes, parent = compact(NODES, PARENT, keep)
    assert len(nodes) == 7 and parent.tolist() == [-1, 0, 1, 2, 1, 4, 5]
    keep = np.array([True, True, False, False, True, True, False, False, True])
    nodes, parent = compact(NODES, PARENT, keep)
    assert parent.tolist() == [-1, 0, 1, 2, 3]
    assert np.array_equal(nodes[4], NODES[8])


def on_sphere(p):
    return p / np.linalg.norm(p, axis=1, keepdims=True)


def test_trunk_path_lies_on_the_surface_at_the_step():
    start = np.array([1.0, 0, 0])
    way = [on_sphere(np.array([[1.0, 1, 0]]))[0], np.array([0.0, 1, 0])]
    step = 0.05
    path = trunk_path(on_sphere, way, step, start)
    assert np.allclose(np.linalg.norm(path, axis=1), 1.0)
    assert np.allclose(path[0], start, atol=1e-9) and np.allclose(path[-1], way[-1], atol=1e-9)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    # A quarter of the unit circle (pi/2 of arc) in steps of about 0.05.
    assert len(path) == round(np.pi / 2 / step) + 1
    assert np.allclose(seg, step, rtol=0.02)
    assert np.allclose(path[:, 2], 0.0, atol=1e-12)  # stays on the equator


def test_trunk_path_drops_a_repeated_start():
    path = trunk_path(on_sphere, [np.array([1.0, 0, 0]), np.array([0.0, 1, 0])], 0.1,
                      np.array([1.0, 0, 0]))  # fmt: skip
    assert np.allclose(path[0], [1, 0, 0]) and np.allclose(path[-1], [0, 1, 0], atol=1e-9)


def test_attractors_below_the_height_offset_outward():
    mesh = ellipsoid((0, 0, 0), (1, 1, 1), None, 3)
    pts = attractors_on(mesh, 200, 7, 0.25, 0.01)
    assert len(pts) == 200
    r = np.linalg.norm(pts, axis=1)
    # Points of the icosphere (radius <= 1, >= its inscribed radius) pushed out 0.01.
    assert (r > 0.98).all() and (r <= 1.0 + 0.01 + 1e-6).all()
    # Below the height before the offset (which moves a point up at most 0.01).
    assert (pts[:, 2] < 0.25 + 0.01).all()
    again = attractors_on(mesh, 200, 7, 0.25, 0.01)
    assert np.array_equal(pts, again)  # seeded


def test_attractors_refused_when_too_few_lie_below():
    mesh = ellipsoid((0, 0, 0), (1, 1, 1), None, 2)
    with pytest.raises(InvalidInput) as exc:
        attractors_on(mesh, 50, 0, -0.9999, 0.0)
    assert exc.value.field == "attractor_max_height"
