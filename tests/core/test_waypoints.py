"""State-machine growth (Sez. 11): run lengths, fillet radius against the chord relation,
G1 continuity for N > 1, sharp corners for N = 1, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipes import waypoints as wp
from recipes.errors import InvalidInput, LimitExceeded
from recipes.paths import turning_angles


def circle_through(p0, p1, p2):
    """Radius and centre of the circle through three 3D points (circumcircle)."""
    a, b = p1 - p0, p2 - p0
    n = np.cross(a, b)
    c = p0 + (np.dot(b, b) * np.cross(n, a) + np.dot(a, a) * np.cross(b, n)) / (2 * np.dot(n, n))
    return np.linalg.norm(p0 - c), c


def test_runs_cover_each_distance_exactly():
    f = wp.state_machine_path([(5.0, (1, 0, 0)), (8.0, (0, 0, 1))], step_length=0.3, fillet_steps=1)
    p = f.points
    # Run 1: 17 equal steps to (0, 0, 5); a sharp turn to +X and one step of 0.3; run 2:
    # 8 along +X; a sharp turn to +Z and one step.
    assert np.allclose(p[17], [0, 0, 5.0], atol=1e-12)
    assert np.allclose(p[18], [0.3, 0, 5.0], atol=1e-12)
    assert np.allclose(p[-2], [8.3, 0, 5.0], atol=1e-12)
    assert np.allclose(p[-1], [8.3, 0, 5.3], atol=1e-12)
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert seg.max() <= 0.3 + 1e-12
    assert seg.sum() == pytest.approx(5.0 + 0.3 + 8.0 + 0.3, rel=1e-12)


def test_fillet_points_lie_on_the_chord_circle_radius():
    d, N, a = 0.05, 12, math.radians(90)
    f = wp.state_machine_path([(1.0, (1, 0, 0))], step_length=d, fillet_steps=N, end_distance=1.0)
    p = f.points
    m = wp._run_count(1.0, d)
    fil = p[m : m + N + 1]  # end of the run, then N fillet points
    r_exact = d / (2 * math.sin(a / (2 * N)))
    for i in range(len(fil) - 2):
        r, _ = circle_through(fil[i], fil[i + 1], fil[i + 2])
        assert r == pytest.approx(r_exact, rel=1e-10)
    assert wp.bend_radius(d, N, a) == pytest.approx(r_exact, rel=1e-15)
    # The catalogue's d N / a is the small-angle limit: relative gap ~ (a/N)^2 / 24.
    approx = d * N / a
    assert abs(approx - r_exact) / r_exact == pytest.approx((a / N) ** 2 / 24, rel=0.01)


def test_rounded_turns_are_g1_with_max_turn_angle_over_n():
    N, a = 8, math.radians(120)
    target = (math.cos(a), 0.0, math.sin(a))  # 120 deg away from the start direction +X
    f = wp.state_machine_path(
        [(2.0, target)], direction=(1, 0, 0), step_length=0.1, fillet_steps=N, end_distance=2.0
    )
    turns = turning_angles(f.points)
    assert turns.max() == pytest.approx(a / N, abs=1e-9)
    assert np.isclose(turns, a / N, atol=1e-9).sum() == N  # N equal turns, no jump
    assert np.allclose(f.tangents[-1], target, atol=1e-15)


def test_one_fillet_step_is_a_sharp_corner():
    f = wp.state_machine_path(
        [(1.0, (0, 1, 0))], step_length=0.25, fillet_steps=1, end_distance=1.0
    )
    turns = turning_angles(f.points)
    assert turns.max() == pytest.approx(math.pi / 2, abs=1e-12)
    assert (turns > 1e-9).sum() == 1


def test_reversal_turns_by_a_half_circle():
    f = wp.state_machine_path(
        [(1.0, (0, 0, -1))], step_length=0.1, fillet_steps=10, end_distance=0.5
    )
    assert np.allclose(f.tangents[-1], [0, 0, -1])
    assert turning_angles(f.points).sum() == pytest.approx(math.pi, abs=1e-9)


def test_frames_are_orthonormal_and_tangents_match_segments():
    f = wp.state_machine_path(
        [(1, (1, 0, 0)), (1, (0, 1, 0)), (1, (0, 0, -1))], step_length=0.05, fillet_steps=6
    )
    seg = np.diff(f.points, axis=0)
    seg /= np.linalg.norm(seg, axis=1, keepdims=True)
    assert np.allclose(seg, f.tangents[1:], atol=1e-12)
    assert np.abs(np.einsum("ij,ij->i", f.tangents, f.normals)).max() < 1e-12


def test_fillet_steps_for_radius_reaches_the_radius():
    n = wp.fillet_steps_for_radius(0.03, 0.002, math.radians(90))
    assert wp.bend_radius(0.002, n, math.radians(90)) >= 0.03
    assert wp.bend_radius(0.002, n - 1, math.radians(90)) < 0.03


def test_bad_waypoints_name_the_field():
    with pytest.raises(InvalidInput, match="waypoints"):
        wp.state_machine_path([])
    with pytest.raises(InvalidInput, match=r"waypoints\[1\].distance"):
        wp.state_machine_path([(1, (1, 0, 0)), (-2, (0, 1, 0))])
    with pytest.raises(InvalidInput, match=r"waypoints\[0\].direction"):
        wp.state_machine_path([(1, (0, 0, 0))])
    with pytest.raises(InvalidInput, match=r"waypoints\[0\].fillet_steps"):
        wp.state_machine_path([{"distance": 1, "direction": (1, 0, 0), "fillet_steps": 0}])
    with pytest.raises(InvalidInput, match="fillet_steps"):
        wp.state_machine_path([(1, (1, 0, 0))], fillet_steps=0)
    with pytest.raises(InvalidInput, match="step_length"):
        wp.state_machine_path([(1, (1, 0, 0))], step_length=0.0)
    with pytest.raises(LimitExceeded):
        wp.state_machine_path([(1e6, (1, 0, 0))], step_length=1e-3)
