"""Perlin noise (Perlin 2002) and its vector fields: determinism, lattice zeros, smoothness,
analytic gradient against finite differences, curl divergence, point evaluator equality."""

from __future__ import annotations

import numpy as np
import pytest

from recipes import noise
from recipes.errors import InvalidInput

RNG = np.random.default_rng(7)
PTS = RNG.uniform(-4, 4, (3000, 3))


def test_same_seed_gives_same_values_and_other_seeds_differ():
    a = noise.perlin3(PTS, 1.5, seed=3)
    assert np.array_equal(a, noise.perlin3(PTS, 1.5, seed=3))
    b = noise.perlin3(PTS, 1.5, seed=4)
    assert np.abs(a - b).max() > 0.1


def test_noise_is_zero_on_the_lattice_of_spacing_one_over_frequency():
    lattice = RNG.integers(-20, 20, (200, 3)) / 2.5  # frequency 2.5 -> spacing 0.4
    assert np.abs(noise.perlin3(lattice, 2.5, seed=1)).max() < 1e-12


def test_values_lie_within_minus_one_one_and_vary():
    v = noise.perlin3(PTS, 1.0)
    assert np.abs(v).max() <= 1.0
    assert v.std() > 0.1


def test_analytic_gradient_matches_central_differences():
    v, g = noise.perlin3_grad(PTS[:500], 2.0, seed=5)
    h = 1e-6
    fd = np.stack(
        [
            (noise.perlin3(PTS[:500] + h * e, 2.0, 5) - noise.perlin3(PTS[:500] - h * e, 2.0, 5))
            / (2 * h)
            for e in np.eye(3)
        ],
        axis=1,
    )
    assert np.allclose(v, noise.perlin3(PTS[:500], 2.0, 5))
    assert np.abs(fd - g).max() < 1e-7 * max(1.0, np.abs(g).max())


def test_noise_is_continuous_across_cell_faces():
    # Points just either side of the x = 1 lattice plane agree to first order.
    p = np.column_stack([np.full(200, 1.0), RNG.uniform(0, 3, 200), RNG.uniform(0, 3, 200)])
    eps = 1e-9
    step = np.array([eps, 0.0, 0.0])
    left = noise.perlin3(p - step)
    right = noise.perlin3(p + step)
    assert np.abs(left - right).max() < 1e-7


def test_offset_components_are_decorrelated():
    v = noise.noise_vector(RNG.uniform(-20, 20, (20000, 3)), 1.0, seed=2)
    c = np.corrcoef(v.T)
    assert np.abs(c[np.triu_indices(3, 1)]).max() < 0.05


def test_curl_field_is_divergence_free():
    p = PTS[:300]
    h = 1e-5
    div = sum(
        (
            noise.noise_vector(p + h * e, 1.3, 9, "curl")[:, i]
            - noise.noise_vector(p - h * e, 1.3, 9, "curl")[:, i]
        )
        / (2 * h)
        for i, e in enumerate(np.eye(3))
    )
    # Compare with the size of a single partial derivative of the field.
    dux = (
        noise.noise_vector(p + h * np.eye(3)[1], 1.3, 9, "curl")[:, 0]
        - noise.noise_vector(p - h * np.eye(3)[1], 1.3, 9, "curl")[:, 0]
    ) / (2 * h)
    assert np.abs(dux).mean() > 0.3
    assert np.abs(div).max() < 1e-5


def test_point_evaluator_equals_batched_offset_field():
    fn = noise.point_noise_vector(2.0, seed=11)
    ref = noise.noise_vector(PTS[:1000], 2.0, seed=11)
    mine = np.array([fn(*p) for p in PTS[:1000].tolist()])
    assert np.abs(mine - ref).max() < 1e-14


def test_perlin1_is_zero_at_integers_and_smooth():
    t = np.arange(-50, 50, dtype=float)
    assert np.abs(noise.perlin1(t, 3)).max() < 1e-15
    s = np.linspace(0, 10, 10001)
    v = noise.perlin1(s, 3)
    assert np.abs(np.diff(v)).max() < 5e-3  # step 1e-3: slope bounded by ~2.5


