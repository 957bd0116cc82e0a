"""Differential growth (recipes.growth) and exact segment intersection (recipes.intersect)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from scipy.spatial import Delaunay

from recipes.errors import InvalidInput
from recipes.growth import grow_curve, grow_surface
from recipes.intersect import (
    orient2d,
    polyline_self_intersections,
    project_to_plane,
    segments_intersect_2d,
)
from recipes.mesh import MeshArrays
from recipes.meshops import check_oriented_manifold, edge_topology, triangle_areas


def jittered_disc(radius: float = 6.0, h: float = 1.0, jitter: float = 0.2, seed: int = 1):
    """Hexagonal points in a disc, jittered (a regular grid has zero spring force), Delaunay,
    counter-clockwise; hull slivers (an edge > 1.7 h) dropped. Returns vertices (n, 3), tris."""
    rng = np.random.default_rng(seed)
    j, i = np.mgrid[-10:11, -10:11]
    P = np.stack([(i + 0.5 * (j % 2)) * h, j * h * np.sqrt(3) / 2], -1).reshape(-1, 2)
    P = P[(P**2).sum(1) <= radius**2]
    P = P + rng.uniform(-jitter, jitter, P.shape) * h
    tri = Delaunay(P).simplices
    a, b, c = P[tri[:, 0]], P[tri[:, 1]], P[tri[:, 2]]
    cw = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0] < 0
    tri[cw] = tri[cw][:, [0, 2, 1]]
    longest = np.max(
        [np.linalg.norm(P[tri[:, k]] - P[tri[:, (k + 1) % 3]], axis=1) for k in range(3)], 0
    )
    tri = tri[longest < 1.7 * h]
    used = np.unique(tri)
    remap = np.full(len(P), -1)
    remap[used] = np.arange(len(used))
    return np.c_[P[used], np.zeros(len(used))], remap[tri]


def jittered_circle(n: int = 60, radius: float = 5.0, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    th = np.linspace(0, 2 * np.pi, n, endpoint=False) + rng.uniform(-0.02, 0.02, n)
    r = radius * (1 + rng.uniform(-0.03, 0.03, n))
    return np.c_[r * np.cos(th), r * np.sin(th)]


def edges_of(mesh: MeshArrays):
    F = mesh.corner_verts.reshape(-1, 3).astype(np.int64)
    X = mesh.vertices.astype(np.float64)
    E, _, count = edge_topology(F, len(X))
    return X, F, E, count, np.linalg.norm(X[E[:, 1]] - X[E[:, 0]], axis=1)


@pytest.fixture(scope="module")
def disc():
    return jittered_disc()


@pytest.fixture(scope="module")
def grown(disc):
    V, F = disc
    return grow_surface(V, F, iterations=40, noise=0.1, seed=3)


# ------------------------------------------------------------------ surface


def test_surface_grows_within_bounds(disc, grown):
    V, _ = disc
    st = grown.stats
    X, F, _, _, ln = edges_of(grown.mesh)
    assert st["stop_reason"] == "completed" and st["iterations"] == 40
    assert len(X) > 2 * len(V) and st["splits"] > 0
    assert np.isfinite(X).all()
    check_oriented_manifold(F, len(X), "grown")  # valid manifold, consistent winding
    # upper bound: guaranteed
    assert st["over_split"] == 0
    assert ln.max() <= st["split_length"] * (1 + 1e-6)  # float32 output
    # lower bound: guaranteed on motion and for split halves; new medians may start shorter
    # (counted); measured on this disc: >= 0.3 min_length
    assert ln.min() >= 0.3 * st["min_length"]
    assert (ln < st["min_length"]).sum() <= st["short_splits"]
    assert st["area"] > 1.5 * st["area_initial"]
    assert np.isclose(st["area"], triangle_areas(X, F).sum(), rtol=1e-4)
    assert np.ptp(X[:, 2]) > 0  # noise lifted it out of its plane


def test_surface_has_no_folded_triangles(grown):
    """Neighbouring triangles keep agreeing normals (no triangle flipped over)."""
    X, F, _, count, _ = edges_of(grown.mesh)
    n = np.cross(X[F[:, 1]] - X[F[:, 0]], X[F[:, 2]] - X[F[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    _, FE, _ = edge_topology(F, len(X))
    flat = FE.ravel()
    order = np.argsort(flat, kind="stable")
    inner = np.flatnonzero(count == 2)
    at = np.searchsorted(flat[order], inner)
    f1, f2 = order[at] // 3, order[at + 1] // 3
    dots = np.einsum("ij,ij->i", n[f1], n[f2])
    # no bending energy beyond the umbrella smoothing: a few sharp creases remain (measured
    # 96.7 % agreeing at noise 0.1); flipped-over sheets would show as a large fraction
    assert (dots > 0).mean() > 0.95, np.sort(dots)[:10]


def test_surface_deterministic(disc, grown):
    V, F = disc
    again = grow_surface(V, F, iterations=40, noise=0.1, seed=3)
    assert np.array_equal(again.mesh.vertices, grown.mesh.vertices)
    assert np.array_equal(again.mesh.corner_verts, grown.mesh.corner_verts)
    other = grow_surface(V, F, iterations=40, noise=0.1, seed=4)
    assert not np.array_equal(other.mesh.vertices[: len(V)], grown.mesh.vertices[: len(V)])


def test_frozen_vertices_do_not_move(disc):
    V, F = disc
    w = np.where(V[:, 0] < -2.0, 0.0, 1.0)
    r = grow_surface(V, F, iterations=30, noise=0.2, weights=w)
    frozen = w == 0
    assert frozen.sum() > 20
    assert np.array_equal(r.mesh.vertices[: len(V)][frozen], V[frozen].astype(np.float32))
    assert r.stats["vertices"] > len(V)
    moved = np.linalg.norm(r.mesh.vertices[: len(V)][~frozen] - V[~frozen], axis=1)
    assert moved.max() > 0.1


def test_pinned_boundary(disc):
    V, F = disc
    _, _, E, count, _ = edges_of(MeshArrays.from_faces(V, F))
    boundary = np.unique(E[count == 1])
    r = grow_surface(V, F, iterations=30, boundary_stiffness=1.0, noise=0.1)
    assert np.array_equal(r.mesh.vertices[boundary], V[boundary].astype(np.float32))
    X, _, _, _, ln = edges_of(r.mesh)
    assert r.stats["vertices"] > len(V) and ln.max() <= r.stats["split_length"] * (1 + 1e-6)
    assert np.ptp(X[:, 2]) > 0.5  # growth inside a pinned rim has to buckle


def test_relaxation_only_keeps_topology(disc):
    V, F = disc
    r = grow_surface(V, F, iterations=20, growth_rate=0.0, split=False, repulsion=0.0)
    assert r.stats["vertices"] == len(V) and r.stats["splits"] == 0
    assert np.array_equal(r.mesh.corner_verts.reshape(-1, 3), F)


def test_quad_mesh_input_and_cap():
    g = np.stack(np.meshgrid(np.arange(12.0), np.arange(12.0)), -1).reshape(-1, 2)
    g += np.random.default_rng(0).uniform(-0.15, 0.15, g.shape)
    V = np.c_[g, np.zeros(len(g))]
    k = np.arange(144).reshape(12, 12)[:-1, :-1].ravel()
    quads = np.stack([k, k + 1, k + 13, k + 12], 1)
    r = grow_surface(MeshArrays.from_faces(V, quads), iterations=200, max_vertices=400)
    assert r.stats["stop_reason"] == "max_vertices"
    assert 144 < r.stats["vertices"] <= 400


def test_progress_and_cancel(disc):
    V, F = disc
    calls = []

    def progress(i, n, nv):
        calls.append((i, n, nv))
        return i < 5

    r = grow_surface(V, F, iterations=50, progress=progress)
    assert r.stats["stop_reason"] == "cancelled" and r.stats["iterations"] == 5
    assert [c[0] for c in calls] == [1, 2, 3, 4, 5] and calls[0][1] == 50


def test_surface_bad_input(disc):
    V, F = disc
    with pytest.raises(InvalidInput) as e:
        grow_surface(V, np.concatenate([F, F[:1]]))
    assert e.value.field == "triangles"
    flipped = F.copy()
    flipped[0] = flipped[0, ::-1]
    with pytest.raises(InvalidInput, match="winding"):
        grow_surface(V, flipped)
    with pytest.raises(InvalidInput) as e:
        grow_surface(V, F, weights=np.full(len(V), 2.0))
    assert e.value.field == "weights[0]"
    with pytest.raises(InvalidInput) as e:
        grow_surface(V, F, split_length=1.5, min_length=1.0)
    assert e.value.field == "min_length"
    with pytest.raises(InvalidInput) as e:
        grow_surface(V, F, iterations=10**6)
    assert e.value.field == "iterations"


# ------------------------------------------------------------------ curve


@pytest.fixture(scope="module")
def circle():
    return jittered_circle()


@pytest.fixture(scope="module")
def grown_curve(circle):
    return grow_curve(circle, iterations=120, noise=0.5, seed=2)


def test_curve_grows_within_bounds(circle, grown_curve):
    st = grown_curve.stats
    P = grown_curve.points
    assert P.shape[1] == 2 and np.isfinite(P).all()
    assert len(P) > 3 * len(circle)
    ln = np.linalg.norm(np.roll(P, -1, 0) - P, axis=1)
    assert ln.max() <= st["split_length"] and st["over_split"] == 0
    assert ln.min() >= st["min_length"]  # curves: a hard bound
    assert st["length"] > 3 * st["length_initial"]


def test_curve_never_crosses_itself(grown_curve):
    assert len(polyline_self_intersections(grown_curve.points, closed=True)) == 0
    # the default radius (2 * split_length) kept it apart without the guard
    assert grown_curve.stats["crossing_guard"] == 0


def test_curve_guard_at_minimum_radius(circle):
    r = grow_curve(circle, iterations=120, noise=0.5, repulsion_radius=None, seed=2)
    L = r.stats["split_length"]
    tight = grow_curve(circle, iterations=100, noise=0.5, repulsion_radius=L, seed=2)
    assert len(polyline_self_intersections(tight.points)) == 0


def test_curve_deterministic_and_frozen(circle, grown_curve):
    again = grow_curve(circle, iterations=120, noise=0.5, seed=2)
    assert np.array_equal(again.points, grown_curve.points)
    w = np.where(circle[:, 1] > 2.0, 0.0, 1.0)
    r = grow_curve(circle, iterations=60, noise=0.5, weights=w)
    src = r.source_index
    kept = src >= 0
    assert np.array_equal(np.sort(src[kept]), np.arange(len(circle)))
    frozen_out = kept & (w[np.maximum(src, 0)] == 0)
    assert frozen_out.sum() == (w == 0).sum() > 5
    assert np.array_equal(r.points[frozen_out], circle[src[frozen_out]])


def test_curve_in_a_tilted_plane_stays_planar(circle):
    c, s = np.cos(0.7), np.sin(0.7)
    R = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    P3 = np.c_[circle, np.zeros(len(circle))] @ R.T + [1.0, 2.0, 3.0]
    r = grow_curve(P3, iterations=60, noise=0.3)
    assert r.points.shape[1] == 3
    n = R @ [0, 0, 1]
    assert np.abs((r.points - [1.0, 2.0, 3.0]) @ n).max() < 1e-9
    assert len(polyline_self_intersections(r.points, normal=n)) == 0


def test_curve_bad_input(circle):
    bow = np.array([[0, 0], [2, 2], [2, 0], [0, 2]], float)  # a figure eight
    with pytest.raises(InvalidInput, match="crosses itself"):
        grow_curve(bow)
    with pytest.raises(InvalidInput) as e:
        grow_curve(circle, repulsion_radius=0.1)
    assert e.value.field == "repulsion_radius"
    with pytest.raises(InvalidInput) as e:
        grow_curve(circle[:2])
    assert e.value.field == "points"


# ------------------------------------------------------------------ intersect


def test_orient2d_exact_near_collinear():
    # b is the float midpoint of a-c up to rounding: float64 formulas can get the sign wrong
    a = np.array([[0.1, 0.1]])
    c = np.array([[0.3, 0.3]])
    rng = np.random.default_rng(0)
    t = rng.uniform(0, 1, 2000)
    b = np.c_[0.1 + t * 0.2, 0.1 + t * 0.2] + rng.integers(-2, 3, (2000, 2)) * 1e-17
    got = orient2d(np.repeat(a, 2000, 0), b, np.repeat(c, 2000, 0))
    ref = []
    for bx, by in b:
        ax, ay, cx, cy = (Fraction(x) for x in (0.1, 0.1, 0.3, 0.3))
        d = (ax - cx) * (Fraction(by) - cy) - (ay - cy) * (Fraction(bx) - cx)
        ref.append((d > 0) - (d < 0))
    assert np.array_equal(got, ref)


def test_segment_cases():
    p0 = [[0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0]]
    p1 = [[2, 2], [2, 0], [2, 0], [2, 0], [1, 1], [2, 0]]
    q0 = [[0, 2], [1, 0], [3, 0], [1, -1], [2, 2], [2, 0]]
    q1 = [[2, 0], [3, 0], [4, 0], [1, 1], [3, 3], [3, 1]]
    got = segments_intersect_2d(p0, p1, q0, q1)
    # cross, collinear overlap, collinear apart, T through, collinear disjoint, shared end
    assert got.tolist() == [True, True, False, True, False, True]


def test_polyline_intersections_match_brute_force():
    rng = np.random.default_rng(5)
    P = rng.uniform(0, 10, (40, 2))
    got = {tuple(x) for x in polyline_self_intersections(P).tolist()}
    n = len(P)
    ref = set()
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue
            if segments_intersect_2d(P[i], P[(i + 1) % n], P[j], P[(j + 1) % n])[0]:
                ref.add((i, j))
    assert got == ref and len(ref) > 10
    assert len(polyline_self_intersections(jittered_circle())) == 0
    fold = np.array([[0, 0], [2, 0], [1, 0]], float)  # goes back along itself
    assert len(polyline_self_intersections(fold, closed=False)) == 1


def test_projection_roundtrip():
    P = np.c_[jittered_circle(), np.zeros(60)]
    assert np.allclose(
        np.linalg.norm(project_to_plane(P), axis=1),
        np.linalg.norm(P[:, :2] - P[:, :2].mean(0), axis=1),
    )
