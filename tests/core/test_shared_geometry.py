"""Geometry written once in recipes/ and called from every other place: the icosphere
builder, fan triangulation, signed volume (whole mesh and per label), the 3-vector check."""

from __future__ import annotations

import numpy as np
import pytest

from recipes import ellipsoid, primitives, scatter, voronoi
from recipes.errors import InvalidInput
from recipes.measure import mesh_stats
from recipes.mesh import MeshArrays, fan_triangles, vec3
from recipes.meshops import (
    check_oriented_manifold,
    edge_topology,
    signed_volume,
    signed_volumes,
    triangulate,
)

CUBE_V = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
# Outward-facing quads of the unit cube (vertex index = 4x + 2y + z).
CUBE_F = np.array(
    [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
)


def _origin_volume(V: np.ndarray, F: np.ndarray) -> float:
    """The uncentred formula (tetrahedra from the origin) the recipes used to repeat."""
    V = np.asarray(V, np.float64)
    return float(np.einsum("ij,ij->i", V[F[:, 0]], np.cross(V[F[:, 1]], V[F[:, 2]])).sum() / 6)


# --- icosphere -----------------------------------------------------------------------------


@pytest.mark.parametrize("s", range(6))
def test_one_icosphere_counts_closed_on_unit_sphere(s):
    V, F = primitives.unit_icosphere(s)
    assert V.shape == (10 * 4**s + 2, 3) and F.shape == (20 * 4**s, 3)
    assert V.dtype == np.float64 and F.dtype == np.int64
    assert np.abs(np.linalg.norm(V, axis=1) - 1.0).max() < 1e-15
    check_oriented_manifold(F, len(V), "F")
    _, _, per_edge = edge_topology(F, len(V))
    assert (per_edge == 2).all() and len(per_edge) == 30 * 4**s  # closed: Euler V - E + F = 2
    assert signed_volume(V, F) > 0  # outward
    st = mesh_stats(MeshArrays.from_faces(V, F))
    assert st["watertight"] and st["closed_shells"] == 1


def test_every_icosphere_is_the_one_builder():
    for s in range(4):
        V, F = primitives.unit_icosphere(s)
        U, G = ellipsoid.icosphere(s)
        assert np.array_equal(U, V) and np.array_equal(G, F)
        m = primitives.icosphere(2.0, s, (1, 2, 3))
        assert np.array_equal(m.corner_verts.reshape(-1, 3), F)
        assert np.allclose(m.vertices, (V * 2.0 + (1, 2, 3)).astype(np.float32))
    with pytest.raises(InvalidInput):
        ellipsoid.icosphere(7)


# --- fan triangulation ---------------------------------------------------------------------


def _polygons() -> MeshArrays:
    """A triangle, a quad and a hexagon (all convex, counter-clockwise in z = 0)."""
    ang = np.arange(6) * np.pi / 3
    hexagon = np.column_stack([np.cos(ang) + 5, np.sin(ang), np.zeros(6)])
    V = np.concatenate(
        [[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[2, 0, 0], [3, 0, 0], [3, 1, 0], [2, 1, 0]], hexagon]
    )
    sizes = np.array([3, 4, 6])
    return MeshArrays(
        vertices=V,
        corner_verts=np.arange(13),
        face_starts=np.concatenate([[0], np.cumsum(sizes)[:-1]]),
        face_sizes=sizes,
    )


def test_fan_triangulation_of_quads_and_ngon():
    m = _polygons()
    tris, face = fan_triangles(m)
    expect = [[0, 1, 2], [3, 4, 5], [3, 5, 6], [7, 8, 9], [7, 9, 10], [7, 10, 11], [7, 11, 12]]
    assert tris.tolist() == expect and face.tolist() == [0, 1, 1, 2, 2, 2, 2]
    assert tris.dtype == np.int64 and face.dtype == np.int64
    for other in (triangulate(m), scatter.fan_triangles(m)):
        assert np.array_equal(other[0], tris) and np.array_equal(other[1], face)
    # Winding kept: every fan triangle faces +Z like its polygon; areas add up.
    V = m.vertices.astype(np.float64)
    n = np.cross(V[tris[:, 1]] - V[tris[:, 0]], V[tris[:, 2]] - V[tris[:, 0]])
    assert (n[:, 2] > 0).all()
    area = np.bincount(face, weights=0.5 * n[:, 2])
    assert np.allclose(area, [0.5, 1.0, 1.5 * np.sqrt(3)], rtol=1e-6)
    cube = MeshArrays.from_faces(CUBE_V, CUBE_F)
    t, f = fan_triangles(cube)
    assert (
        t.tolist()[:2] == [[0, 1, 3], [0, 3, 2]] and f.tolist() == np.repeat(range(6), 2).tolist()
    )
    assert fan_triangles(MeshArrays(vertices=np.zeros((0, 3))))[0].shape == (0, 3)


def test_fan_skips_or_refuses_faces_under_three_corners():
    m = MeshArrays(
        vertices=np.eye(3), corner_verts=[0, 1, 0, 1, 2], face_starts=[0, 2], face_sizes=[2, 3]
    )
    tris, face = fan_triangles(m)  # mesh_stats' reading: a 2-gon makes no triangle
    assert tris.tolist() == [[0, 1, 2]] and face.tolist() == [1]
    with pytest.raises(InvalidInput, match="face_sizes\\[0\\]"):
        triangulate(m)


# --- signed volume -------------------------------------------------------------------------


def test_signed_volume_of_a_far_unit_cube():
    tris, _ = fan_triangles(MeshArrays.from_faces(CUBE_V, CUBE_F))
    # ~1e6 from the origin, off the diagonal (offsets of equal or integer coordinates cancel
    # exactly in the uncentred sum too).
    far = CUBE_V + np.array([1e6 + 0.3, -1e6 + 0.7, 1e6 + 0.1])
    assert signed_volume(far, tris) == pytest.approx(1.0, abs=1e-9)
    assert abs(_origin_volume(far, tris) - 1.0) > 1e-9  # what the uncentred formula loses
    assert signed_volume(far, tris[:, ::-1]) == pytest.approx(-1.0, abs=1e-9)  # inward
    assert signed_volumes(far, tris, np.zeros(len(tris), int))[0] == pytest.approx(1.0, abs=1e-9)
    # mesh_stats goes through the same function (float32 keeps these edges exactly 1 long).
    assert mesh_stats(MeshArrays.from_faces(far, CUBE_F))["volume"] == pytest.approx(1.0, abs=1e-9)
    # Near the origin the centred and uncentred sums agree to rounding.
    V, F = primitives.unit_icosphere(3)
    assert signed_volume(V, F) == pytest.approx(_origin_volume(V, F), rel=1e-12)


def test_signed_volume_about_a_fixed_apex_for_open_surfaces():
    tris, _ = fan_triangles(MeshArrays.from_faces(CUBE_V, CUBE_F[:5]))  # no x = 1 side
    assert signed_volume(CUBE_V, tris, about=(0, 0, 0)) == _origin_volume(CUBE_V, tris)
    st = mesh_stats(MeshArrays.from_faces(CUBE_V, CUBE_F[:5]), volume_always=True)
    assert st["volume"] == pytest.approx(_origin_volume(CUBE_V, tris), rel=1e-12)
    assert mesh_stats(MeshArrays.from_faces(CUBE_V, CUBE_F[:5]))["volume"] is None


def test_signed_volumes_per_label():
    tris, _ = fan_triangles(MeshArrays.from_faces(CUBE_V, CUBE_F))
    V = np.concatenate([CUBE_V + 1e6, 2.0 * CUBE_V - 3.0])  # a far unit cube, an inward 8
    F = np.concatenate([tris, tris[:, ::-1] + 8])
    lab = np.repeat([0, 2], len(tris))
    vol = signed_volumes(V, F, lab, minlength=4)
    assert vol.shape == (4,)
    assert np.allclose(vol, [1.0, 0.0, -8.0, 0.0], rtol=0, atol=1e-9)
    assert signed_volumes(V, F[:0], lab[:0], 2).tolist() == [0.0, 0.0]


def test_cell_volumes_match_the_origin_formula():
    seeds = np.random.default_rng(3).random((30, 3))
    cells = voronoi.voronoi_cells(seeds, box=((0, 0, 0), (1, 1, 1)))
    vol = voronoi.cell_volumes(cells, 30)
    tri = cells.corner_verts.reshape(-1, 3)
    V = cells.vertices.astype(np.float64)
    old = np.bincount(
        cells.material_indices,
        weights=np.einsum("ij,ij->i", V[tri[:, 0]], np.cross(V[tri[:, 1]], V[tri[:, 2]])) / 6.0,
        minlength=30,
    )
    assert np.allclose(vol, old, rtol=1e-12, atol=0)
    assert vol.sum() == pytest.approx(1.0, rel=1e-6)  # the cells tile the box (float32)


# --- 3-vectors -----------------------------------------------------------------------------


def test_vec3():
    assert vec3((1, 2, 3), "p").tolist() == [1.0, 2.0, 3.0]
    assert vec3([[1, 2, 3]], "p").tolist() == [1.0, 2.0, 3.0]
    assert vec3(2.5, "r", broadcast=True).tolist() == [2.5] * 3
    src = np.array([1.0, 2.0, 3.0])
    out = vec3(src, "p")
    out[0] = 9
    assert src[0] == 1.0  # a copy
    for bad in (2.5, (1, 2), (1, 2, np.nan), (1, 2, np.inf), "abc", None, [[1, 2], [3, 4]]):
        with pytest.raises(InvalidInput) as exc:
            vec3(bad, "p")
        assert exc.value.field == "p"
    with pytest.raises(InvalidInput, match="non-zero"):
        vec3((0, 0, 0), "d", nonzero=True)
    assert vec3((0, 0, 1), "d", nonzero=True).tolist() == [0.0, 0.0, 1.0]
