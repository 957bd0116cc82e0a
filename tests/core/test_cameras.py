"""recipes.cameras: a look-at matrix is a rigid frame looking at its target; views fit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipes.cameras import PERSPECTIVE_FOV, VIEWS, frame_view, look_at


@pytest.mark.parametrize("view", sorted(VIEWS))
def test_each_view_looks_at_the_centre_and_fits_the_sphere(view):
    centre, radius = np.array([1.0, 2.0, 3.0]), 0.5
    p = frame_view(view, centre, radius)
    eye = np.array(p["location"])
    m = look_at(eye, centre, np.array(p["up"]))
    R = m[:3, :3]
    assert np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
    assert np.allclose(m[:3, 3], eye)
    # Cameras look down local -Z: -Z points from the eye to the centre.
    to_centre = (centre - eye) / np.linalg.norm(centre - eye)
    assert np.allclose(-R[:, 2], to_centre)
    dist = np.linalg.norm(centre - eye)
    assert p["clip_end"] == pytest.approx(dist + 2.5 * radius)
    if p["type"] == "ORTHO":
        assert p["ortho_scale"] == pytest.approx(2 * radius * 1.08) and p["fov_deg"] is None
    else:
        # The sphere's silhouette half-angle asin(r / d) fits in half the field of view.
        assert math.asin(radius / dist) < PERSPECTIVE_FOV / 2
        assert p["fov_deg"] == pytest.approx(40.0)


def test_up_parallel_to_the_view_falls_back_to_y():
    m = look_at(np.array([0.0, 0, 5]), np.zeros(3), np.array([0.0, 0, 1]))
    assert np.allclose(m[:3, 2], [0, 0, 1]) and np.allclose(m[:3, 0], [1, 0, 0])
    assert np.allclose(m[:3, 1], [0, 1, 0])


def test_the_front_view_is_up_right():
    m = look_at(np.array([0.0, -3, 0]), np.zeros(3), np.array([0.0, 0, 1]))
    assert np.allclose(m[:3, 1], [0, 0, 1])  # image up is world +Z
    assert np.allclose(m[:3, 0], [1, 0, 0])  # image right is world +X
