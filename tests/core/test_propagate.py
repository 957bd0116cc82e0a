"""Matrix propagation M(n+1) = M(n) T(d) Rx(a) Ry(b): screw-motion closed form (Chasles),
straight lines, orthonormality over long chains, tables against a sequential 4x4 loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipes import propagate as pr
from recipes.errors import InvalidInput


def rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def ry(b):
    c, s = math.cos(b), math.sin(b)
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1.0]])


def tz(d):
    m = np.eye(4)
    m[2, 3] = d
    return m


def sequential(steps, d, a, b, start=None):
    m = np.eye(4) if start is None else np.array(start, float)
    out = [m]
    for i in range(steps):
        m = m @ tz(d[i]) @ rx(a[i]) @ ry(b[i])
        out.append(m)
    return np.array(out)


def test_constant_angles_trace_the_screw_motion_helix():
    a, b, d, n = 0.13, -0.07, 0.05, 400
    pos, _mats = pr.propagate(n, d, a, b)
    # Independent screw decomposition of the per-step transform (Chasles): axis from the
    # rotation's eigenvector, angle from its trace, slide along the axis, radius from the
    # perpendicular translation.
    A = tz(d) @ rx(a) @ ry(b)
    R, t = A[:3, :3], A[:3, 3]
    w, v = np.linalg.eig(R)
    u = np.real(v[:, np.argmin(np.abs(w - 1))])
    u /= np.linalg.norm(u)
    theta = math.acos((np.trace(R) - 1) / 2)
    h = float(t @ u)
    radius = np.linalg.norm(t - h * u) / (2 * math.sin(theta / 2))
    # Axis point: least squares for (I - R) c = t - h u with c normal to u.
    M = np.vstack([np.eye(3) - R, u[None, :]])
    c = np.linalg.lstsq(M, np.concatenate([t - h * u, [0.0]]), rcond=None)[0]
    rel = pos - c
    along = rel @ u
    perp = rel - along[:, None] * u
    assert np.allclose(np.linalg.norm(perp, axis=1), radius, atol=1e-10)
    assert np.allclose(np.diff(along), h, atol=1e-12)
    # Each step turns by theta about the axis.
    cosang = np.einsum("ij,ij->i", perp[:-1], perp[1:]) / radius**2
    assert np.allclose(cosang, math.cos(theta), atol=1e-9)
    # And the library's prediction agrees with this independent one.
    pred = pr.constant_step_helix(a, b, d)
    if np.dot(pred["axis"], u) < 0:
        u, h = -u, -h
    assert np.allclose(pred["axis"], u, atol=1e-12)
    assert pred["radius"] == pytest.approx(radius, rel=1e-12)
    assert pred["rise_per_step"] == pytest.approx(h, rel=1e-12)
    assert pred["angle_per_step"] == pytest.approx(theta, rel=1e-12)
    assert pred["pitch"] == pytest.approx(abs(h) * 2 * math.pi / theta, rel=1e-12)


def test_zero_angles_give_a_straight_line_of_exact_length():
    pos, _mats = pr.propagate(1000, 0.037, 0.0, 0.0)
    assert np.abs(pos[:, :2]).max() == 0.0
    assert np.allclose(pos[:, 2], 0.037 * np.arange(1001), rtol=1e-14, atol=1e-15)
    assert np.linalg.norm(np.diff(pos, axis=0), axis=1).sum() == pytest.approx(37.0, rel=1e-13)


def test_ten_thousand_steps_keep_frames_orthonormal():
    _, mats = pr.propagate(10_000, 0.01, 0.3, 0.2)
    R = mats[:, :3, :3]
    err = np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)).max()
    assert err < 1e-9
    assert np.allclose(np.linalg.det(R), 1.0, atol=1e-12)


def test_angle_tables_match_a_sequential_4x4_loop():
    rng = np.random.default_rng(0)
    n = 300
    a, b = rng.normal(0, 0.2, n), rng.normal(0, 0.2, n)
    d = rng.uniform(0.01, 0.1, n)
    start = np.eye(4)
    start[:3, :3] = rx(0.4)[:3, :3] @ ry(-1.1)[:3, :3]
    start[:3, 3] = [1, 2, 3]
    pos, mats = pr.propagate(n, d, a, b, start=start)
    ref = sequential(n, d, a, b, start)
    assert np.abs(mats - ref).max() < 1e-12
    assert np.allclose(pos, ref[:, :3, 3], atol=1e-12)


def test_noise_angles_are_smooth_and_seeded():
    a = pr.noise_angles(2000, 0.2, 0.05, seed=4)
    assert np.array_equal(a, pr.noise_angles(2000, 0.2, 0.05, seed=4))
    assert np.abs(a).max() <= 0.2 * 1.01
    assert np.abs(np.diff(a)).max() < 0.2 * 0.05 * 3  # slope bounded: no zig-zag
    pos, _ = pr.propagate(2000, 0.01, a, pr.noise_angles(2000, 0.2, 0.05, seed=5))
    assert np.isfinite(pos).all()


def test_reorthonormalize_returns_the_nearest_rotation():
    rng = np.random.default_rng(1)
    m = np.tile(np.eye(4), (50, 1, 1))
    m[:, :3, :3] += rng.normal(0, 1e-3, (50, 3, 3))
    out = pr.reorthonormalize(m)
    R = out[:, :3, :3]
    assert np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)).max() < 1e-14
    assert np.abs(R - np.eye(3)).max() < 5e-3


def test_transport_frames_follow_the_tangents_without_twist():
    # A planar circle: the rotation-minimizing normal stays the plane normal.
    s = np.linspace(0, 2 * math.pi, 200)
    pts = np.stack([np.cos(s), np.sin(s), np.zeros_like(s)], 1)
    tan = np.stack([-np.sin(s), np.cos(s), np.zeros_like(s)], 1)
    f = pr.transport_frames(pts, tan, initial_normal=[0, 0, 1])
    assert np.allclose(f.normals, [0, 0, 1], atol=1e-12)
    assert np.allclose(np.cross(f.tangents, f.normals), f.binormals)


def test_bad_inputs_name_the_field():
    with pytest.raises(InvalidInput, match="steps"):
        pr.propagate(0, 0.1)
    with pytest.raises(InvalidInput, match="steps"):
        pr.propagate(pr.MAX_STEPS + 1, 0.1)
    with pytest.raises(InvalidInput, match="step_length"):
        pr.propagate(10, 0.0)
    with pytest.raises(InvalidInput, match=r"alpha\[3\]"):
        pr.propagate(5, 0.1, [0, 0, 0, np.nan, 0])
    with pytest.raises(InvalidInput, match="beta"):
        pr.propagate(5, 0.1, 0.0, [0.1, 0.2])
    with pytest.raises(InvalidInput, match="start"):
        pr.propagate(5, 0.1, start=np.diag([2.0, 1, 1, 1]))
