"""Matrix propagation M(n+1) = M(n) . T(d) . R(alpha, beta) (catalogue, Sez. 7).

The technique: server/catalogue/techniques/matrix-propagation.toml.

Every element of a chain (vertex, bone, vertebra, branch) is derived from the previous one in
the previous one's local coordinates: advance d along local Z, then rotate by Rx(alpha) Ry(beta).
The catalogue runs this as a Python loop of 4x4 products and re-orthonormalizes every 10-20
steps to stop the drift that n sequential products accumulate.

Here the per-step transforms are known in advance (constant angles, tables, or noise drawn
along the step index), so the chain is an inclusive prefix product: a Hillis-Steele scan over
rigid transforms stored as (unit quaternion, translation), log2(n) batched compositions with
no per-step Python loop. Each output frame is the product of only ceil(log2 n) compositions
(not n), and the quaternions are renormalized after every level of the scan — that is the
re-orthonormalization, done at every level rather than every k steps, and a unit quaternion's
matrix is orthonormal to round-off by construction.

The rotation helpers here (quaternions, minimal rotations, rotation-minimizing transport of a
frame along given tangents) are shared by tropism, waypoints, helix and vertebrae. The same
product along a tree instead of a chain (`compose_tree_prefix`) is the L-system turtle's
(recipes/turtle.py); `scaled_steps` and `constant_step_spiral` are growth by a constant ratio
per step, the catalogue's nautilus.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from . import checks, native, noise
from .errors import InvalidInput
from .frames import Frames
from .quaternions import quat_multiply, quat_rotate

#: Largest chain one call may build (the (n, 4, 4) float64 output alone is 128 MB at 1e6).
MAX_STEPS = 1_000_000

_EPS = 1e-12


# --- quaternions (w, x, y, z), unit, acting as q v q* ------------------------------------------


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4)."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    m = np.empty((*q.shape[:-1], 3, 3))
    m[..., 0, 0] = 1 - 2 * (y * y + z * z)
    m[..., 0, 1] = 2 * (x * y - w * z)
    m[..., 0, 2] = 2 * (x * z + w * y)
    m[..., 1, 0] = 2 * (x * y + w * z)
    m[..., 1, 1] = 1 - 2 * (x * x + z * z)
    m[..., 1, 2] = 2 * (y * z - w * x)
    m[..., 2, 0] = 2 * (x * z - w * y)
    m[..., 2, 1] = 2 * (y * z + w * x)
    m[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return m


def matrix_to_quat(m: np.ndarray) -> np.ndarray:
    """Unit quaternion (4,) of a 3x3 rotation matrix (Shepperd's method: no small divisor)."""
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    diag = (tr, m[0, 0], m[1, 1], m[2, 2])
    k = int(np.argmax(diag))
    if k == 0:
        s = math.sqrt(1.0 + tr) * 2.0
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif k == 1:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2.0
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif k == 2:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2.0
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2.0
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    arr = np.array(q)
    return arr / np.linalg.norm(arr)


def axis_angle_quat(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) rotating by angle (...,) radians about unit axis (..., 3)."""
    half = 0.5 * np.asarray(angle, dtype=np.float64)
    return np.concatenate([np.cos(half)[..., None], np.sin(half)[..., None] * axis], axis=-1)


def _normalize(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, _EPS)


def any_perpendicular(t: np.ndarray) -> np.ndarray:
    """A unit vector (m, 3) normal to each unit vector t (m, 3), in closed form.

    Duff et al., "Building an Orthonormal Basis, Revisited", JCGT 6(1), 2017: no singular
    direction (it only jumps where t_z changes sign, which callers tolerate).
    """
    t = np.atleast_2d(t)
    sign = np.where(t[:, 2] >= 0.0, 1.0, -1.0)
    a = -1.0 / (sign + t[:, 2])
    b = t[:, 0] * t[:, 1] * a
    return np.stack([1.0 + sign * t[:, 0] ** 2 * a, sign * b, -sign * t[:, 0]], axis=1)


def minimal_rotation_quat(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unit quaternions (m, 4) of the shortest rotation taking unit a to unit b (m, 3).

    Blender's `Vector.rotation_difference`, vectorized: q = normalize(1 + a.b, a x b). Opposite
    vectors have no unique shortest arc: a half turn about a closed-form perpendicular of a.
    """
    a = np.atleast_2d(a)
    b = np.atleast_2d(b)
    c = np.einsum("ij,ij->i", a, b)
    q = np.concatenate([(1.0 + c)[:, None], np.cross(a, b)], axis=1)
    opp = (1.0 + c) < 1e-12
    if opp.any():
        q[opp] = np.concatenate([np.zeros((int(opp.sum()), 1)), any_perpendicular(a[opp])], 1)
    return _normalize(q)


def minimal_rotation_matrices(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation matrices (m, 3, 3) of the shortest arc from unit a to unit b (m, 3)."""
    return quat_to_matrix(minimal_rotation_quat(a, b))


# --- prefix product of rigid transforms --------------------------------------------------------


def compose_prefix(q: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inclusive prefix products X_0 X_1 ... X_k of rigid transforms X_i = (q_i, t_i).

    X maps x -> R(q) x + t; (qa, ta)(qb, tb) = (qa qb, ta + R(qa) tb), the earlier transform on
    the left as in M(n+1) = M(n) A(n). Hillis-Steele scan: log2(n) whole-array levels; the
    quaternions are renormalized after each level so round-off cannot leave the rotation group.
    q (n, 4) unit, t (n, 3); returns new arrays of the same shapes.
    """
    q = q.copy()
    t = t.copy()
    n = len(q)
    s = 1
    while s < n:
        qa, ta = q[:-s], t[:-s]
        qb, tb = q[s:], t[s:]
        t_new = ta + quat_rotate(qa, tb)
        q_new = _normalize(quat_multiply(qa, qb))
        q[s:] = q_new
        t[s:] = t_new
        s *= 2
    return q, t


def compose_tree_prefix(
    q: np.ndarray,
    t: np.ndarray,
    parent: np.ndarray,
    progress: Callable[[], object] | None = None,
    block: int = 64,
    marks: tuple[np.ndarray, ...] = (),
) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """compose_prefix over a tree: for each element i, the product X_r ... X_p X_i of the
    transforms on the path from its root r down to i, parent (n,) int (-1 for roots; any
    forest whose parents come before their children).

    The branching turtle's chain (recipes/turtle.py): a bracket returns to the frame it
    pushed, so "the previous element" is a parent link rather than i - 1. Work-efficient in
    three passes, with no per-element Python loop:
    1. blocks of `block` consecutive elements, all blocks at once: element k of every block
       composes with element k - 1 when that is its parent (block - 1 whole-array steps,
       each over n / block elements): each element then holds the product from the start
       of its run in the block, and points at that run's parent;
    2. pointer jumping (Wyllie) over the elements pointed at — about n / block plus one per
       bracket — ceil(log2 depth) rounds, each composing with the jump target's product and
       doubling the jump;
    3. every other element composes once with the product its pointer now holds.
    Quaternions are renormalized at every composition. Components are held as separate
    contiguous arrays and the products written out (several times faster than (n, 4)
    arrays with np.cross). progress() is called between rounds (it may raise to cancel).
    marks: boolean (n,) arrays; for each, the nearest marked element on the path from the
    root to i (i itself included), or -1, is carried through the same passes.
    q (n, 4) unit, t (n, 3); returns new arrays (Q, T, [nearest index (n,) per mark])."""
    n = len(q)
    b = max(2, int(block))
    m = -(-n // b) * b
    comp = np.zeros((7, m))
    comp[0] = 1.0
    comp[:4, :n] = np.asarray(q, dtype=np.float64).T
    comp[4:, :n] = np.asarray(t, dtype=np.float64).T
    w, x, y, z, tx, ty, tz = comp
    par = np.full(m, -1, np.int64)
    par[:n] = parent
    jump = par.copy()
    near = []
    for mk in marks:
        nr = np.full(m, -1, np.int64)
        nr[:n] = np.where(mk, np.arange(n), -1)
        near.append(nr)

    def compose(i: np.ndarray, j: np.ndarray) -> None:
        """X_i <- X_j X_i for index arrays i, j (j's values read before any write)."""
        aw, ax, ay, az = w[j], x[j], y[j], z[j]
        bw, bx, by, bz = w[i], x[i], y[i], z[i]
        vx, vy, vz = tx[i], ty[i], tz[i]
        # t = t_a + R(q_a) t_b: v + 2 w (u x v) + 2 u x (u x v), u = (ax, ay, az).
        cx = ay * vz - az * vy
        cy = az * vx - ax * vz
        cz = ax * vy - ay * vx
        tx[i] = tx[j] + vx + 2.0 * (aw * cx + ay * cz - az * cy)
        ty[i] = ty[j] + vy + 2.0 * (aw * cy + az * cx - ax * cz)
        tz[i] = tz[j] + vz + 2.0 * (aw * cz + ax * cy - ay * cx)
        nw = aw * bw - ax * bx - ay * by - az * bz
        nx = aw * bx + ax * bw + ay * bz - az * by
        ny = aw * by - ax * bz + ay * bw + az * bx
        nz = aw * bz + ax * by - ay * bx + az * bw
        s = 1.0 / np.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        w[i], x[i], y[i], z[i] = nw * s, nx * s, ny * s, nz * s
        for nr in near:
            own = nr[i]
            nr[i] = np.where(own >= 0, own, nr[j])

    # 1. Runs inside blocks, all blocks at once.
    starts = np.arange(0, m, b)
    for k in range(1, b):
        i = starts + k
        i = i[par[i] == i - 1]
        if i.size:
            compose(i, i - 1)
            jump[i] = jump[i - 1]
    if progress is not None:
        progress()
    # 2. Pointer jumping over the run parents.
    targets = np.zeros(m, bool)
    targets[jump[jump >= 0]] = True
    active = np.flatnonzero(targets & (jump >= 0))
    while active.size:
        j = jump[active]
        compose(active, j)
        nj = jump[j]
        jump[active] = nj
        active = active[nj >= 0]
        if progress is not None:
            progress()
    # 3. Everything else, once (its pointer's product is final now).
    rest = np.flatnonzero(jump >= 0)
    if rest.size:
        compose(rest, jump[rest])
    return comp[:4, :n].T.copy(), comp[4:, :n].T.copy(), [nr[:n] for nr in near]


def rigid_matrices(q: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(n, 4, 4) homogeneous matrices of rigid transforms (q (n, 4), t (n, 3))."""
    m = np.zeros((len(q), 4, 4))
    m[:, :3, :3] = quat_to_matrix(q)
    m[:, :3, 3] = t
    m[:, 3, 3] = 1.0
    return m


def reorthonormalize(matrices: np.ndarray) -> np.ndarray:
    """Nearest rigid transforms (polar decomposition via SVD) of (n, 4, 4) or (4, 4) matrices.

    The rotation block becomes U V^T (the closest rotation in the Frobenius norm, unlike the
    catalogue's per-column normalize, which leaves shear); translation is kept.
    """
    m = np.array(matrices, dtype=np.float64)
    single = m.ndim == 2
    m = m.reshape(-1, 4, 4)
    u, _, vt = np.linalg.svd(m[:, :3, :3])
    d = np.sign(np.linalg.det(u @ vt))
    u[:, :, 2] *= d[:, None]
    m[:, :3, :3] = u @ vt
    m[:, 3, :] = [0.0, 0.0, 0.0, 1.0]
    return m[0] if single else m


def _start_transform(start: object, field: str = "start") -> tuple[np.ndarray, np.ndarray]:
    """(q (4,), t (3,)) of a 4x4 start matrix; refuses non-rigid or mirrored ones."""
    if start is None:
        return np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3)
    m = np.asarray(start, dtype=np.float64)
    if m.shape != (4, 4) or not np.isfinite(m).all():
        raise InvalidInput(field, f"must be a finite 4x4 matrix, got shape {m.shape}")
    r = m[:3, :3]
    err = float(np.abs(r.T @ r - np.eye(3)).max())
    if err > 1e-6 or np.linalg.det(r) <= 0:
        raise InvalidInput(field, "rotation part must be orthonormal and right-handed (no scale)")
    r = reorthonormalize(m)[:3, :3]
    return matrix_to_quat(r), m[:3, 3].copy()


# --- the propagation ---------------------------------------------------------------------------


class Propagation(NamedTuple):
    """positions (n + 1, 3) float64 (the start included); matrices (n + 1, 4, 4) float64 whose
    columns are the local X, Y, Z axes and the position (Z is the growth direction)."""

    positions: np.ndarray
    matrices: np.ndarray


def _per_step(value: object, field: str, steps: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(steps, float(arr))
    if arr.shape != (steps,):
        raise InvalidInput(field, f"needs one value or {steps} (one per step), got {arr.size}")
    bad = ~np.isfinite(arr)
    if bad.any():
        raise InvalidInput(f"{field}[{int(np.argmax(bad))}]", "must be a finite number")
    return arr


def propagate(
    steps: int,
    step_length: float | np.ndarray,
    alpha: float | np.ndarray = 0.0,
    beta: float | np.ndarray = 0.0,
    start: np.ndarray | None = None,
) -> Propagation:
    """Chain of frames M(i+1) = M(i) . T(d_i) . Rx(alpha_i) . Ry(beta_i) (Sez. 7).

    steps:       number of steps n, 1..1,000,000.
    step_length: d, scalar or (n,) > 0, model units: the advance along local Z.
    alpha:       rotation about local X after the advance, radians; scalar or (n,) table.
    beta:        rotation about local Y (after Rx), radians; scalar or (n,) table.
                 For smooth organic variation pass `noise_angles(...)` arrays.
    start:       (4, 4) rigid start matrix M(0) (default identity: origin, growing +Z).
    Returns Propagation(positions (n+1, 3), matrices (n+1, 4, 4)).
    Constant angles give a helix (a screw motion; see `constant_step_helix`).
    """
    n = checks.integer(steps, "steps", 1, MAX_STEPS)
    d = checks.positive_array(step_length, "step_length", n)
    a = _per_step(alpha, "alpha", n)
    b = _per_step(beta, "beta", n)
    q0, t0 = _start_transform(start)
    # Step i as a rigid transform: x -> Rx Ry x + d e_z (T(d) applied after R in the product).
    ha, hb = 0.5 * a, 0.5 * b
    # Rx(a) Ry(b) as one quaternion product, written out: (ca, sa, 0, 0)(cb, 0, sb, 0).
    ca, sa, cb, sb = np.cos(ha), np.sin(ha), np.cos(hb), np.sin(hb)
    q = np.stack([ca * cb, sa * cb, ca * sb, sa * sb], axis=1)
    t = np.zeros((n, 3))
    t[:, 2] = d
    qs = np.vstack([q0[None, :], q])
    ts = np.vstack([t0[None, :], t])
    qp, tp = compose_prefix(qs, ts)
    # Frame i+1 is M0 A0 ... Ai, whose translation is where step i ends. The rotation of the
    # last prefix element includes R_i: frame i+1's axes are already turned for the next step.
    mats = rigid_matrices(qp, tp)
    return Propagation(positions=tp.copy(), matrices=mats)


def noise_angles(
    steps: int,
    amplitude: float,
    frequency: float = 0.1,
    seed: int = 0,
    mean: float = 0.0,
) -> np.ndarray:
    """Smooth per-step angles (steps,) radians: mean + amplitude * 1D gradient noise.

    amplitude: radians, >= 0 (the noise lies in about [-1, 1]).
    frequency: noise lattice cells per step, > 0 (0.1: one smooth wiggle about every 10
               steps). Random per-step angles zig-zag (catalogue, Sez. 10.B:
               server/catalogue/techniques/noise-field.toml); gradient noise along the step
               index bends smoothly.
    """
    n = checks.integer(steps, "steps", 1, MAX_STEPS)
    amp = checks.number(amplitude, "amplitude", 0.0)
    f = checks.number(frequency, "frequency", 0.0, lo_open=True)
    m = checks.number(mean, "mean")
    return m + amp * noise.perlin1(np.arange(n) * f, seed=seed)


def constant_step_helix(alpha: float, beta: float, step_length: float) -> dict[str, object]:
    """The helix that constant angles trace (Chasles: every rigid motion is a screw motion).

    The per-step transform x -> R x + t (R = Rx(alpha) Ry(beta), t = d e_z, in the start
    frame) is a rotation by theta about an axis u through point c plus a slide h along u.
    The chain's positions lie on a helix about that axis with
      theta = rotation angle of R, h = t . u, radius = |t - h u| / (2 sin(theta / 2)).
    Returns dict: angle_per_step (rad), rise_per_step h (units), radius (units), pitch
    (rise per full turn, units; inf when theta = 0), axis (3,) and axis_point c (3,) in the
    start frame. theta = 0 gives a straight line (radius 0).
    """
    al = checks.number(alpha, "alpha")
    be = checks.number(beta, "beta")
    d = checks.number(step_length, "step_length", 0.0, lo_open=True)
    q = quat_multiply(
        np.array([math.cos(al / 2), math.sin(al / 2), 0.0, 0.0]),
        np.array([math.cos(be / 2), 0.0, math.sin(be / 2), 0.0]),
    )
    t = np.array([0.0, 0.0, d])
    s = float(np.linalg.norm(q[1:]))
    theta = 2.0 * math.atan2(s, q[0])
    if s < 1e-15:
        return {
            "angle_per_step": 0.0,
            "rise_per_step": d,
            "radius": 0.0,
            "pitch": math.inf,
            "axis": np.array([0.0, 0.0, 1.0]),
            "axis_point": np.zeros(3),
        }
    u = q[1:] / s
    h = float(t @ u)
    tp = t - h * u
    radius = float(np.linalg.norm(tp)) / (2.0 * math.sin(theta / 2.0))
    # Axis point: the fixed point of x -> R x + tp in the plane normal to u, in closed form:
    # c = tp / 2 + cot(theta / 2) / 2 * (u x tp).
    c = 0.5 * tp + 0.5 / math.tan(theta / 2.0) * np.cross(u, tp)
    return {
        "angle_per_step": theta,
        "rise_per_step": h,
        "radius": radius,
        "pitch": abs(h) * 2.0 * math.pi / theta,
        "axis": u,
        "axis_point": c,
    }


def scaled_steps(step_length: float, scale: float, steps: int) -> np.ndarray:
    """Per-step lengths (steps,) d * scale^i, i = 0..steps-1: growth by a constant ratio
    (the catalogue's nautilus, Sez. 7: "Scala x 1.0618/giro -> spirale logaritmica")."""
    n = checks.integer(steps, "steps", 1, MAX_STEPS)
    d = checks.number(step_length, "step_length", 0.0, lo_open=True)
    s = checks.number(scale, "scale", 0.0, lo_open=True)
    out = d * np.power(s, np.arange(n, dtype=np.float64))
    if not (np.isfinite(out).all() and out[-1] > 0 and out[0] > 0):
        raise InvalidInput("scale", f"step_length x scale^{n - 1} leaves the float range")
    return out


def constant_step_spiral(alpha: float, beta: float, step_length: float, scale: float) -> dict:
    """The logarithmic spiral that constant angles with steps scaled by `scale` trace.

    Step i moves d s^i along the frame's Z after i rotations R = Rx(alpha) Ry(beta), so the
    positions are p_n = d sum_{k<n} (s R)^k e_z = c - (s R)^n c with the fixed point
    c = d (I - s R)^-1 e_z (in the start frame): |p_n - c| = s^n |c|, the distance to c is
    multiplied by exactly s per step, and by s^(2 pi / theta) per revolution (theta the
    rotation angle of R). Needs scale != 1 (else constant_step_helix).
    Returns center (3,), radius0 |c| (units), ratio_per_step s, angle_per_step (rad),
    ratio_per_turn (None when theta = 0)."""
    al = checks.number(alpha, "alpha")
    be = checks.number(beta, "beta")
    d = checks.number(step_length, "step_length", 0.0, lo_open=True)
    s = checks.number(scale, "scale", 0.0, lo_open=True)
    if s == 1.0:
        raise InvalidInput("scale", "a constant step traces a helix: use constant_step_helix")
    ca, sa, cb, sb = math.cos(al), math.sin(al), math.cos(be), math.sin(be)
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    r = rx @ ry
    c = d * np.linalg.solve(np.eye(3) - s * r, np.array([0.0, 0.0, 1.0]))
    theta = math.acos(max(-1.0, min(1.0, (float(np.trace(r)) - 1.0) / 2.0)))
    return {
        "center": c,
        "radius0": float(np.linalg.norm(c)),
        "ratio_per_step": s,
        "angle_per_step": theta,
        "ratio_per_turn": s ** (2.0 * math.pi / theta) if theta > 1e-12 else None,
    }


# --- rotation-minimizing transport along known tangents ----------------------------------------


def _signed_angle(a: np.ndarray, b: np.ndarray, axis: np.ndarray) -> np.ndarray:
    return np.arctan2(np.einsum("ij,ij->i", np.cross(a, b), axis), np.einsum("ij,ij->i", a, b))


def _rotate_about(v: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    c = np.cos(angle)[:, None]
    s = np.sin(angle)[:, None]
    dot = np.einsum("ij,ij->i", axis, v)[:, None]
    return v * c + np.cross(axis, v) * s + axis * dot * (1.0 - c)


def _first_normal(t0: np.ndarray, initial_normal: np.ndarray | None) -> np.ndarray:
    """The unit first normal r0 (3,) normal to the first unit tangent t0 (3,): initial_normal
    projected off t0, or a world axis (Z, or X when t0 is near Z) when it is None."""
    if initial_normal is None:
        up = np.array([0.0, 0.0, 1.0]) if abs(t0[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        r0 = up - np.dot(up, t0) * t0
    else:
        r0 = np.asarray(initial_normal, dtype=np.float64).reshape(3)
        r0 = r0 - np.dot(r0, t0) * t0
        if not np.isfinite(r0).all() or np.linalg.norm(r0) < 1e-9:
            raise InvalidInput("initial_normal", "must not be parallel to the first direction")
    return r0 / np.linalg.norm(r0)


def transport_frames(
    points: np.ndarray, tangents: np.ndarray, initial_normal: np.ndarray | None = None
) -> Frames:
    """Frames along a path whose unit tangents are known: each frame is the previous one
    turned by the minimal rotation from the previous tangent to this one (the catalogue's
    `rotation_difference` update, Sez. 10-11: server/catalogue/techniques/tropism.toml and
    state-machine-growth.toml), so no spurious twist is added.

    points (n, 3), tangents (n, 3) (normalized here), initial_normal (3,) optional.
    Vectorized and drift-free: each normal is stored as an angle about its tangent from a
    closed-form reference normal; the minimal rotation of step i adds a known increment to
    that angle, so the transport is one cumulative sum (as in frames.py), and every frame is
    orthonormal by construction — there is nothing to re-orthonormalize.
    Where the kernel library is built (recipes/native, src/transport.c) the same arithmetic
    runs there in one pass, bit for bit the numpy code's (_transport_frames_numpy, the
    fallback and reference; tests/core/test_native_transport.py).
    Returns Frames (points, tangents, normals, binormals), (n, 3) float64.
    """
    pts = np.asarray(points, dtype=np.float64)
    raw = np.asarray(tangents, dtype=np.float64)
    if raw.ndim == 2 and raw.shape[1] == 3 and len(raw) > 0:
        fn = native.function("bp_transport_frames", None, *[native.P, native.I64] + [native.P] * 4)
        if fn is not None:
            raw = np.ascontiguousarray(raw)
            r0 = np.ascontiguousarray(_first_normal(_normalize(raw[:1])[0], initial_normal))
            n = len(raw)
            tan, normals, binormals = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
            fn(
                native.ptr(raw, np.float64),
                n,
                native.ptr(r0, np.float64),
                native.ptr(tan, np.float64),
                native.ptr(normals, np.float64),
                native.ptr(binormals, np.float64),
            )
            return Frames(points=pts, tangents=tan, normals=normals, binormals=binormals)
    return _transport_frames_numpy(pts, raw, initial_normal)


def _transport_frames_numpy(
    points: np.ndarray, tangents: np.ndarray, initial_normal: np.ndarray | None = None
) -> Frames:
    """transport_frames in whole-array numpy (the fallback, and the kernel's reference)."""
    pts = np.asarray(points, dtype=np.float64)
    # C order: numpy's einsum sums a strided row in another order than a contiguous one.
    tan = _normalize(np.ascontiguousarray(tangents, dtype=np.float64))
    ref = any_perpendicular(tan)
    r0 = _first_normal(tan[0], initial_normal)
    psi0 = _signed_angle(ref[:1], r0[None, :], tan[:1])
    if len(tan) > 1:
        q = minimal_rotation_quat(tan[:-1], tan[1:])
        carried = quat_rotate(q, ref[:-1])
        carried -= np.einsum("ij,ij->i", carried, tan[1:])[:, None] * tan[1:]
        delta = _signed_angle(ref[1:], _normalize(carried), tan[1:])
        psi = np.concatenate([psi0, psi0 + np.cumsum(delta)])
    else:
        psi = psi0
    normals = _rotate_about(ref, tan, psi)
    normals = _normalize(normals - np.einsum("ij,ij->i", normals, tan)[:, None] * tan)
    return Frames(points=pts, tangents=tan, normals=normals, binormals=np.cross(tan, normals))
