"""Path statistics: Menger curvature exact on circles, zero on lines, length and bbox against
brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipes import paths
from recipes.errors import InvalidInput


def test_circle_samples_have_curvature_one_over_radius_at_any_spacing():
    rng = np.random.default_rng(0)
    t = np.sort(rng.uniform(0, 2 * math.pi, 200))
    p = np.stack([2.5 * np.cos(t), 2.5 * np.sin(t), np.zeros_like(t)], axis=1)
    k = paths.menger_curvature(p)
    assert np.allclose(k, 1 / 2.5, rtol=1e-9)
    st = paths.path_stats(p)
    assert st["curvature_min"] == pytest.approx(0.4, rel=1e-9)
    assert st["curvature_max"] == pytest.approx(0.4, rel=1e-9)


def test_straight_line_has_zero_curvature_and_exact_length():
    p = np.outer(np.linspace(0, 1, 11), [3.0, 4.0, 0.0])
    st = paths.path_stats(p)
    assert st["curvature_max"] < 1e-12
    assert st["length"] == pytest.approx(5.0, rel=1e-14)
    assert st["points"] == 11
    assert st["max_turn_deg"] == pytest.approx(0.0, abs=1e-6)


def test_length_and_bbox_match_brute_force():
    rng = np.random.default_rng(1)
    p = rng.normal(size=(100, 3))
    st = paths.path_stats(p)
    brute = sum(math.dist(p[i], p[i + 1]) for i in range(99))
    assert st["length"] == pytest.approx(brute, rel=1e-12)
    assert st["bbox_min"] == p.min(axis=0).tolist()
    assert st["dimensions"] == pytest.approx(np.ptp(p, axis=0).tolist())


def test_closed_square_includes_the_closing_segment_and_corner_turns():
    sq = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    st = paths.path_stats(sq, closed=True)
    assert st["length"] == pytest.approx(4.0)
    assert st["max_turn_deg"] == pytest.approx(90.0)
    # Circle through three corners of a unit square: radius sqrt(2)/2.
    assert st["curvature_mean"] == pytest.approx(math.sqrt(2), rel=1e-12)


def test_helix_curvature_approaches_the_analytic_value():
    # r = 1, pitch c = 0.3 per radian: kappa = r / (r^2 + c^2).
    t = np.linspace(0, 20, 4001)
    p = np.stack([np.cos(t), np.sin(t), 0.3 * t], axis=1)
    k = paths.menger_curvature(p)
    assert np.allclose(k, 1 / (1 + 0.09), rtol=1e-5)


def test_bad_points_are_refused():
    with pytest.raises(InvalidInput, match="points"):
        paths.path_stats([[0, 0]])
