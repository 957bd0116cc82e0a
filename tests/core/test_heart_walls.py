"""The heart's walls and septa are certified lower bounds (recipes.heart.surface_minimum,
ellipsoid_gap): never above the true minimum, checked against exact answers and dense
independent estimates."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from recipes.ellipsoid import icosphere
from recipes.heart import (
    HEART_CHAMBERS,
    WALL_TOLERANCE,
    Chamber,
    chamber_overlaps,
    chambers_inside,
    ellipsoid_gap,
    surface_minimum,
)
from recipes.mesh import MeshArrays


def dense_surface(ch: Chamber, n: int = 200_000, seed: int = 0) -> np.ndarray:
    """n random points on the chamber's surface (independent of the icosphere samples)."""
    u = np.random.default_rng(seed).normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    return np.asarray(ch.center) + u * np.asarray(ch.semi_axes)


def test_two_spheres_gap_is_exact() -> None:
    a = Chamber("a", (0.0, 0.0, 0.0), (0.01, 0.01, 0.01))
    b = Chamber("b", (0.03, 0.01, -0.004), (0.005, 0.005, 0.005))
    exact = np.linalg.norm([0.03, 0.01, -0.004]) - 0.015
    g = ellipsoid_gap(a, b)
    assert g["lower"] == pytest.approx(exact, abs=1e-14)
    assert g["lower"] <= exact + 1e-15 and g["upper"] >= exact - 1e-15


def test_sphere_inside_sphere_shell_wall() -> None:
    # A sphere of radius 0.01 at 0.003 from the centre of a fine polyhedral sphere of radius
    # 0.03: the wall is the distance to the nearest face plane, a known exact minimum below.
    U, F = icosphere(4)
    V = 0.03 * U
    shell = MeshArrays.from_faces(V, F)
    ch = Chamber("c", (0.003, 0.0, 0.0), (0.01, 0.01, 0.01))
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    n /= np.linalg.norm(n, axis=1)[:, None]
    off = np.einsum("ij,ij->i", n, V[F[:, 0]])
    # Inside a convex polyhedron, distance to the boundary = min over faces of off - n.p; the
    # sphere's minimum of that over faces is exact: off - n.c - r.
    exact = float((off - n @ np.asarray(ch.center) - 0.01).min())
    r = chambers_inside(shell, {"c": ch}, min_wall=0.0)["c"]
    assert r["min_wall_m"] <= exact <= r["min_wall_upper_m"] + 1e-12
    assert exact - r["min_wall_m"] <= WALL_TOLERANCE + 1e-12


def test_wall_bound_below_a_dense_estimate() -> None:
    # An ellipsoid in a convex polyhedral shell: the dense estimate (200k random surface points,
    # exact plane distances) can only be above the true minimum; the bound must be below it.
    U, F = icosphere(3)
    V = U * np.array([0.045, 0.035, 0.06])
    shell = MeshArrays.from_faces(V, F)
    ch = Chamber("c", (0.008, -0.004, 0.01), (0.025, 0.02, 0.03), (10.0, 20.0, 5.0))
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    n /= np.linalg.norm(n, axis=1)[:, None]
    off = np.einsum("ij,ij->i", n, V[F[:, 0]])

    def wall(P: np.ndarray) -> np.ndarray:
        return np.min(off[None, :] - P @ n.T, axis=1)

    from recipes.ellipsoid import rotation_matrix

    u = np.random.default_rng(1).normal(size=(200_000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    R = rotation_matrix(ch.rotation)
    dense = float(wall(np.asarray(ch.center) + (u * np.asarray(ch.semi_axes)) @ R.T).min())
    m = surface_minimum(ch, wall)
    assert m["lower"] <= dense
    assert dense - m["lower"] < 5e-5  # within 0.05 mm of the dense estimate
    r = chambers_inside(shell, {"c": ch}, min_wall=0.0)["c"]
    assert r["min_wall_m"] <= dense and dense - r["min_wall_m"] < 5e-5


def test_schematic_septa_never_above_dense_sampling() -> None:
    # The figures: dense sampling gives at most 3.17 mm (LA-RA) and 5.40 mm (LV-RV);
    # the old report said 3.36 and 5.52.
    ov = chamber_overlaps()
    for pair in ("LA-RA", "LV-RV"):
        a, b = (HEART_CHAMBERS[x] for x in pair.split("-"))
        pa, pb = dense_surface(a, seed=3), dense_surface(b, seed=2)
        # Only points within max semi-axis + 6 mm of the other centre can be a closest pair
        # (the gaps are < 6 mm): a filter, not a use of the result under test.
        pa = pa[np.linalg.norm(pa - b.center, axis=1) <= max(b.semi_axes) + 0.006]
        pb = pb[np.linalg.norm(pb - a.center, axis=1) <= max(a.semi_axes) + 0.006]
        dense = float(cKDTree(pb).query(pa)[0].min())
        gap = ov[pair]["gap_m"]
        assert gap <= dense, pair
        assert dense - gap < 2e-4, pair  # the dense estimate's own spacing error
        assert ov[pair]["gap_upper_m"] == pytest.approx(gap, abs=1e-9)
    assert ov["LA-RA"]["gap_m"] <= 0.00317 and ov["LV-RV"]["gap_m"] <= 0.00540


def test_intersecting_ellipsoids_have_no_gap() -> None:
    a = Chamber("a", (0.0, 0.0, 0.0), (0.02, 0.01, 0.01))
    b = Chamber("b", (0.025, 0.0, 0.0), (0.01, 0.02, 0.01))
    assert ellipsoid_gap(a, b)["lower"] < 0
    ov = chamber_overlaps({"a": a, "b": b})["a-b"]
    assert ov["intersect"] and ov["gap_m"] == 0.0
