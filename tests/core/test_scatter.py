from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from recipes import primitives, scatter
from recipes.errors import InvalidInput, LimitExceeded
from recipes.mesh import MeshArrays


def test_box_points_are_seeded_and_inside():
    a = scatter.in_box(5000, (-1, 0, 2), (1, 3, 2.5), seed=7)
    b = scatter.in_box(5000, (-1, 0, 2), (1, 3, 2.5), seed=7)
    c = scatter.in_box(5000, (-1, 0, 2), (1, 3, 2.5), seed=8)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert (a >= [-1, 0, 2]).all() and (a <= [1, 3, 2.5]).all()
    assert np.allclose(a.mean(axis=0), [0, 1.5, 2.25], atol=0.05)


def test_ball_and_ellipsoid_are_uniform():
    p = scatter.in_ellipsoid(40000, center=(1, 2, 3), radii=2.0, seed=1)
    r = np.linalg.norm(p - [1, 2, 3], axis=1)
    assert r.max() <= 2.0
    # Uniform in volume: P(r < R/2) = 1/8.
    assert (r < 1.0).mean() == pytest.approx(1 / 8, abs=0.01)
    e = scatter.in_ellipsoid(20000, radii=(3, 1, 0.5), seed=2)
    assert (((e / [3, 1, 0.5]) ** 2).sum(axis=1) <= 1 + 1e-12).all()
    s = scatter.on_sphere(1000, radius=2.5, seed=3)
    assert np.allclose(np.linalg.norm(s, axis=1), 2.5)


def test_poisson_disk_spacing_is_respected():
    p = scatter.in_box(800, min_spacing=0.06, seed=4)
    assert len(p) == 800
    d, _ = cKDTree(p).query(p, k=2)
    assert d[:, 1].min() >= 0.06
    full = scatter.in_box(None, min_spacing=0.15, seed=4)
    d, _ = cKDTree(full).query(full, k=2)
    assert d[:, 1].min() >= 0.15 and len(full) > 150  # near-maximal (~0.35 packing)
    with pytest.raises(InvalidInput) as e:
        scatter.in_box(10_000, min_spacing=0.2, seed=0)
    assert e.value.field == "count" and "fit" in e.value.message


def test_inside_mesh_matches_the_analytic_sphere():
    ico = primitives.icosphere(1.0, 4)
    q = np.random.default_rng(5).uniform(-1.1, 1.1, (30000, 3))
    inside = scatter.inside_mesh(ico, q)
    r = np.linalg.norm(q, axis=1)
    # The icosphere lies between its inradius (~0.9976 for level 4) and 1.
    assert inside[r < 0.99].all() and not inside[r > 1.0].any()


def test_in_mesh_samples_a_cylinders_volume_uniformly():
    cyl = primitives.cylinder(1.0, 2.0, 64)
    p = scatter.in_mesh(cyl, 20000, seed=6)
    rho = np.hypot(p[:, 0], p[:, 1])
    assert rho.max() <= 1.0 and np.abs(p[:, 2]).max() <= 1.0
    assert (rho < 0.5).mean() == pytest.approx(0.25, abs=0.015)
    assert (p[:, 2] > 0).mean() == pytest.approx(0.5, abs=0.015)


def test_surface_sampling_is_area_weighted():
    cyl = primitives.cylinder(1.0, 2.0, 128)
    p, faces = scatter.on_surface(cyl, 40000, seed=7, return_faces=True)
    on_caps = faces >= 128  # the two n-gon caps come after the side quads
    side_area = 128 * 2.0 * 2 * np.sin(np.pi / 128)
    cap_area = 2 * 0.5 * 128 * np.sin(2 * np.pi / 128)
    assert on_caps.mean() == pytest.approx(cap_area / (cap_area + side_area), abs=0.01)
    assert np.allclose(np.abs(p[on_caps, 2]), 1.0)


def test_bad_meshes_and_counts_are_refused():
    open_mesh = MeshArrays.from_faces(np.eye(3), [[0, 1, 2]])
    with pytest.raises(InvalidInput) as e:
        scatter.in_mesh(open_mesh, 10)
    assert e.value.field == "mesh"
    with pytest.raises(InvalidInput) as e:
        scatter.in_box(0)
    assert e.value.field == "count"
    with pytest.raises(InvalidInput):
        scatter.in_box(3_000_000)
    with pytest.raises(InvalidInput) as e:
        scatter.in_box(10, low=(0, 0, 0), high=(1, 0, 1))
    assert e.value.field == "high"
    with pytest.raises(LimitExceeded):
        scatter.in_box(None, min_spacing=1e-4)
