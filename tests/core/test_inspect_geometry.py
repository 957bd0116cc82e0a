"""inspect_object's geometry (recipes.intersections, distance, thickness, mesh_quality) against
independent answers: hand-made triangle cases, exact rational orientation, a figure-eight tube
that crosses itself (and the same tube lifted apart), concentric spheres of known wall, two
spheres at a known distance (and a brute force over every triangle pair), a cube with one
duplicated vertex."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from recipes.distance import clearance, triangle_distances
from recipes.errors import LimitExceeded
from recipes.frames import rotation_minimizing_frames
from recipes.intersections import orient3d, self_intersections, triangles_intersect
from recipes.mesh import MeshArrays, fan_triangles
from recipes.mesh_quality import quality
from recipes.primitives import unit_icosphere
from recipes.sweep import sweep
from recipes.thickness import min_thickness

T0 = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)


@pytest.mark.parametrize(
    ("other", "meets"),
    [
        ([[0.2, 0.2, -1], [0.2, 0.2, 1], [0.3, 0.25, 1]], True),  # pierces
        ([[0.2, 0.2, 1.5], [0.2, 0.2, 3], [0.3, 0.25, 3]], False),  # above
        ([[0.1, 0.1, 0], [0.3, 0.1, 0], [0.1, 0.3, 0]], True),  # coplanar, inside
        ([[1, 1, 0], [2, 1, 0], [1, 2, 0]], False),  # coplanar, apart
        ([[0.5, 0.5, 0], [2, 1, 0], [1, 2, 0]], True),  # a corner on the hypotenuse
        ([[0.5, 0.5, 0], [2, 2, 1], [2, 2, -1]], True),  # a corner touching, not coplanar
        ([[0.5 + 1e-15, 0.5, 0], [2, 2, 1], [2, 2, -1]], False),  # 1e-15 beyond it
    ],
)
def test_triangle_pairs(other: list, meets: bool) -> None:
    assert triangles_intersect(T0[None], np.array(other, float)[None])[0] == meets


def test_orient3d_exact_near_coplanar() -> None:
    rng = np.random.default_rng(1)
    a, b, c = rng.random((3, 500, 3))
    u, w = rng.random((2, 500, 1))
    d = a + u * (b - a) + w * (c - a)  # on the plane, rounded: tiny signs either way
    d[::3] += rng.normal(0, 1e-17, (len(d[::3]), 3))
    got = orient3d(a, b, c, d)
    for i in range(len(a)):
        A, B, C, D = ([Fraction(x) for x in p[i]] for p in (a, b, c, d))
        ad = [A[k] - D[k] for k in range(3)]
        bd = [B[k] - D[k] for k in range(3)]
        cd = [C[k] - D[k] for k in range(3)]
        det = (
            ad[2] * (bd[0] * cd[1] - bd[1] * cd[0])
            + bd[2] * (cd[0] * ad[1] - cd[1] * ad[0])
            + cd[2] * (ad[0] * bd[1] - ad[1] * bd[0])
        )
        assert got[i] == (det > 0) - (det < 0)


def figure_eight(lift: float, n: int = 240, radius: float = 0.05) -> MeshArrays:
    """A closed tube along x = sin t, y = sin t cos t, z = lift cos t: it passes the origin at
    t = 0 and t = pi, at heights +-lift, so it crosses itself when 2 lift < 2 radius."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    spine = np.stack([np.sin(t), np.sin(t) * np.cos(t), lift * np.cos(t)], axis=1)
    frames = rotation_minimizing_frames(spine, closed=True)
    return sweep(frames, radius=radius, closed=True, caps=False)


def test_self_crossing_tube() -> None:
    crossed = figure_eight(lift=0.0)
    tris, _ = fan_triangles(crossed)
    res = self_intersections(crossed.vertices, tris)
    assert res["count"] > 0
    assert 0 < len(res["points"]) <= 5
    # every location is where the two passes meet: near the origin, inside both tubes
    assert np.all(np.linalg.norm(np.array(res["points"]), axis=1) < 0.15)
    apart = figure_eight(lift=0.2)  # passes 0.4 apart, tubes 0.1 thick
    tris, _ = fan_triangles(apart)
    assert self_intersections(apart.vertices, tris)["count"] == 0


def test_pair_cap_refuses_before_allocating() -> None:
    mesh = figure_eight(lift=0.0)
    tris, _ = fan_triangles(mesh)
    with pytest.raises(LimitExceeded) as err:
        self_intersections(mesh.vertices, tris, max_pairs=100)
    assert err.value.field == "max_pairs"


def sphere(r: float, s: int, center: tuple = (0, 0, 0)) -> tuple[np.ndarray, np.ndarray]:
    v, f = unit_icosphere(s)
    return v * r + np.asarray(center, float), f


def inradius(v: np.ndarray, f: np.ndarray) -> float:
    """Least distance from the origin to a face plane of a polyhedron about the origin."""
    t = v[f]
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return float(np.abs(np.einsum("ij,ij->i", t[:, 0], n)).min())


