"""Rotation-minimizing frames against analytic answers (Wang et al. 2008 double reflection)."""

from __future__ import annotations

import numpy as np
import pytest

from recipes.errors import InvalidInput
from recipes.frames import rotation_minimizing_frames


def helix(
    turns: float, per_turn: int, a: float = 1.0, b: float = 0.3
) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, turns * 2 * np.pi, int(turns * per_turn) + 1)
    return t, np.stack([a * np.cos(t), a * np.sin(t), b * t], axis=1)


def analytic_rmf_error_deg(
    t: np.ndarray, normals: np.ndarray, a: float = 1.0, b: float = 0.3
) -> float:
    """Max angle between our normals and the analytic RMF of a helix with the same start.

    For a helix the RMF turns against the Frenet frame at the rate -tau (Bishop 1975):
    psi(s) = psi(0) - tau s, with tau = b / (a^2 + b^2) and s = t sqrt(a^2 + b^2).
    """
    c = np.hypot(a, b)
    tangent = np.stack([-a * np.sin(t), a * np.cos(t), np.full_like(t, b)], axis=1) / c
    normal = np.stack([-np.cos(t), -np.sin(t), np.zeros_like(t)], axis=1)
    binormal = np.cross(tangent, normal)
    psi = np.arctan2((normals * binormal).sum(1), (normals * normal).sum(1))
    expected = psi[0] - b / (a * a + b * b) * t * c
    return float(np.degrees(np.abs(np.angle(np.exp(1j * (psi - expected))))).max())


def test_helix_64_per_turn_frames_within_1e3_degrees_of_analytic_rmf() -> None:
    t, pts = helix(10, 64)
    f = rotation_minimizing_frames(pts)
    assert analytic_rmf_error_deg(t, f.normals) < 1e-3


def test_error_shrinks_with_sampling_fourth_order() -> None:
    errs = [analytic_rmf_error_deg(*_frames_for(n)) for n in (32, 64, 128)]
    assert errs[0] > errs[1] > errs[2]
    assert errs[0] / errs[1] > 8  # at least third order observed (fourth expected)


def _frames_for(n: int) -> tuple[np.ndarray, np.ndarray]:
    t, pts = helix(10, n)
    return t, rotation_minimizing_frames(pts).normals


def test_frames_are_orthonormal_and_right_handed() -> None:
    _, pts = helix(3, 50)
    f = rotation_minimizing_frames(pts)
    for v in (f.tangents, f.normals, f.binormals):
        assert np.allclose(np.linalg.norm(v, axis=1), 1.0, atol=1e-12)
    assert np.abs((f.tangents * f.normals).sum(1)).max() < 1e-12
    assert np.allclose(np.cross(f.normals, f.binormals), f.tangents, atol=1e-12)


def test_closed_torus_knot_closes_without_twist_jump() -> None:
    u = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    r = 2 + np.cos(3 * u)
    pts = np.stack([r * np.cos(2 * u), r * np.sin(2 * u), -np.sin(3 * u)], axis=1)
    f = rotation_minimizing_frames(pts, closed=True)
    # Angle each normal turns about its tangent from one point to the next, seam included.
    nxt = np.roll(f.normals, -1, axis=0)
    proj = nxt - (nxt * f.tangents).sum(1)[:, None] * f.tangents
    proj /= np.linalg.norm(proj, axis=1)[:, None]
    step = np.degrees(
        np.arctan2((np.cross(f.normals, proj) * f.tangents).sum(1), (f.normals * proj).sum(1))
    )
    # The seam step (last -> first) looks like its neighbours: no jump.
    assert abs(step[-1] - step[-2]) < 0.05
    assert abs(step[-1] - step[0]) < 0.05
    assert np.abs(np.diff(step)).max() < 0.05


def test_straight_line_keeps_a_constant_normal() -> None:
    pts = np.stack([np.zeros(20), np.zeros(20), np.linspace(0, 5, 20)], axis=1)
    f = rotation_minimizing_frames(pts)
    assert np.allclose(f.normals, f.normals[0], atol=1e-12)


@pytest.mark.parametrize(
    "pts",
    [
        [[0, 0, 0], [1, 0, 0], [1, 1, 0]],  # single right-angle kink
        [[0, 0, 0], [1, 0, 0], [0, 1e-6, 0]],  # nearly reversed
        [
            [0, 0, 0],
            [1, 0, 0],
            [2, 0, 0],
            [3, 0, 0],
            [3, 0, 1],
            [3, 0, 2],
            [3, 0, 3],
        ],  # run, kink, run
        [[0, 0, 0], [0, 0, 1]],  # two points, vertical (world-Z fallback)
    ],
)
def test_kinks_and_reversals_give_finite_orthonormal_frames(pts: list) -> None:
    for mode in ("spline", "chord"):
        f = rotation_minimizing_frames(np.array(pts, float), tangent_mode=mode)
        assert np.isfinite(f.normals).all() and np.isfinite(f.tangents).all()
        assert np.allclose(np.linalg.norm(f.normals, axis=1), 1.0)
        assert np.abs((f.normals * f.tangents).sum(1)).max() < 1e-9


def test_no_flip_on_planar_s_curve() -> None:
    t = np.linspace(0, 1, 200)
    pts = np.stack([np.sin(2 * np.pi * t), t * 3, np.zeros_like(t)], axis=1)
    f = rotation_minimizing_frames(pts)
    # A planar curve's RMF normal stays perpendicular to the plane (here +-Z, one sign).
    assert np.abs(np.abs(f.normals[:, 2]) - 1).max() < 1e-9
    assert np.all(np.sign(f.normals[:, 2]) == np.sign(f.normals[0, 2]))


@pytest.mark.parametrize(
    ("pts", "closed", "field"),
    [
        ([[0, 0, 0]], False, "spine"),
        ([[0, 0, 0], [0, 0, 0]], False, "spine[1]"),
        ([[0, 0, 0], [1, float("nan"), 0]], False, "spine[1]"),
        ([[0, 0, 0], [1, 0, 0]], True, "spine"),
        ([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 0, 0]], True, "spine[3]"),
    ],
)
def test_bad_spines_are_refused_naming_the_field(pts: list, closed: bool, field: str) -> None:
    with pytest.raises(InvalidInput) as exc:
        rotation_minimizing_frames(np.array(pts, float), closed=closed)
    assert exc.value.field == field
