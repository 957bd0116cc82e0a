"""Differential growth of closed curves: :func:`grow_curve` (model, guarantees and the
no-crossing radius rule: the :mod:`recipes.growth` docstring; the shared forces and motion
rules: :mod:`recipes.growth_forces`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from . import checks
from .errors import InvalidInput
from .growth_forces import (
    _MAX_LIMIT_ROUNDS,
    _MAX_SPLIT_ROUNDS,
    Progress,
    _clamp,
    _common,
    _direction,
    _grow_rest_edges,
    _kernel_pairs,
    _limit_short,
    _Noise,
    _params,
    _repulsion_forces,
    _spring_forces,
    _weights,
)
from .intersect import plane_frame, polyline_self_intersections
from .sets import unique


@dataclass
class CurveGrowth:
    """A grown closed curve: points (m, d) float64 in the input's dimension d (2 or 3), in order
    along the curve; weights (m,); source_index (m,) int64, the input index of each point or -1
    for inserted points; stats (see :func:`grow_curve`)."""

    points: np.ndarray
    weights: np.ndarray
    source_index: np.ndarray
    stats: dict[str, Any]


def _split_curve(
    X: np.ndarray, extra: list[np.ndarray], s: float, room: int
) -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
    """Insert a midpoint in every edge longer than s (at most room); returns the new points,
    the carried per-point arrays (midpoints take the mean) and the midpoints' positions."""
    n = len(X)
    nxt = np.roll(np.arange(n), -1)
    ln = np.linalg.norm(X[nxt] - X, axis=1)
    sel = ln > s
    if not sel.any() or room <= 0:
        return X, extra, np.zeros(0, np.int64)
    idx = np.flatnonzero(sel)
    if len(idx) > room:
        keep = np.sort(idx[np.argsort(-ln[idx], kind="stable")[:room]])
        sel = np.zeros(n, bool)
        sel[keep] = True
        idx = keep
    shift = np.concatenate([[0], np.cumsum(sel)[:-1]])
    pos_old = np.arange(n) + shift
    pos_mid = pos_old[idx] + 1
    m = n + len(idx)

    def place(a: np.ndarray, mid: np.ndarray) -> np.ndarray:
        out = np.empty((m, *a.shape[1:]), a.dtype)
        out[pos_old] = a
        out[pos_mid] = mid
        return out

    Xn = place(X, 0.5 * (X[idx] + X[nxt[idx]]))
    extra = [place(x, 0.5 * (x[idx] + x[nxt[idx]])) for x in extra]
    return Xn, extra, pos_mid


