"""Rotation-minimizing frames along a polyline (parallel transport without Frenet flips).

Method: the double reflection of Wang, Juttler, Zheng & Liu, "Computation of Rotation Minimizing
Frames", ACM TOG 27(1), 2008 — fourth order, where the projection and rotation methods (the
catalogue's quaternion step) are second order. docs/facts.md measured that with only points
given the tangent estimate dominates the error, so tangents come from the derivative of an
interpolating quintic spline in chord-length parameter (periodic for closed curves), never from
one-sided end differences.
The technique, "Frame Propagation": server/catalogue/techniques/rotation-minimizing-frames.toml.

Vectorized: every step's double reflection is a rotation computed in closed form for all steps at
once, and the transport is one cumulative sum of angles, so there is no per-point Python loop.
Where the compiled kernels are built (recipes/native, src/frames.c) the same steps run there, one
pass per stage, in numpy's operation order: on this build the frames are the numpy path's to the
bit, and within 1e-12 wherever numpy's einsum or libm rounds otherwise
(tests/core/test_native_frames.py). The numpy code below is the fallback and the reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import aside, checks, native
from .errors import InvalidInput
from .quaternions import quat_rotate

_EPS = 1e-12


@dataclass
class Frames:
    """Orthonormal frames along a curve, all (n, 3) float64.

    tangents T, normals N and binormals B = T x N, so (T, N, B) is right-handed and
    N x B = T. Sections are placed in the (N, B) plane.
    """

    points: np.ndarray
    tangents: np.ndarray
    normals: np.ndarray
    binormals: np.ndarray

    def matrices(self) -> np.ndarray:
        """(n, 4, 4) world matrices with columns N, B, T, position (section x, y, forward z)."""
        n = len(self.points)
        m = np.zeros((n, 4, 4))
        m[:, :3, 0] = self.normals
        m[:, :3, 1] = self.binormals
        m[:, :3, 2] = self.tangents
        m[:, :3, 3] = self.points
        m[:, 3, 3] = 1.0
        return m


def _normalize(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, _EPS)


def chord_parameter(points: np.ndarray, closed: bool) -> np.ndarray:
    """Cumulative chord length, (n,) — or (n + 1,) for a closed curve (back to the start)."""
    pts = np.vstack([points, points[:1]]) if closed else points
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)])


def stencil_tangents(points: np.ndarray, closed: bool = False, width: int = 5) -> np.ndarray:
    """Unit tangents (n, 3): derivative of the local Lagrange interpolant in chord length.

    A centred stencil of `width` points (fourth order for 5; shifted inward at the ends of an
    open curve, still of the same order, unlike a one-sided two-point difference; wrapped
    around a closed curve). Short inputs use every point. Vectorized over points: the loop
    runs over the stencil's width only. Where the derivative vanishes (a cusp) the chord
    bisector is used.
    """
    fast = _native_tangents("bp_frames_stencil_tangents", points, closed, width)
    if fast is not None:
        return fast
    n = len(points)
    # Layout (w, n): every operation below is a contiguous pass over all points.
    if closed:
        w = min(width, n if n % 2 else n - 1)
        s = chord_parameter(points, closed=True)
        offs = np.arange(w)[:, None] - w // 2
        base = np.arange(n)[None, :] + offs
        idx = base % n
        # Parameter of each stencil point, unwrapped across the seam.
        x = s[idx] + s[-1] * np.floor_divide(base, n)
        xj = s[:n]
    else:
        w = min(width, n)
        s = chord_parameter(points, closed=False)
        start = np.clip(np.arange(n) - w // 2, 0, n - w)
        idx = start[None, :] + np.arange(w)[:, None]
        x = s[idx]
        xj = s
    # Derivative of the Lagrange basis L_k at the node x_c that is the point itself:
    #   L_k'(x_c) = prod_{m != k, c} (x_c - x_m) / prod_{m != k} (x_k - x_m)   (k != c)
    #   L_c'(x_c) = sum_{m != c} 1 / (x_c - x_m)
    diff = xj[None, :] - x  # (w, n), exactly zero in the point's own row c
    own = diff == 0.0
    safe = np.where(own, 1.0, diff)
    prod_all = np.prod(safe, axis=0)
    own_weight = np.sum(np.where(own, 0.0, 1.0 / safe), axis=0)
    weights = np.empty((w, n))
    for k in range(w):
        denom = np.ones(n)
        for m in range(w):
            if m != k:
                denom *= x[k] - x[m]
        weights[k] = np.where(own[k], own_weight, prod_all / safe[k] / denom)
    # Per coordinate: gather the stencil's values (w, n), weight them, sum over the stencil.
    coords = np.ascontiguousarray(points.T)
    d = np.empty((n, 3))
    for c in range(3):
        g = coords[c][idx]
        g *= weights
        d[:, c] = g.sum(axis=0)
    bad = np.linalg.norm(d, axis=1) < 1e-6
    if bad.any():
        d[bad] = _chord_tangents(points, closed)[bad]
    return _normalize(d)


def _native_tangents(
    kernel: str, points: np.ndarray, closed: bool, width: int | None = None
) -> np.ndarray | None:
    """Unit tangents (n, 3) by the compiled kernel (stencil or chord), or None: no library,
    or an input the kernel does not take (too few points, a stencil under one point)."""
    n = len(points)
    if n < (3 if closed else 2) or (width is not None and width < 1):
        return None
    args: list[object] = [native.P, native.I64, native.I64]
    if width is not None:
        args += [native.I64, native.I64]  # width, threads
    fn = native.function(kernel, native.I64 if width is not None else None, *args, native.P)
    if fn is None:
        return None
    pts = np.ascontiguousarray(points, dtype=np.float64)
    out = np.empty((n, 3))
    call = [native.ptr(pts, np.float64), n, int(closed)]
    if width is not None:
        call += [width, kernel_threads()]
    if fn(*call, native.ptr(out, np.float64)) not in (0, None):  # -1: out of memory
        return None
    return out


def kernel_threads() -> int:
    """Threads the frame kernels may split a long curve among: the cores this process may
    use, at most 4 (they take one below a few thousand points; any count gives the same
    bits)."""
    return max(1, min(4, aside.cores()))


def _chord_tangents(points: np.ndarray, closed: bool) -> np.ndarray:
    """Unit tangents as the bisector of the adjacent unit chords (robust at sharp kinks)."""
    fast = _native_tangents("bp_frames_chord_tangents", points, closed)
    if fast is not None:
        return fast
    if closed:
        fwd = _normalize(np.roll(points, -1, axis=0) - points)
        back = np.roll(fwd, 1, axis=0)
    else:
        seg = _normalize(np.diff(points, axis=0))
        fwd = np.vstack([seg, seg[-1:]])
        back = np.vstack([seg[:1], seg])
    t = fwd + back
    # A full reversal (fwd = -back) has no bisector: take the forward chord.
    rev = np.linalg.norm(t, axis=1) < 1e-9
    t[rev] = fwd[rev]
    return _normalize(t)


def _minimal_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unit quaternions (m, 4) of the shortest rotation taking unit a to unit b (m, 3)."""
    c = np.einsum("ij,ij->i", a, b)
    axis = np.cross(a, b)
    q = np.concatenate([(1.0 + c)[:, None], axis], axis=1)
    # Opposite vectors: any half turn about an axis perpendicular to a.
    opp = (1.0 + c) < 1e-12
    if opp.any():
        helper = np.where(np.abs(a[opp, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
        perp = _normalize(np.cross(a[opp], helper))
        q[opp] = np.concatenate([np.zeros((opp.sum(), 1)), perp], axis=1)
    return _normalize(q)


def _double_reflection_steps(points: np.ndarray, tangents: np.ndarray) -> np.ndarray:
    """Quaternion (m, 4) of step i: the rotation taking frame i to frame i + 1.

    Reflect across the plane normal to the chord v1, then across the plane normal to
    v2 = t[i+1] - t_L; the product of reflections across planes with unit normals a then b is
    the rotation with quaternion (a.b, a x b)... up to orientation, which is fixed here as
    q = (a.b, b x a) applied as q v q*.
    """
    v1 = points[1:] - points[:-1]
    a = _normalize(v1)
    t0, t1 = tangents[:-1], tangents[1:]
    t_l = t0 - 2.0 * np.einsum("ij,ij->i", a, t0)[:, None] * a
    v2 = t1 - t_l
    n2 = np.linalg.norm(v2, axis=1)
    b = v2 / np.maximum(n2, _EPS)[:, None]
    # H_b H_a: reflections across planes through the origin with normals a, b compose to a
    # rotation about a x b by twice their angle.
    q = np.concatenate([np.einsum("ij,ij->i", a, b)[:, None], np.cross(a, b)], axis=1)
    q = _normalize(q)
    # v2 = 0 means the tangent after reflection already matches: the step is the reflection
    # alone, which on the (t, r) pair equals the minimal rotation t0 -> t1.
    degenerate = n2 < 1e-9
    if degenerate.any():
        q[degenerate] = _minimal_rotation(t0[degenerate], t1[degenerate])
    return q


def _reference_normals(t: np.ndarray) -> np.ndarray:
    """A unit normal (m, 3) to each unit tangent, in closed form with no singular direction.

    Duff et al., "Building an Orthonormal Basis, Revisited", JCGT 6(1), 2017. It jumps where
    t_z changes sign, which is harmless: the transport below measures each step's angle
    against it, so only the per-point value matters, not its continuity.
    """
    sign = np.where(t[:, 2] >= 0.0, 1.0, -1.0)
    a = -1.0 / (sign + t[:, 2])
    b = t[:, 0] * t[:, 1] * a
    return np.stack([1.0 + sign * t[:, 0] ** 2 * a, sign * b, -sign * t[:, 0]], axis=1)


def _signed_angle(a: np.ndarray, b: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Signed angle (m,) radians from a to b about axis (all (m, 3), a and b normal to axis)."""
    return np.arctan2(np.einsum("ij,ij->i", np.cross(a, b), axis), np.einsum("ij,ij->i", a, b))


def _initial_normal(t0: np.ndarray) -> np.ndarray:
    """A unit normal to t0: world Z projected off t0, or world X when t0 is nearly vertical."""
    up = np.array([0.0, 0.0, 1.0]) if abs(t0[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    return _normalize(up - np.dot(up, t0) * t0)


def rotation_minimizing_frames(
    points: np.ndarray,
    closed: bool = False,
    tangents: np.ndarray | None = None,
    initial_normal: np.ndarray | None = None,
    tangent_mode: str = "spline",
    field: str = "spine",
) -> Frames:
    """Rotation-minimizing frames at every point of a polyline.

    points:         (n, 3) float, n >= 2 (n >= 3 when closed); consecutive points distinct.
    closed:         the curve returns to points[0]; the holonomy (the twist the transported
                    frame has gathered once around) is spread along the curve by arc length,
                    so the seam closes with no twist jump.
    tangents:       (n, 3) exact tangents when known; else estimated per tangent_mode.
    initial_normal: (3,) the first frame's normal (projected off the first tangent).
    tangent_mode:   "spline" (local sixth-order interpolant in chord length, accurate on
                    smooth curves) or
                    "chord" (bisector of adjacent chords, for polylines with sharp corners).
    field:          the caller's name for points, used in errors about them.
    Returns Frames with (n, 3) float64 arrays.
    """
    pts = checks.points(points, field, min_count=3 if closed else 2, max_abs=checks.MAX_COORDINATE)
    validate_spine(pts, closed, field)
    if tangents is None:
        if tangent_mode == "spline":
            tan = stencil_tangents(pts, closed)
        elif tangent_mode == "chord":
            tan = _chord_tangents(pts, closed)
        else:
            raise InvalidInput("tangent_mode", f"must be 'spline' or 'chord', got {tangent_mode!r}")
    else:
        tan = _normalize(checks.points(tangents, "tangents", min_count=len(pts)))
        if len(tan) != len(pts):
            raise InvalidInput("tangents", f"needs {len(pts)} tangents, got {len(tan)}")

    if not np.isfinite(tan).all():
        i = int(np.argmax(~np.isfinite(tan).all(axis=1)))
        raise InvalidInput(f"{field}[{i}]", "has no computable direction here")
    r0 = _initial_normal(tan[0]) if initial_normal is None else np.asarray(initial_normal, float)
    r0 = _normalize(r0 - np.dot(r0, tan[0]) * tan[0])
    if not np.isfinite(r0).all() or np.linalg.norm(r0) < 0.5:
        if initial_normal is None:  # our own choice of normal: the curve is at fault
            raise InvalidInput(f"{field}[0]", "has no computable direction at its start")
        raise InvalidInput("initial_normal", "must not be parallel to the first tangent")

    fast = _native_transport(pts, tan, closed, r0)
    if fast is not None:
        return Frames(points=pts, tangents=tan, normals=fast[0], binormals=fast[1])
    if closed:
        # Transport once around, through the closing chord back to point 0.
        loop_pts = np.vstack([pts, pts[:1]])
        loop_tan = np.vstack([tan, tan[:1]])
    else:
        loop_pts, loop_tan = pts, tan
    steps = _double_reflection_steps(loop_pts, loop_tan)
    # Write each frame's normal as its angle psi_i about t_i from a closed-form reference u_i.
    # Step i rotates by q_i, which carries t_i to t_(i+1); it carries u_i to a normal of
    # t_(i+1) at angle delta_i from u_(i+1), so psi_(i+1) = psi_i + delta_i and the whole
    # transport is one cumulative sum, with no sequential loop over points.
    ref = _reference_normals(loop_tan)
    carried = quat_rotate(steps, ref[:-1])
    carried -= np.einsum("ij,ij->i", carried, loop_tan[1:])[:, None] * loop_tan[1:]
    delta = _signed_angle(ref[1:], _normalize(carried), loop_tan[1:])
    psi0 = _signed_angle(ref[:1], r0[None, :], loop_tan[:1])
    psi = np.concatenate([psi0, psi0 + np.cumsum(delta)])

    if closed:
        # psi[-1] is r0 carried once around, back at point 0: its excess over psi[0] is the
        # holonomy. Undo it progressively by arc length (Wang et al. 2008, sec. 5).
        phi = np.angle(np.exp(1j * (psi[-1] - psi[0])))
        s = chord_parameter(pts, closed=True)
        psi = psi[:-1] - phi * s[:-1] / s[-1]
        ref = ref[:-1]
    normals = _rotate_about(ref, tan, psi)

    # Remove the round-off component along the tangent and renormalize.
    normals = _normalize(normals - np.einsum("ij,ij->i", normals, tan)[:, None] * tan)
    binormals = np.cross(tan, normals)
    return Frames(points=pts, tangents=tan, normals=normals, binormals=binormals)


def _native_transport(
    pts: np.ndarray, tan: np.ndarray, closed: bool, r0: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """(normals, binormals) by the compiled kernel (the transport below, from unit tangents
    and the first normal), or None without the library."""
    fn = native.function(
        "bp_frames_transport", native.I64, native.P, native.P, native.I64, native.I64,
        native.P, native.I64, native.P, native.P,
    )  # fmt: skip
    if fn is None:
        return None
    f64 = np.float64
    p = np.ascontiguousarray(pts, dtype=f64)
    t = np.ascontiguousarray(tan, dtype=f64)
    r = np.ascontiguousarray(r0, dtype=f64)
    normals, binormals = np.empty((len(p), 3)), np.empty((len(p), 3))
    status = fn(
        native.ptr(p, f64), native.ptr(t, f64), len(p), int(closed), native.ptr(r, f64),
        kernel_threads(), native.ptr(normals, f64), native.ptr(binormals, f64),
    )  # fmt: skip
    return None if status != 0 else (normals, binormals)


def _rotate_about(v: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues rotation of vectors v (n, 3) about unit axes (n, 3) by angles (n,) radians."""
    c = np.cos(angle)[:, None]
    s = np.sin(angle)[:, None]
    dot = np.einsum("ij,ij->i", axis, v)[:, None]
    return v * c + np.cross(axis, v) * s + axis * dot * (1.0 - c)


def validate_spine(pts: np.ndarray, closed: bool, field: str = "spine") -> None:
    """Refuse repeated consecutive points (they have no direction); field names the index."""
    fn = native.function("bp_frames_repeated_point", native.I64, native.P, native.I64, native.I64)
    if fn is not None and pts.ndim == 2 and pts.shape[1] == 3 and pts.dtype == np.float64:
        p = np.ascontiguousarray(pts)
        i = int(fn(native.ptr(p, np.float64), len(p), int(closed)))
        if i < 0:
            return
        if i < len(p):
            raise InvalidInput(
                f"{field}[{i}]", "repeats the previous point; consecutive points must differ"
            )
        raise InvalidInput(
            f"{field}[{len(pts) - 1}]",
            f"repeats {field}[0]; for closed=True give each point once (the loop closes itself)",
        )
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    extent = float((pts.max(axis=0) - pts.min(axis=0)).max()) if len(pts) else 0.0
    tol = 1e-9 * max(extent, 1e-9)
    bad = seg <= tol
    if bad.any():
        i = int(np.argmax(bad)) + 1
        raise InvalidInput(
            f"{field}[{i}]", "repeats the previous point; consecutive points must differ"
        )
    if closed and np.linalg.norm(pts[-1] - pts[0]) <= tol:
        raise InvalidInput(
            f"{field}[{len(pts) - 1}]",
            f"repeats {field}[0]; for closed=True give each point once (the loop closes itself)",
        )
