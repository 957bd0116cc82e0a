"""Vector-blending growth (Sez. 10): limits W = 0 and W = 1, the closed-form approach to a
constant direction, phototropism, repulsion, equality with a plain sequential loop, frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipes import noise
from recipes import tropism as tr
from recipes.errors import InvalidInput


def reference_loop(start, direction, steps, d, W, influences, seed=0):
    """The catalogue's vector_blend_step, written plainly with numpy per step."""
    p = np.array(start, float)
    L = np.array(direction, float)
    L /= np.linalg.norm(L)
    out = [p.copy()]
    for _ in range(steps):
        G = tr.influence_field(influences, p[None, :], seed)[0]
        s = (1 - W) * L + W * G
        n = np.linalg.norm(s)
        D = s / n if n > 1e-12 else L
        p = p + d * D
        L = D
        out.append(p.copy())
    return np.array(out)


def test_w_zero_is_a_straight_line_along_the_start_direction():
    f = tr.grow_tropism((1, 2, 3), (0, 3, 4), 500, 0.02, 0.0, [tr.Gravity()])
    expect = np.array([1, 2, 3]) + 0.02 * np.arange(501)[:, None] * np.array([0, 0.6, 0.8])
    assert np.abs(f.points - expect).max() < 1e-12


def test_w_one_toward_a_fixed_direction_turns_onto_it_in_one_step():
    f = tr.grow_tropism((0, 0, 0), (1, 0, 0), 20, 0.1, 1.0, [tr.Gravity((0, 0, -2))])
    assert np.allclose(f.tangents[1:], [0, 0, -1], atol=1e-15)


def test_constant_influence_angle_follows_the_blend_recurrence():
    # Angle theta to a constant G after each step: tan(theta') = (1-W) sin(theta) /
    # ((1-W) cos(theta) + W), derived from D = normalize((1-W) L + W G) in the L, G plane.
    W = 0.2
    f = tr.grow_tropism((0, 0, 0), (1, 0, 0), 60, 0.05, W, [tr.Gravity((0, 0, -1))])
    ang = tr.angle_to(f.tangents, np.tile([0, 0, -1.0], (61, 1)))
    theta = math.pi / 2
    expect = [theta]
    for _ in range(60):
        theta = math.atan2((1 - W) * math.sin(theta), (1 - W) * math.cos(theta) + W)
        expect.append(theta)
    assert np.allclose(ang, expect, atol=1e-12)
    assert ang[-1] < 1e-5 and np.all(np.diff(ang) < 0)


def test_phototropism_ends_closer_to_the_light():
    light = (0.5, 0.0, 2.0)
    f = tr.grow_tropism((0, 0, 0), (1, 0, 0), 200, 0.01, 0.1, [tr.Light(light)])
    d0 = np.linalg.norm(np.subtract(light, f.points[0]))
    d1 = np.linalg.norm(np.subtract(light, f.points[-1]))
    assert d1 < d0 - 1.5  # 2 units of growth, mostly toward the light
    # And it bends monotonically toward it: the angle to the light direction shrinks.
    to_light = np.subtract(light, f.points[:-1])
    ang = tr.angle_to(f.tangents[1:], to_light)
    assert ang[-1] < ang[0]


def test_repulsion_keeps_the_path_out_of_the_obstacle():
    obstacle = tr.Repulsion(center=(0, 0, 1.0), radius=0.3, falloff=0.3, weight=3.0)
    up = tr.Gravity((0, 0, 1))
    free = tr.grow_tropism((0.05, 0, 0), (0, 0, 1), 300, 0.01, 0.3, [up])
    bent = tr.grow_tropism((0.05, 0, 0), (0, 0, 1), 300, 0.01, 0.3, [up, obstacle])
    dist = lambda f: np.linalg.norm(f.points - [0, 0, 1.0], axis=1).min()  # noqa: E731
    assert dist(free) < 0.1
    assert dist(bent) > 0.3


def test_growth_equals_a_sequential_numpy_loop():
    infs = [
        tr.NoiseField(frequency=3.0, seed=42),
        tr.Gravity(weight=0.3),
        tr.Light((1, 1, 1), weight=0.5),
    ]
    f = tr.grow_tropism((0, 0, 0), (0, 0, 1), 300, 0.01, 0.3, infs)
    ref = reference_loop((0, 0, 0), (0, 0, 1), 300, 0.01, 0.3, infs)
    assert np.abs(f.points - ref).max() < 1e-9


def test_curl_noise_growth_equals_the_sequential_loop():
    infs = [{"type": "noise", "frequency": 2.0, "mode": "curl"}]
    f = tr.grow_tropism((0, 0, 0), (0, 0, 1), 100, 0.02, 0.25, infs, seed=3)
    ref = reference_loop((0, 0, 0), (0, 0, 1), 100, 0.02, 0.25, infs, seed=3)
    assert np.abs(f.points - ref).max() < 1e-9