def grow_curve(
    points: Any,
    *,
    iterations: int = 100,
    growth_rate: float = 0.02,
    rest_length: float | None = None,
    split_length: float | None = None,
    min_length: float | None = None,
    repulsion_radius: float | None = None,
    attraction: float = 0.5,
    repulsion: float = 0.5,
    noise: float = 0.0,
    noise_scale: float | None = None,
    direction: Any = None,
    direction_strength: float = 0.0,
    weights: Any = None,
    plane: Any = "auto",
    prevent_crossings: bool = True,
    time_step: float = 0.5,
    damping: float = 0.2,
    max_step: float | None = None,
    split: bool = True,
    rebuild_every: int = 1,
    max_vertices: int | None = None,
    seed: int = 0,
    progress: Progress | None = None,
) -> CurveGrowth:
    """Differential growth of a closed polyline (model, guarantees: :mod:`recipes.growth`).

    points: (m, 2) or (m, 3), m >= 3, the closed curve's vertices in order (last joins first).
    Lengths in the points' units; defaults as :func:`grow_surface` except repulsion_radius
    (default 2 * split_length; must be >= split_length). plane: "auto" (2D input, or 3D input
    projected on its least-squares plane and kept there), None (free 3D motion; no crossing
    test: curves in 3D generically do not meet) or a normal (3,) (plane through the centroid).
    With a plane and prevent_crossings, the input must be simple and every step keeps it
    simple (exact test). weights (m,) in [0, 1] (0 freezes a vertex).

    Returns CurveGrowth (points float64 in the input's dimension, weights, source_index,
    stats {iterations, stop_reason, vertices_initial, vertices, splits, over_split, min_edge,
    max_edge, length_initial, length, length_growth, limiter_freezes, crossing_guard,
    rest_length, split_length, min_length, repulsion_radius, max_step, planar}).
    """
    arr = np.asarray(points, dtype=np.float64) if not isinstance(points, np.ndarray) else points
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise InvalidInput("points", f"must be (m, 2) or (m, 3), got shape {np.shape(points)}")
    dim = arr.shape[1]
    P = checks.points(arr, "points", min_count=3, dims=dim)
    n0 = len(P)
    opts = _common(iterations, attraction, repulsion, noise, direction_strength, time_step,
                   damping, rebuild_every, max_vertices, seed, progress)  # fmt: skip
    checks.vertex_cap(n0, opts["max_vertices"], "points")
    if dim == 2:
        X = np.concatenate([P, np.zeros((n0, 1))], axis=1)
        origin, basis = np.zeros(3), np.eye(3)
        planar = True
    else:
        X = P.copy()
        if plane is None:
            planar = False
            origin, basis = np.zeros(3), np.eye(3)
        else:
            normal = None if (isinstance(plane, str) and plane == "auto") else plane
            if isinstance(plane, str) and plane != "auto":
                raise InvalidInput("plane", f"must be 'auto', None or a normal, got {plane!r}")
            origin, basis = plane_frame(P, normal)
            X = X - np.outer((X - origin) @ basis[2], basis[2])  # onto the plane
            planar = True
    nxt = np.roll(np.arange(n0), -1)
    L, s, lo, R, step = _params(
        lengths=np.linalg.norm(X[nxt] - X, axis=1),
        rest_length=rest_length, split_length=split_length, min_length=min_length,
        repulsion_radius=repulsion_radius, default_radius=2.0, max_step=max_step,
    )  # fmt: skip
    if s > R:
        raise InvalidInput(
            "repulsion_radius", f"must be >= split_length = {s:g} (no-crossing rule), got {R:g}"
        )
    g = checks.number(growth_rate, "growth_rate", 0, 1)
    w = _weights(weights, n0)
    rest = np.full(n0, L)  # rest[i]: edge from point i to the next
    dvec = _direction(direction)
    scale = (
        8.0 * L
        if noise_scale is None
        else checks.number(noise_scale, "noise_scale", 0, lo_open=True)
    )
    field = _Noise(opts["seed"], scale) if opts["noise"] > 0 else None
    guard = planar and prevent_crossings

    def flat(Y: np.ndarray) -> np.ndarray:
        return Y[:, :2] if dim == 2 else (Y - origin) @ basis[:2].T

    if guard:
        hits = polyline_self_intersections(flat(X), closed=True)
        if len(hits):
            i, j = hits[0]
            raise InvalidInput("points", f"the curve crosses itself (segments {i} and {j})")
    nrm = basis[2]
    src = np.arange(n0, dtype=np.float64)  # carried through splits; midpoints become -1
    vel = np.zeros_like(X)
    length0 = float(np.linalg.norm(X[nxt] - X, axis=1).sum())
    stats: dict[str, Any] = {"splits": 0, "limiter_freezes": 0, "crossing_guard": 0}
    n_it = opts["iterations"]
    reason = "completed"
    done = 0
    since = opts["rebuild_every"]
    topo_changed = True
    pairs = np.zeros((0, 2), np.int64)
    repel = None  # the repulsion, when the pair kernel summed it with the pairs
    # the pairs are kept only where a later iteration uses them (else only their repulsion)
    keep = opts["rebuild_every"] > 1
    for it in range(1, n_it + 1):
        n = len(X)
        noise_at = None if field is None else field.soon(X)  # beside the pair search
        idx = np.arange(n)
        E = np.stack([idx, np.roll(idx, -1)], axis=1)
        if opts["repulsion"] > 0 and (topo_changed or since >= opts["rebuild_every"]):
            reach = R + 2.0 * step * opts["rebuild_every"]
            fast, repel = _kernel_pairs(
                X, reach, 2, None, R, opts["repulsion"], _repulsion_forces, keep
            )
            pairs = (
                fast
                if fast is not None
                else cKDTree(X).query_pairs(reach, output_type="ndarray").astype(np.int64)
            )
            if fast is None and len(pairs):
                pairs = np.sort(pairs, axis=1)
                gap = pairs[:, 1] - pairs[:, 0]
                pairs = pairs[(gap != 1) & (gap != n - 1)]
            since = 0
        since += 1
        rest = _grow_rest_edges(rest, g, w, E, 1.25 * s)  # w[E[:, 0]] is w
        force = _spring_forces(X, E, rest, opts["attraction"])
        force += repel if repel is not None else _repulsion_forces(X, pairs, R, opts["repulsion"])
        repel = None
        if noise_at is not None:
            force += (opts["noise"] * L) * noise_at()
        if dvec is not None and opts["direction_strength"] != 0:
            force += (opts["direction_strength"] * L) * dvec
        vel = opts["damping"] * vel + opts["time_step"] * w[:, None] * force
        if planar:
            vel = vel - np.outer(vel @ nrm, nrm)
        vel = _clamp(vel, step)
        for _ in range(_MAX_LIMIT_ROUNDS):  # both rules only freeze: alternate to a fixed point
            vel, frozen = _limit_short(X, vel, E, lo)
            stats["limiter_freezes"] += frozen
            if not guard:
                break
            hits = polyline_self_intersections(flat(X + vel), closed=True)
            if len(hits) == 0:
                break
            seg = hits.ravel()
            ends = unique(np.concatenate([seg, (seg + 1) % n]))
            stats["crossing_guard"] += int(np.any(vel[ends] != 0, axis=1).sum())
            vel[ends] = 0.0
        else:  # pragma: no cover - only if the rounds run out
            vel[:] = 0.0
        X = X + vel
        if planar and dim == 2:
            X[:, 2] = 0.0
        topo_changed = False
        if split:
            for _ in range(_MAX_SPLIT_ROUNDS):
                room = opts["max_vertices"] - len(X)
                X, (vel, w, src, rest), mids = _split_curve(X, [vel, w, src, rest], s, room)
                if len(mids) == 0:
                    break
                src[mids] = -1.0
                rest[mids - 1] *= 0.5  # the split edge's first half (its start kept its index)
                rest[mids] = rest[mids - 1]
                stats["splits"] += len(mids)
                topo_changed = True
                if len(X) >= opts["max_vertices"]:
                    reason = "max_vertices"
                    break
        done = it
        if reason == "max_vertices":
            break
        if progress is not None and progress(it, n_it, len(X)) is False:
            reason = "cancelled"
            break
    n = len(X)
    nxt = np.roll(np.arange(n), -1)
    ln = np.linalg.norm(X[nxt] - X, axis=1)
    length = float(ln.sum())
    stats.update(
        iterations=done,
        stop_reason=reason,
        vertices_initial=n0,
        vertices=n,
        over_split=int((ln > s).sum()),
        min_edge=float(ln.min()),
        max_edge=float(ln.max()),
        length_initial=length0,
        length=length,
        length_growth=length / length0,
        rest_length=L,
        split_length=s,
        min_length=lo,
        repulsion_radius=R,
        max_step=step,
        planar=planar,
    )
    out = X[:, :2].copy() if dim == 2 else X
    return CurveGrowth(out, w, src.astype(np.int64), stats)
