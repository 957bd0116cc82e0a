"""Small pure helpers the operations share: cut-away box, Voronoi clip, field renaming,
nearest-neighbour spacing."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipes.components import part_volume
from recipes.cutaway import AXES, half_space_box
from recipes.errors import InvalidInput, LimitExceeded
from recipes.field_names import renamed
from recipes.measure import mesh_stats
from recipes.spacing import nn_distances
from recipes.voronoi_clip import clip_box, polyhedron_volume


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_half_space_box_covers_one_side_of_the_plane(axis, sign):
    k = AXES[axis]
    centre = np.array([1.0, 2.0, 3.0])
    box = half_space_box(k, 0.5, sign, centre.copy(), 2.0)
    v = box.vertices.astype(np.float64)
    side = sorted({float(x) for x in v[:, k]})
    assert side == ([0.5, 2.5] if sign > 0 else [-1.5, 0.5])
    st = mesh_stats(box)
    assert st["watertight"] and abs(part_volume(box) - 2.0 * 4.0 * 4.0) < 1e-6


def test_clip_box_pads_five_percent_or_takes_the_given_box():
    pts = np.array([[0, 0, 0], [2, 1, 1]], float)
    lo, hi = clip_box(pts, None, None)
    assert np.allclose(lo, -0.1) and np.allclose(hi, [2.1, 1.1, 1.1])
    lo, hi = clip_box(pts, [-1, -1, -1], (3, 3, 3))
    assert lo.dtype == np.float64 and hi.tolist() == [3.0, 3.0, 3.0]


def test_polyhedron_volume_of_a_cube_and_an_octahedron():
    n = np.vstack([np.eye(3), -np.eye(3)])
    assert polyhedron_volume(n, -np.ones(6), np.zeros(3)) == pytest.approx(8.0)
    oct_n = np.array([[a, b, c] for a in (1, -1) for b in (1, -1) for c in (1, -1)], float)
    # |x| + |y| + |z| <= 1: volume 4/3.
    assert polyhedron_volume(oct_n, -np.ones(8), np.zeros(3)) == pytest.approx(4 / 3)


def test_renamed_maps_roots_and_keeps_the_rest():
    with pytest.raises(InvalidInput) as exc, renamed({"seeds": "points"}):
        raise InvalidInput("seeds[3]", "bad")
    assert exc.value.field == "points[3]" and exc.value.message == "bad"
    with pytest.raises(LimitExceeded) as exc, renamed({"mesh": "object!"}):
        raise LimitExceeded("mesh.faces", "too many")
    assert exc.value.field == "object"
    with pytest.raises(InvalidInput) as exc, renamed({"seeds": "points"}):
        raise InvalidInput("count", "bad")
    assert exc.value.field == "count"


def test_nn_distances_of_a_known_set():
    pts = np.array([[0, 0, 0], [1, 0, 0], [3, 0, 0], [3, 0, 0.5]], float)
    assert nn_distances(pts).tolist() == [1.0, 1.0, 0.5, 0.5]
    assert len(nn_distances(pts[:1])) == 0
    g = np.stack(np.meshgrid(*[np.arange(4.0)] * 3), -1).reshape(-1, 3) * 0.2
    assert np.allclose(nn_distances(g), 0.2)
    assert math.isclose(float(nn_distances(g).min()), 0.2)