def test_frames_are_orthonormal_and_carried_without_twist():
    f = tr.grow_tropism((0, 0, 0), (0, 0, 1), 5000, 0.01, 0.3, [tr.NoiseField(2.0)])
    for a, b in ((f.tangents, f.normals), (f.tangents, f.binormals), (f.normals, f.binormals)):
        assert np.abs(np.einsum("ij,ij->i", a, b)).max() < 1e-12
    assert np.allclose(np.linalg.norm(f.normals, axis=1), 1.0, atol=1e-12)
    # Minimal rotation: each normal is the previous one turned by the shortest arc from the
    # previous tangent to this one, so it has no component along the rotation axis' twist:
    # N(k+1) . T(k) = -(N(k) . T(k+1)) for the shortest arc (symmetric tilt).
    lhs = np.einsum("ij,ij->i", f.normals[1:], f.tangents[:-1])
    rhs = -np.einsum("ij,ij->i", f.normals[:-1], f.tangents[1:])
    assert np.abs(lhs - rhs).max() < 1e-12


def test_noise_growth_is_reproducible_for_a_seed():
    a = tr.grow_tropism((0, 0, 0), (0, 0, 1), 500, 0.01, 0.3, [tr.NoiseField(3.0)], seed=5)
    b = tr.grow_tropism((0, 0, 0), (0, 0, 1), 500, 0.01, 0.3, [tr.NoiseField(3.0)], seed=5)
    c = tr.grow_tropism((0, 0, 0), (0, 0, 1), 500, 0.01, 0.3, [tr.NoiseField(3.0)], seed=6)
    assert np.array_equal(a.points, b.points)
    assert np.abs(a.points - c.points).max() > 1e-3


def test_bad_inputs_name_the_field():
    g = [tr.Gravity()]
    with pytest.raises(InvalidInput, match="W"):
        tr.grow_tropism((0, 0, 0), (0, 0, 1), 10, 0.1, 1.5, g)
    with pytest.raises(InvalidInput, match="step_length"):
        tr.grow_tropism((0, 0, 0), (0, 0, 1), 10, 0.0, 0.5, g)
    with pytest.raises(InvalidInput, match="steps"):
        tr.grow_tropism((0, 0, 0), (0, 0, 1), -1, 0.1, 0.5, g)
    with pytest.raises(InvalidInput, match="direction"):
        tr.grow_tropism((0, 0, 0), (0, 0, 0), 10, 0.1, 0.5, g)
    with pytest.raises(InvalidInput, match=r"influences\[1\].type"):
        tr.grow_tropism((0, 0, 0), (0, 0, 1), 10, 0.1, 0.5, [g[0], {"type": "wind"}])
    with pytest.raises(InvalidInput, match=r"influences\[0\].falloff"):
        tr.grow_tropism((0, 0, 0), (0, 0, 1), 10, 0.1, 0.5, [tr.Repulsion((0, 0, 0), falloff=-1.0)])
    with pytest.raises(InvalidInput, match="W"):
        tr.grow_tropism((0, 0, 0), (0, 0, 1), 10, 0.1, float("nan"), g)


def test_exact_noise_growth_equals_the_sequential_loop_with_exact_noise():
    # subdivisions=0: the exact Perlin field at every step, as before the lattice.
    infs = [tr.NoiseField(frequency=3.0, seed=42, subdivisions=0), tr.Gravity(weight=0.2)]
    start = (0.05, 0.07, 0.11)
    f = tr.grow_tropism(start, (0, 0, 1), 300, 0.01, 0.3, infs)
    p = np.array(start, float)
    L = np.array([0.0, 0.0, 1.0])
    for k in range(300):
        g = noise.noise_vector(p[None, :], 3.0, 42)[0]
        G = g / np.linalg.norm(g) + 0.2 * np.array([0.0, 0.0, -1.0])
        G /= np.linalg.norm(G)
        D = 0.7 * L + 0.3 * G
        L = D / np.linalg.norm(D)
        p = p + 0.01 * L
        assert np.abs(f.points[k + 1] - p).max() < 1e-9


@pytest.mark.parametrize("start", [(0.05, 0.07, 0.11), (1.3, -0.4, 0.2)])
def test_lattice_noise_growth_has_the_statistics_of_exact_noise_growth(start):
    # The walk is chaotic (module docstring) and the normalized field is ill-conditioned
    # where the noise vector is small, so single trajectories of the interpolated field
    # (a few percent off the exact one) part ways; what must agree is how the path bends.
    turns = []
    for k in (0, 8):
        infs = [tr.NoiseField(3.0, 42, subdivisions=k)]
        f = tr.grow_tropism(start, (0, 0, 1), 20000, 0.01, 0.25, infs)
        ang = tr.angle_to(f.tangents[1:], f.tangents[:-1])
        turns.append((ang.mean(), np.percentile(ang, 95)))
    (m0, p0), (m8, p8) = turns
    assert abs(m8 / m0 - 1) < 0.05 and abs(p8 / p0 - 1) < 0.05


def test_bad_noise_subdivisions_name_the_field():
    with pytest.raises(InvalidInput, match=r"influences\[0\].subdivisions"):
        tr.grow_tropism((0, 0, 0), (0, 0, 1), 10, 0.1, 0.5, [tr.NoiseField(subdivisions=-1)])
