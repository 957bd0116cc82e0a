"""recipes.grown_paths: the start frame is rigid, turns match the angles, summaries measure."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipes.errors import InvalidInput
from recipes.frames import Frames
from recipes.grown_paths import frames_summary, start_matrix, waypoint_turns
from recipes.waypoints import bend_radius


def test_start_matrix_is_rigid_with_z_along_the_direction():
    m = start_matrix(np.array([1.0, 2, 3]), np.array([0.0, 0, 2]), (1.0, 0, 1.0))
    assert np.allclose(m[:3, 2], [0, 0, 1]) and np.allclose(m[:3, 0], [1, 0, 0])
    assert np.allclose(m[:3, 1], [0, 1, 0]) and np.allclose(m[:3, 3], [1, 2, 3])
    free = start_matrix(np.zeros(3), np.array([1.0, 1, 0]), None)
    R = free[:3, :3]
    assert np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
    with pytest.raises(InvalidInput) as exc:
        start_matrix(np.zeros(3), np.array([0.0, 0, 1]), (0.0, 0, -3))
    assert exc.value.field == "initial_normal"


def test_waypoint_turns_replay_the_angles():
    turns = waypoint_turns(
        np.array([0.0, 0, 1]),
        [{"direction": [1, 0, 0]}, {"direction": [1, 0, 0], "fillet_steps": 4},
         {"direction": [-1, 0, 0]}],
        0.01, 10,
    )  # fmt: skip
    assert [round(t["angle_deg"], 9) for t in turns] == [90.0, 0.0, 180.0]
    assert [t["fillet_steps"] for t in turns] == [10, 4, 10]
    assert turns[0]["bend_radius"] == pytest.approx(bend_radius(0.01, 10, math.pi / 2))
    assert turns[0]["bend_radius_approx"] == pytest.approx(0.01 * 10 / (math.pi / 2))
    assert turns[1]["bend_radius"] is None and turns[1]["bend_radius_approx"] is None


def test_frames_summary_of_an_exact_and_a_skewed_chain():
    n = 5
    pts = np.c_[np.zeros(n), np.zeros(n), np.arange(n, dtype=float)]
    t = np.tile([0.0, 0, 1], (n, 1))
    nrm = np.tile([1.0, 0, 0], (n, 1))
    b = np.tile([0.0, 1, 0], (n, 1))
    s = frames_summary(Frames(points=pts, tangents=t, normals=nrm, binormals=b))
    assert s["count"] == 5 and s["max_orthonormality_error"] == 0.0
    assert s["first"]["position"] == [0, 0, 0] and s["last"]["position"] == [0, 0, 4]
    nrm2 = nrm.copy()
    nrm2[2] = [1.0, 0, 0.1]
    s2 = frames_summary(Frames(points=pts, tangents=t, normals=nrm2, binormals=b))
    assert s2["max_orthonormality_error"] == pytest.approx(0.1)