def test_concentric_shell_thickness() -> None:
    vo, fo = sphere(1.0, 3)
    vi, fi = sphere(0.9, 3)
    v = np.concatenate([vo, vi])
    f = np.concatenate([fo, fi[:, ::-1] + len(vo)])  # the inner shell faces the centre
    res = min_thickness(v, f)
    assert res is not None
    # above: the aligned vertex pairs are exactly 0.1 apart; below: the outer polyhedron
    # holds the ball of its inradius, the inner one lies in the ball of radius 0.9
    low = inradius(vo, fo) - 0.9
    assert low <= res["thickness"] <= 0.1
    assert 0.1 - low < 0.01
    a, b = (np.array(p) for p in res["points"])
    assert abs(np.linalg.norm(a - b) - (res["thickness"])) < 1e-6


def test_single_sphere_thickness_is_its_diameter() -> None:
    v, f = sphere(1.0, 2)
    res = min_thickness(v, f)
    assert res is not None
    # a face's points lie within angle alpha of its centre's direction; a face across whose
    # projection overlaps it lies within 3 alpha of the antipode: chords >= 2 cos(2 alpha)
    t = v[f]
    c = t.mean(axis=1)
    c /= np.linalg.norm(c, axis=1, keepdims=True)
    alpha = float(np.arccos(np.clip(np.einsum("kij,ki->kj", t, c), -1, 1)).max())
    assert 2 * np.cos(2 * alpha) - 1e-9 <= res["thickness"] <= 2.0


def test_two_spheres_clearance() -> None:
    va, fa = sphere(1.0, 1)
    vb, fb = sphere(1.0, 1, (3.0, 0, 0))
    res = clearance(va, fa, vb, fb, closed_a=True, closed_b=True)
    assert not res["overlapping"] and not res["surfaces_meet"]
    # brute force over all 80 x 80 triangle pairs: the exact polyhedral distance
    i, j = np.meshgrid(np.arange(len(fa)), np.arange(len(fb)), indexing="ij")
    d, _, _ = triangle_distances(va[fa][i.ravel()], vb[fb][j.ravel()])
    true = float(d.min())
    assert true - 1e-8 <= res["distance"] <= true
    assert 1.0 - 1e-8 <= res["distance"] <= 1.0 + 2 * (1 - inradius(va, fa))
    # dense samples of both surfaces are never nearer than the reported distance
    rng = np.random.default_rng(0)
    w = rng.dirichlet(np.ones(3), 20000)
    sa = np.einsum("kj,kji->ki", w, va[fa][rng.integers(0, len(fa), 20000)])
    sb = np.einsum("kj,kji->ki", w, vb[fb][rng.integers(0, len(fb), 20000)])
    from scipy.spatial import cKDTree

    assert cKDTree(sb).query(sa)[0].min() >= res["distance"]


def test_fine_spheres_clearance_within_tessellation() -> None:
    va, fa = sphere(1.0, 4)
    vb, fb = sphere(1.0, 4, (3.0, 0, 0))
    res = clearance(va, fa, vb, fb, closed_a=True, closed_b=True)
    assert 1.0 - 1e-8 <= res["distance"] <= 1.0 + 2 * (1 - inradius(va, fa))


def test_overlap_and_inside() -> None:
    va, fa = sphere(1.0, 2)
    vb, fb = sphere(1.0, 2, (1.5, 0, 0))
    res = clearance(va, fa, vb, fb, closed_a=True, closed_b=True)
    assert res["overlapping"] and res["surfaces_meet"] and res["distance"] == 0.0
    vc, fc = sphere(0.3, 2, (0.1, 0, 0))
    res = clearance(va, fa, vc, fc, closed_a=True, closed_b=True)
    assert res["overlapping"] and not res["surfaces_meet"] and res["inside"]
    assert 0.55 < res["distance"] < 0.6  # the gap between the walls: 1 - 0.4, less tessellation


def cube() -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float)
    f = np.array(
        [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    )
    return v, f


def test_cube_quality_and_duplicated_vertex() -> None:
    v, f = cube()
    q = quality(MeshArrays.from_faces(v, f))
    assert (q["edges"], q["coincident_vertices"], q["zero_area_faces"]) == (12, 0, 0)
    assert q["edge_min"] == q["edge_max"] == q["edge_mean"] == 1.0
    v2 = np.concatenate([v, v[:1]])
    f2 = f.copy()
    f2[0, 0] = 8  # one face uses the copy of vertex 0
    q = quality(MeshArrays.from_faces(v2, f2))
    assert q["coincident_vertices"] == 1
    near = np.concatenate([v, v[:1] + np.array([1e-10, 0, 0])])
    assert quality(MeshArrays.from_faces(near, f), tolerance=1e-9)["coincident_vertices"] == 1
    assert quality(MeshArrays.from_faces(near, f), tolerance=1e-11)["coincident_vertices"] == 0


def test_zero_area_faces() -> None:
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [0.5, 1e-12, 0]], float)
    f = np.array([[0, 1, 3], [0, 2, 1], [0, 2, 4]])  # a good one, a collinear one, a sliver
    q = quality(MeshArrays.from_faces(v, f), tolerance=1e-9)
    assert q["zero_area_faces"] == 2
    assert quality(MeshArrays.from_faces(v, f), tolerance=0.0)["zero_area_faces"] == 1
