"""recipes.growth_inputs: the growth presets' counts and orientation, and a mesh's one loop."""

from __future__ import annotations

import numpy as np
import pytest

from recipes.errors import InvalidInput
from recipes.growth_inputs import circle_preset, curve_loop, disc_preset
from recipes.mesh import MeshArrays
from recipes.meshops import triangulate


@pytest.mark.parametrize("rings", [1, 3, 6])
def test_disc_counts_and_counter_clockwise_triangles(rings):
    d = disc_preset(0.5, rings, 3)
    assert d.n_vertices == 1 + 3 * rings * (rings + 1)
    V = d.vertices.astype(np.float64)
    F, _ = triangulate(d)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    assert (np.cross(b - a, c - a)[:, 2] > 0).all()  # normal +Z
    assert np.allclose(V[:, 2], 0.0)
    r = np.linalg.norm(V[:, :2], axis=1)
    assert np.isclose(r.max(), 0.5, rtol=1e-6)  # the outer ring is not jittered
    # Delaunay of points in convex position around a centre: Euler for a disc, V - E + F = 1.
    E = {tuple(sorted(e)) for t in F.tolist() for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    assert d.n_vertices - len(E) + len(F) == 1
    assert np.array_equal(disc_preset(0.5, rings, 3).vertices, d.vertices)  # seeded


def test_circle_is_jittered_within_its_bounds():
    c = circle_preset(2.0, 64, 1)
    assert c.shape == (64, 3) and np.allclose(c[:, 2], 0.0)
    r = np.linalg.norm(c[:, :2], axis=1)
    assert (r >= 2.0 * 0.98 - 1e-12).all() and (r <= 2.0 * 1.02 + 1e-12).all()
    ang = np.unwrap(np.arctan2(c[:, 1], c[:, 0]))
    assert (np.diff(ang) > 0).all()  # still in order around the circle


SQUARE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)


def test_curve_loop_of_wire_edges_in_order():
    wire = MeshArrays(vertices=SQUARE, edges=np.array([[0, 1], [2, 3], [1, 2], [3, 0]]))
    loop = curve_loop(wire, "target")
    assert loop.shape == (4, 3)
    assert np.array_equal(loop, SQUARE)


def test_curve_loop_of_a_faces_boundary():
    quads = MeshArrays.from_faces(
        np.vstack([SQUARE, SQUARE + np.array([1.0, 0, 0])])[[0, 1, 2, 3, 5, 6]],
        np.array([[0, 1, 2, 3], [1, 4, 5, 2]]),
    )
    loop = curve_loop(quads, "target")
    assert len(loop) == 6  # the shared edge 1-2 is interior
    seg = np.linalg.norm(np.diff(np.vstack([loop, loop[:1]]), axis=0), axis=1)
    assert np.allclose(seg, 1.0)


def test_curve_loop_refusals():
    cube_like = MeshArrays.from_faces(SQUARE, np.array([[0, 1, 2, 3], [3, 2, 1, 0]]))
    with pytest.raises(InvalidInput, match="closed"):
        curve_loop(cube_like, "target")
    with pytest.raises(InvalidInput, match="at least 3"):
        curve_loop(MeshArrays(vertices=SQUARE, edges=np.array([[0, 1], [1, 2]])), "t")
    open_path = MeshArrays(vertices=SQUARE, edges=np.array([[0, 1], [1, 2], [2, 3]]))
    with pytest.raises(InvalidInput, match="simple closed loop"):
        curve_loop(open_path, "t")
    two = MeshArrays(
        vertices=np.vstack([SQUARE[:3], SQUARE[:3] + 5]),
        edges=np.array([[0, 1], [1, 2], [2, 0], [3, 4], [4, 5], [5, 3]]),
    )
    with pytest.raises(InvalidInput, match="several loops") as exc:
        curve_loop(two, "target")
    assert exc.value.field == "target"
