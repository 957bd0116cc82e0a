"""Ellipsoid cutters (recipes.ellipsoid), mesh measurements (recipes.meshops), cavity helpers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipes.cavity import (
    cavity_faces_by_height,
    cavity_faces_by_normal,
    cavity_material_indices,
    classify_boolean,
    expected_volume_change,
    face_centroids_normals,
    faces_from_cutters,
)
from recipes.ellipsoid import (
    ellipsoid,
    ellipsoid_volume,
    ellipsoid_volumes,
    icosphere,
    inside_ellipsoid,
)
from recipes.errors import InvalidInput, LimitExceeded
from recipes.measure import mesh_stats
from recipes.mesh import MeshArrays
from recipes.meshops import (
    check_oriented_manifold,
    closest_points_on_triangles,
    point_mesh_distance,
    triangulate,
    winding_numbers,
)
from recipes.transforms import euler_xyz_matrix


@pytest.mark.parametrize("s", range(7))
def test_icosphere_counts_and_manifold(s):
    V, F = icosphere(s)
    assert len(V) == 10 * 4**s + 2 and len(F) == 20 * 4**s
    assert np.allclose(np.linalg.norm(V, axis=1), 1.0)
    check_oriented_manifold(F, len(V), "F")


def test_ellipsoid_closed_outward_and_volumes():
    m = ellipsoid((0.01, -0.02, 0.05), (0.025, 0.02, 0.045), rotation=(10, 20, 30), subdivisions=4)
    st = mesh_stats(m)
    assert st["watertight"] and st["closed_shells"] == 1 and st["volume"] > 0
    vols = ellipsoid_volumes((0.025, 0.02, 0.045), 4)
    assert np.isclose(vols["analytic"], 4 / 3 * math.pi * 0.025 * 0.02 * 0.045)
    assert np.isclose(st["volume"], vols["tessellated"], rtol=1e-5)  # float32 vertices
    assert 0.997 < vols["ratio"] < 1.0  # inscribed: smaller
    assert ellipsoid_volumes((1, 1, 1), 2)["ratio"] < 0.97
    q = inside_ellipsoid(m.vertices, (0.01, -0.02, 0.05), (0.025, 0.02, 0.045), (10, 20, 30))
    assert np.allclose(q, 1.0, atol=1e-5)


def test_rotation_forms_agree():
    R = euler_xyz_matrix((10, 20, 30))
    a = ellipsoid((0, 0, 0), (1, 2, 3), rotation=R, subdivisions=1)
    b = ellipsoid((0, 0, 0), (1, 2, 3), rotation=(10, 20, 30), subdivisions=1)
    assert np.array_equal(a.vertices, b.vertices)
    # XYZ order: X first (y -> z), then Z (leaves z)
    assert np.allclose(euler_xyz_matrix((90, 0, 90)) @ [0, 1, 0], [0, 0, 1], atol=1e-12)


def test_ellipsoid_bad_input():
    with pytest.raises(InvalidInput) as e:
        ellipsoid(semi_axes=(1, 0, 1))
    assert e.value.field == "semi_axes[1]"
    with pytest.raises(InvalidInput) as e:
        ellipsoid(subdivisions=7)
    assert e.value.field == "subdivisions"
    with pytest.raises(LimitExceeded):
        ellipsoid(subdivisions=6, max_vertices=10_000)
    with pytest.raises(InvalidInput) as e:
        ellipsoid(rotation=np.diag([1.0, -1.0, 1.0]))
    assert e.value.field == "rotation"
    with pytest.raises(InvalidInput):
        ellipsoid_volume(1, 1, 0)


def test_distance_and_winding_against_brute_force():
    m = ellipsoid((0, 0, 0), (1.0, 0.7, 0.5), subdivisions=2)
    F, _ = triangulate(m)
    V = m.vertices.astype(np.float64)
    rng = np.random.default_rng(0)
    P = rng.uniform(-1.5, 1.5, (300, 3))
    d = point_mesh_distance(P, V, F)
    # brute force: every point against every triangle
    pp = np.repeat(P, len(F), 0)
    tt = np.tile(np.arange(len(F)), len(P))
    q = closest_points_on_triangles(pp, V[F[tt, 0]], V[F[tt, 1]], V[F[tt, 2]])
    ref = np.linalg.norm(pp - q, axis=1).reshape(len(P), len(F)).min(1)
    assert np.allclose(d, ref, atol=1e-12)
    inside = winding_numbers(P, V, F) > 0.5
    q = inside_ellipsoid(P, (0, 0, 0), (1.0, 0.7, 0.5))
    sure = (q < 0.9) | (q > 1.0)  # the inscribed mesh is within 10 % of the analytic surface
    assert np.array_equal(inside[sure], q[sure] < 1) and sure.mean() > 0.9


def carved(outer: MeshArrays, cutter: MeshArrays) -> MeshArrays:
    """What an ideal DIFFERENCE with a fully internal cutter gives: outer + inverted cutter."""
    inv = MeshArrays.from_faces(cutter.vertices, cutter.corner_verts.reshape(-1, 3)[:, ::-1])
    return MeshArrays.concatenate([outer, inv])


def test_classify_boolean_verdicts():
    outer = ellipsoid((0, 0, 0), (0.05, 0.04, 0.065), subdivisions=4)
    cutter = ellipsoid((0.005, 0, 0), (0.02, 0.015, 0.03), subdivisions=3)
    exp = expected_volume_change(cutter)
    before = mesh_stats(outer)
    v = classify_boolean(before, mesh_stats(carved(outer, cutter)), exp)
    assert v["verdict"] == "carved" and v["enclosed"] and abs(v["relative_error"]) < 1e-4
    assert classify_boolean(before, before, exp)["verdict"] == "no-op"
    open_mesh = MeshArrays.from_faces(outer.vertices, outer.corner_verts.reshape(-1, 3)[:-3])
    assert classify_boolean(before, mesh_stats(open_mesh), exp)["verdict"] == "opened the shell"
    half = ellipsoid((0.005, 0, 0), (0.02, 0.015, 0.03 * 0.5), subdivisions=3)
    assert classify_boolean(before, mesh_stats(carved(outer, half)), exp)["verdict"] == "partial"
    assert classify_boolean(mesh_stats(open_mesh), before, exp)["verdict"] == "invalid input"
    with pytest.raises(InvalidInput) as e:
        classify_boolean({}, before, exp)
    assert e.value.field == "before"
    with pytest.raises(InvalidInput):
        expected_volume_change(open_mesh)


def test_cavity_face_heuristics():
    outer = ellipsoid((0, 0, 0), (0.05, 0.04, 0.065), subdivisions=3)
    cutter = ellipsoid((0.0, 0, -0.01), (0.02, 0.015, 0.03), subdivisions=3)
    m = carved(outer, cutter)
    truth = np.r_[np.zeros(outer.n_faces, bool), np.ones(cutter.n_faces, bool)]
    assert np.array_equal(cavity_faces_by_normal(m, (0, 0, -0.01), 0.3), truth)
    assert np.array_equal(
        faces_from_cutters(m, [{"center": (0, 0, -0.01), "semi_axes": (0.02, 0.015, 0.03)}], 2e-4),
        truth,
    )
    low = cavity_faces_by_height(m, 0.0)
    cen, nrm = face_centroids_normals(m)
    assert np.array_equal(low, cen[:, 2] < 0) and np.allclose(np.linalg.norm(nrm, axis=1), 1)
    mats = cavity_material_indices(truth, slot=1)
    assert mats.dtype == np.int32 and mats.sum() == cutter.n_faces
    with pytest.raises(InvalidInput) as e:
        cavity_material_indices(truth, base=np.zeros(3))
    assert e.value.field == "base"