def test_bad_inputs_name_the_field():
    with pytest.raises(InvalidInput, match="frequency"):
        noise.perlin3(PTS, 0.0)
    with pytest.raises(InvalidInput, match="mode"):
        noise.noise_vector(PTS, 1.0, 0, "swirl")
    with pytest.raises(InvalidInput, match="points"):
        noise.perlin3([[0.0, np.nan, 0.0]])
    with pytest.raises(InvalidInput, match="seed"):
        noise.perlin3(PTS, 1.0, seed=-1)


# --- LatticeNoise: the field sampled on a finer lattice and interpolated ---------------------


@pytest.mark.parametrize("mode", ["offset", "curl"])
def test_lattice_nodes_equal_the_exact_field(mode):
    lat = noise.LatticeNoise(2.5, seed=9, mode=mode, subdivisions=8)
    nodes = RNG.integers(-200, 200, (400, 3)) / (2.5 * 8)  # lattice spacing 1 / (f k)
    exact = noise.noise_vector(nodes, 2.5, 9, mode)
    fn = lat.point_evaluator()
    assert np.abs(np.array([fn(*p) for p in nodes.tolist()]) - exact).max() < 1e-12
    assert np.abs(lat.field(nodes) - exact).max() < 1e-12


@pytest.mark.parametrize("mode", ["offset", "curl"])
def test_lattice_point_evaluator_equals_the_batched_field(mode):
    lat = noise.LatticeNoise(3.0, seed=42, mode=mode)
    pts = RNG.uniform(-1, 1, (3000, 3))
    fn = lat.point_evaluator()
    assert np.abs(np.array([fn(*p) for p in pts.tolist()]) - lat.field(pts)).max() < 1e-14


def test_lattice_interpolation_error_is_small_and_second_order():
    pts = RNG.uniform(-3, 3, (20000, 3))
    exact = noise.noise_vector(pts, 1.0, 4)
    err = {
        k: np.abs(noise.LatticeNoise(1.0, 4, subdivisions=k).field(pts) - exact) for k in (4, 8, 16)
    }
    # The documented figures (noise.py): k = 8, the default, max ~0.04, rms ~0.009 per
    # component of values in [-1, 1]; bound them with a margin for the sample.
    assert err[8].max() < 0.05 and np.sqrt((err[8] ** 2).mean()) < 0.012
    # Trilinear interpolation is second order: halving the spacing quarters the error.
    for coarse, fine in ((4, 8), (8, 16)):
        ratio = np.sqrt((err[coarse] ** 2).mean() / (err[fine] ** 2).mean())
        assert 3.0 < ratio < 5.0
    # And within the classical bound (h^2 / 8) sum_i max |d^2 n / dx_i^2| for k = 8, with
    # the second derivatives measured by differences of the analytic gradient.
    h2 = 1e-5
    second = np.zeros(3)
    for s in noise._component_seeds(4):
        for i, e in enumerate(np.eye(3)):
            gp = noise.perlin3_grad(pts + h2 * e, 1.0, s)[1][:, i]
            gm = noise.perlin3_grad(pts - h2 * e, 1.0, s)[1][:, i]
            second[i] = max(second[i], np.abs((gp - gm) / (2 * h2)).max())
    bound = (1.0 / 8) ** 2 / 8 * second.sum()
    assert err[8].max() <= bound


def test_lattice_field_is_continuous_across_cell_faces():
    lat = noise.LatticeNoise(2.0, seed=1)
    x = 0.75  # a lattice plane: 0.75 * 2 * 8 = 12
    p = np.column_stack([np.full(300, x), RNG.uniform(0, 2, 300), RNG.uniform(0, 2, 300)])
    step = np.array([1e-10, 0.0, 0.0])
    assert np.abs(lat.field(p - step) - lat.field(p + step)).max() < 1e-8


def test_lattice_bad_inputs_name_the_field():
    with pytest.raises(InvalidInput, match="subdivisions"):
        noise.LatticeNoise(1.0, subdivisions=0)
    with pytest.raises(InvalidInput, match="frequency"):
        noise.LatticeNoise(float("nan"))
    with pytest.raises(InvalidInput, match="mode"):
        noise.LatticeNoise(1.0, mode="swirl")
