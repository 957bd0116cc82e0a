"""What grow_path needs around the growers: the start frame, the turns a waypoint path made,
and a frame chain summarized (lengths in metres, angles in degrees where named _deg)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import InvalidInput
from .frames import Frames
from .propagate import any_perpendicular
from .waypoints import bend_radius


def start_matrix(start: np.ndarray, direction: np.ndarray, normal: Any) -> np.ndarray:
    """Rigid 4x4 at start (3,) with columns X = normal projected off direction (or any
    perpendicular when None), Y = Z x X, Z = direction (3,, non-zero), normalized.
    InvalidInput (initial_normal) when normal is parallel to direction."""
    z = direction / np.linalg.norm(direction)
    if normal is None:
        x = any_perpendicular(z[None, :])[0]
    else:
        x = np.asarray(normal, dtype=np.float64)
        x = x - float(np.dot(x, z)) * z
        if float(np.linalg.norm(x)) < 1e-9:
            raise InvalidInput("initial_normal", "must not be parallel to direction")
    x = x / np.linalg.norm(x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, np.cross(z, x), z, start
    return m


def waypoint_turns(
    direction: np.ndarray, waypoints: list[dict[str, Any]], step_length: float, fillet_steps: int
) -> list[dict[str, Any]]:
    """Each turn of a waypoint path, replayed from the directions (non-zero (3,)): from the
    start direction to each waypoint's "direction" in order, its angle_deg, fillet_steps (the
    waypoint's own or the default), bend_radius (m, recipes.waypoints.bend_radius) and
    bend_radius_approx (step_length x steps / angle); None for a zero turn."""
    turns = []
    current = direction / np.linalg.norm(direction)
    for w in waypoints:
        target = np.asarray(w["direction"], dtype=np.float64)
        target = target / np.linalg.norm(target)
        nf = int(w.get("fillet_steps", fillet_steps))
        ang = math.acos(max(-1.0, min(1.0, float(np.dot(current, target)))))
        turns.append(
            {
                "angle_deg": math.degrees(ang),
                "fillet_steps": nf,
                "bend_radius": bend_radius(step_length, nf, ang) if ang > 0 else None,
                "bend_radius_approx": step_length * nf / ang if ang > 0 else None,
            }
        )
        current = target
    return turns


def frames_summary(frames: Frames) -> dict[str, Any]:
    """What an agent needs of a frame chain: count, its first and last frames (position,
    tangent, normal, binormal) and max_orthonormality_error (largest |dot| between two axes
    or |length - 1| of the tangent or normal)."""
    t, n, b = frames.tangents, frames.normals, frames.binormals
    err = max(
        float(np.abs(np.einsum("ij,ij->i", t, n)).max()),
        float(np.abs(np.einsum("ij,ij->i", t, b)).max()),
        float(np.abs(np.einsum("ij,ij->i", n, b)).max()),
        float(np.abs(np.linalg.norm(t, axis=1) - 1.0).max()),
        float(np.abs(np.linalg.norm(n, axis=1) - 1.0).max()),
    )

    def frame(i: int) -> dict[str, list[float]]:
        return {
            "position": frames.points[i].tolist(),
            "tangent": t[i].tolist(),
            "normal": n[i].tolist(),
            "binormal": b[i].tolist(),
        }

    return {
        "count": len(frames.points),
        "first": frame(0),
        "last": frame(-1),
        "max_orthonormality_error": err,
    }
