"""State-machine growth with procedural fillets (catalogue, Sez. 11).

The technique: server/catalogue/techniques/state-machine-growth.toml.

The machine has memory (distance travelled) and changes direction only at a threshold:
    STATE 1 (linear): advance along the current direction until `distance` is covered;
    STATE 2 (turn):   turn toward the waypoint's new direction, at once (fillet_steps = 1, a
                      sharp corner: pipes, ducts) or spread over N steps (a fillet: bamboo,
                      aorta, vertebra to vertebra), then reset the distance and go back to 1.
A waypoint list [(5, +X), (8, +Z), (12, +Y)] reads: go 5, turn to +X; go 8, turn to +Z; ...

Turn of total angle a over N steps of length d: each step first rotates the direction by
a / N about the axis L x target (the minimal rotation, `rotation_difference`), then advances
d — the catalogue's fillet_turn order. Consecutive fillet points are then N equal chords
turning by a / N, i.e. inscribed in a circle of radius exactly
    R = d / (2 sin(a / (2 N)))      (~ d N / a, the catalogue's "proportional to
                                     step_size * fillet_steps", for small a / N).
Fillet steps do not count toward the next waypoint's distance. (The catalogue multiplies the
world-space rotation on the local side, m @ q; here the rotation is applied in world space,
which is what its rotation_difference computes.)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import checks
from .errors import InvalidInput, LimitExceeded
from .frames import Frames
from .propagate import any_perpendicular, transport_frames

MAX_WAYPOINTS = 10_000
MAX_POINTS = 1_000_000
MAX_FILLET_STEPS = 10_000


def bend_radius(step_length: float, fillet_steps: int, angle: float) -> float:
    """Exact radius (units) of the circle through a fillet of `fillet_steps` steps of length
    `step_length` turning by `angle` radians in total: d / (2 sin(angle / (2 N))).
    inf for a zero angle."""
    d = checks.number(step_length, "step_length", 0.0, lo_open=True)
    n = checks.integer(fillet_steps, "fillet_steps", 1, MAX_FILLET_STEPS)
    a = checks.number(angle, "angle", 0.0, math.pi)
    if a == 0.0:
        return math.inf
    return d / (2.0 * math.sin(a / (2.0 * n)))


def fillet_steps_for_radius(radius: float, step_length: float, angle: float) -> int:
    """Smallest N whose fillet radius (bend_radius) is at least `radius` (units) for a turn
    of `angle` radians with steps of `step_length` (e.g. the aorta's ~30 mm, Sez. 11:
    server/catalogue/techniques/state-machine-growth.toml)."""
    r = checks.number(radius, "radius", 0.0, lo_open=True)
    d = checks.number(step_length, "step_length", 0.0, lo_open=True)
    a = checks.number(angle, "angle", 0.0, math.pi)
    if a == 0.0:
        return 1
    if d >= 2.0 * r:
        return 1  # R(1) = d / (2 sin(a / 2)) >= d / 2 >= r already
    # R(N) >= r  <=>  a / (2N) <= asin(d / (2r)).
    return max(1, math.ceil(a / (2.0 * math.asin(d / (2.0 * r))) - 1e-12))


def _parse_waypoint(w: Any, i: int, default_fillet: int) -> tuple[float, np.ndarray, int]:
    field = f"waypoints[{i}]"
    if isinstance(w, dict):
        if "distance" not in w or "direction" not in w:
            raise InvalidInput(field, "needs 'distance' and 'direction'")
        dist, direc, nf = w["distance"], w["direction"], w.get("fillet_steps", default_fillet)
    elif isinstance(w, (list, tuple)) and len(w) in (2, 3):
        dist, direc = w[0], w[1]
        nf = w[2] if len(w) == 3 else default_fillet
    else:
        raise InvalidInput(field, "must be (distance, direction) or a dict with those keys")
    dist = checks.number(dist, f"{field}.distance", 0.0)
    v = np.asarray(direc, dtype=np.float64) if not isinstance(direc, str) else None
    if v is None or v.shape != (3,) or not np.isfinite(v).all():
        raise InvalidInput(f"{field}.direction", "must be 3 finite numbers")
    nv = float(np.linalg.norm(v))
    if nv < 1e-12:
        raise InvalidInput(f"{field}.direction", "must be a non-zero vector")
    nf = checks.integer(nf, f"{field}.fillet_steps", 1, MAX_FILLET_STEPS)
    return dist, v / nv, nf


def _run_count(dist: float, step: float) -> int:
    return 0 if dist == 0.0 else max(1, math.ceil(dist / step - 1e-9))


def state_machine_path(
    waypoints: list[Any],
    start: Any = (0.0, 0.0, 0.0),
    direction: Any = (0.0, 0.0, 1.0),
    step_length: float = 0.1,
    fillet_steps: int = 8,
    end_distance: float = 0.0,
    initial_normal: Any = None,
    max_points: int = MAX_POINTS,
) -> Frames:
    """Path of the state machine through a waypoint list, with fillets, and its frames.

    waypoints:    non-empty list of (distance, direction) or (distance, direction,
                  fillet_steps) or dicts {"distance", "direction", "fillet_steps"?}:
                  travel `distance` (>= 0 units) along the current direction, then turn to
                  `direction` (non-zero 3-vector, normalized here).
    start:        (3,) start point; direction: (3,) initial direction.
    step_length:  > 0 units: the fillet step d; straight runs are split into
                  ceil(distance / d) equal steps (each <= d, the run's length exact).
    fillet_steps: N >= 1 default for every turn (1: sharp corner).
    end_distance: >= 0: distance travelled after the last turn.
    initial_normal: (3,) first frame's normal.
    Returns Frames (points (n, 3), tangents = the direction each point was reached with,
    normals by minimal rotation between consecutive directions: no twist).
    """
    if not isinstance(waypoints, (list, tuple)) or len(waypoints) == 0:
        raise InvalidInput("waypoints", "needs at least one waypoint")
    if len(waypoints) > MAX_WAYPOINTS:
        raise InvalidInput("waypoints", f"at most {MAX_WAYPOINTS}, got {len(waypoints)}")
    d = checks.number(step_length, "step_length", 0.0, lo_open=True)
    nf0 = checks.integer(fillet_steps, "fillet_steps", 1, MAX_FILLET_STEPS)
    tail = checks.number(end_distance, "end_distance", 0.0)
    p = np.asarray(start, dtype=np.float64)
    if p.shape != (3,) or not np.isfinite(p).all():
        raise InvalidInput("start", "must be 3 finite numbers")
    L = np.asarray(direction, dtype=np.float64)
    if L.shape != (3,) or not np.isfinite(L).all() or np.linalg.norm(L) < 1e-12:
        raise InvalidInput("direction", "must be a non-zero 3D vector")
    L = L / np.linalg.norm(L)
    wps = [_parse_waypoint(w, i, nf0) for i, w in enumerate(waypoints)]
    # Count before allocating anything.
    total = 1 + sum(_run_count(dist, d) + nf for dist, _, nf in wps) + _run_count(tail, d)
    if total > max_points:
        raise LimitExceeded("waypoints", f"would create {total:,} points, over {max_points:,}")

    pts = [p[None, :]]
    tans = [L[None, :]]
    for dist, target, nf in wps:  # the loop runs over waypoints; each run is whole-array
        m = _run_count(dist, d)
        if m:
            seg = p + (dist * np.arange(1, m + 1) / m)[:, None] * L
            pts.append(seg)
            tans.append(np.broadcast_to(L, (m, 3)))
            p = seg[-1]
        c = float(np.clip(np.dot(L, target), -1.0, 1.0))
        angle = math.acos(c)
        axis = np.cross(L, target)
        na = float(np.linalg.norm(axis))
        # Parallel (no turn) or opposite (a half turn about any perpendicular): no cross axis.
        axis = axis / na if na > 1e-12 else any_perpendicular(L[None, :])[0]
        # Directions after j / N of the turn (Rodrigues, all N at once), then the steps.
        phi = angle * np.arange(1, nf + 1) / nf
        dirs = (
            np.cos(phi)[:, None] * L
            + np.sin(phi)[:, None] * np.cross(axis, L)
            + (1.0 - np.cos(phi))[:, None] * np.dot(axis, L) * axis
        )
        dirs[-1] = target if angle > 0 else L  # land exactly on the target direction
        fil = p + d * np.cumsum(dirs, axis=0)
        pts.append(fil)
        tans.append(dirs)
        p = fil[-1]
        L = dirs[-1]
    m = _run_count(tail, d)
    if m:
        pts.append(p + (tail * np.arange(1, m + 1) / m)[:, None] * L)
        tans.append(np.broadcast_to(L, (m, 3)))
    return transport_frames(np.vstack(pts), np.vstack(tans), initial_normal)
