"""Cameras framed around a bounding sphere: the named views, and a look-at matrix.

Units are the scene's (metres); directions are world axes (z up, front = -y). A camera looks
down its local -Z axis with local +Y up (Blender's convention).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

#: Where each view's camera sits, as a direction from the target's centre, its up vector,
#: and whether it is orthographic.
VIEWS: dict[str, tuple[tuple[float, float, float], tuple[float, float, float], bool]] = {
    "front": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0), True),
    "side": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), True),
    "top": ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), True),
    "three_quarter": ((1.0, -1.0, 0.8), (0.0, 0.0, 1.0), False),
}
#: The perspective views' field of view (radians).
PERSPECTIVE_FOV = math.radians(40.0)


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """World matrix (4, 4) float64 of a camera at eye (3,) looking at target (3,): local Z
    points from target to eye, X = up x Z (or +Y x Z when up is parallel to the view), Y = Z x X."""
    z = np.asarray(eye, np.float64) - np.asarray(target, np.float64)
    z /= np.linalg.norm(z)
    x = np.cross(up, z)
    if np.linalg.norm(x) < 1e-9:
        x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, eye
    return m


def frame_view(view: str, centre: np.ndarray, radius: float) -> dict[str, Any]:
    """Camera placement for a view (a VIEWS key) so the bounding sphere (centre (3,), radius
    in m) fits with an 8 % margin: location, target, up, type (ORTHO / PERSP), ortho_scale
    (m) or fov_deg, clip_end (m)."""
    direction, up, ortho = VIEWS[view]
    d = np.array(direction, dtype=np.float64)
    d /= np.linalg.norm(d)
    margin = 1.08
    if ortho:
        dist = radius * 3.0
        scale: float | None = 2.0 * radius * margin
    else:
        dist = radius * margin / math.sin(PERSPECTIVE_FOV / 2)
        scale = None
    eye = centre + d * dist
    return {
        "view": view,
        "location": eye.tolist(),
        "target": centre.tolist(),
        "up": list(up),
        "type": "ORTHO" if ortho else "PERSP",
        "ortho_scale": scale,
        "fov_deg": None if ortho else math.degrees(PERSPECTIVE_FOV),
        "clip_end": dist + 2.5 * radius,
    }
