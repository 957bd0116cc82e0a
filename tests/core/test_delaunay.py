from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull, Delaunay, cKDTree

from recipes.delaunay import convex_hull, delaunay_2d, delaunay_3d_edges, plane_basis
from recipes.errors import InvalidInput
from recipes.measure import mesh_stats
from tests.core.meshcheck_graph import edge_set


def _circumcircles(uv, tris):
    a, b, c = uv[tris[:, 0]], uv[tris[:, 1]], uv[tris[:, 2]]
    d = 2 * (
        a[:, 0] * (b[:, 1] - c[:, 1])
        + b[:, 0] * (c[:, 1] - a[:, 1])
        + c[:, 0] * (a[:, 1] - b[:, 1])
    )
    sa, sb, sc = (a**2).sum(1), (b**2).sum(1), (c**2).sum(1)
    ux = (sa * (b[:, 1] - c[:, 1]) + sb * (c[:, 1] - a[:, 1]) + sc * (a[:, 1] - b[:, 1])) / d
    uy = (sa * (c[:, 0] - b[:, 0]) + sb * (a[:, 0] - c[:, 0]) + sc * (b[:, 0] - a[:, 0])) / d
    centre = np.c_[ux, uy]
    return centre, np.linalg.norm(a - centre, axis=1)


def test_no_point_inside_any_circumcircle():
    rng = np.random.default_rng(5)
    pts = np.c_[rng.random((1500, 2)), rng.random(1500) * 0.3]
    mesh = delaunay_2d(pts)
    tris = mesh.corner_verts.reshape(-1, 3)
    centre, radius = _circumcircles(pts[:, :2], tris)
    # Points strictly inside each circumcircle, found by a KD-tree query (vectorized).
    counts = cKDTree(pts[:, :2]).query_ball_point(centre, radius * (1 - 1e-9), return_length=True)
    assert counts.max() == 0
    # Heights kept: vertex i is point i.
    assert np.allclose(mesh.vertices, pts.astype(np.float32))


def test_triangles_face_up_along_the_given_normal():
    rng = np.random.default_rng(6)
    normal = np.array([1.0, -2.0, 0.5])
    basis = plane_basis(normal)
    uv = rng.random((400, 2))
    pts = uv[:, :1] * basis[0] + uv[:, 1:] * basis[1] + rng.random((400, 1)) * 0.05 * basis[2]
    mesh = delaunay_2d(pts, normal=normal)
    v = mesh.vertices.astype(float)
    t = mesh.corner_verts.reshape(-1, 3)
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    assert (n @ normal > 0).all()
    stats = mesh_stats(mesh)
    assert stats["is_manifold"] and stats["parts"] == 1
    # Every point of the (convex) projected hull area is covered: areas add up.
    hull_area = ConvexHull(uv).volume
    e1 = (v[t[:, 1]] - v[t[:, 0]]) @ basis[:2].T
    e2 = (v[t[:, 2]] - v[t[:, 0]]) @ basis[:2].T
    proj_area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum()
    assert proj_area == pytest.approx(hull_area, rel=1e-5)


def test_collinear_points_are_refused():
    pts = np.c_[np.arange(10.0), np.arange(10.0), np.zeros(10)]
    with pytest.raises(InvalidInput) as e:
        delaunay_2d(pts)
    assert e.value.field == "points"


def test_3d_edges_are_the_tetrahedra_edges_once():
    pts = np.random.default_rng(7).random((300, 3))
    g = delaunay_3d_edges(pts)
    simp = Delaunay(pts).simplices
    expect = {
        tuple(sorted((int(s[i]), int(s[j]))))
        for s in simp
        for i in range(4)
        for j in range(i + 1, 4)
    }
    assert edge_set(g.edges) == expect and len(g.edges) == len(expect)
    with pytest.raises(InvalidInput):
        delaunay_3d_edges(np.c_[np.random.default_rng(0).random((20, 2)), np.zeros(20)])


def test_hull_is_closed_with_outward_normals_and_the_right_volume():
    pts = np.random.default_rng(8).normal(size=(500, 3))
    mesh = convex_hull(pts)
    s = mesh_stats(mesh)
    assert s["watertight"] and s["closed_shells"] == 1
    assert s["volume"] == pytest.approx(ConvexHull(pts).volume, rel=1e-5)  # > 0: outward
    v = mesh.vertices.astype(float)
    t = mesh.corner_verts.reshape(-1, 3)
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    centroid = v.mean(axis=0)
    assert (np.einsum("ij,ij->i", n, v[t[:, 0]] - centroid) > 0).all()
    with pytest.raises(InvalidInput):
        convex_hull(np.c_[np.random.default_rng(0).random((20, 2)), np.ones(20)])
