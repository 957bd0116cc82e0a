"""Placements as 4x4 matrices (world space, metres): a move, turn and scale about a pivot, its
repeated steps for duplicates, and one placement per point for instancing.

Rotations are Blender's: Euler angles in degrees in the 'XYZ' order (X applied first,
R = Rz Ry Rx; euler_xyz_matrix) or an axis and an angle (right-handed,
scipy's rotation vectors). Matrices act on column vectors: p' = M @ [p, 1].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import InvalidInput, LimitExceeded
from .mesh import MeshArrays, vec3


def euler_xyz_matrix(degrees: Any, field: str = "rotation") -> np.ndarray:
    """3x3 rotation for Blender's 'XYZ' Euler order (X applied first): Rz @ Ry @ Rx.

    degrees: (3,) angles in degrees about X, Y, Z.
    """
    ang = vec3(degrees, field)
    x, y, z = np.radians(ang)
    cx, sx, cy, sy, cz, sz = np.cos(x), np.sin(x), np.cos(y), np.sin(y), np.cos(z), np.sin(z)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def axis_angle_matrix(axis: Any, angle_deg: float, field: str = "axis") -> np.ndarray:
    """3x3 rotation by angle_deg (degrees, right-handed) about axis (3,), any length > 0."""
    from scipy.spatial.transform import Rotation  # (see jitter)

    a = vec3(axis, field, nonzero=True)
    return Rotation.from_rotvec(a / np.linalg.norm(a) * np.radians(float(angle_deg))).as_matrix()


def rotation_of(
    euler_deg: Any = None, axis: Any = None, angle_deg: float | None = None
) -> np.ndarray:
    """3x3 rotation from Euler XYZ degrees, or from axis + angle_deg; identity when neither."""
    if euler_deg is not None:
        return euler_xyz_matrix(euler_deg, "rotation_deg")
    if axis is not None:
        return axis_angle_matrix(axis, 0.0 if angle_deg is None else angle_deg)
    return np.eye(3)


def placement(
    offset: Any = None,
    rotation: np.ndarray | None = None,
    scale: Any = None,
    pivot: Any = None,
) -> np.ndarray:
    """4x4 matrix of: scale (3,) then rotate (3x3) about pivot (3,), then move by offset (3,):
    T(offset) T(pivot) R S T(-pivot). Every argument None is the identity part."""
    m = np.eye(4)
    rs = np.eye(3) if rotation is None else np.asarray(rotation, np.float64)
    if scale is not None:
        rs = rs @ np.diag(np.broadcast_to(np.asarray(scale, np.float64), (3,)))
    p = np.zeros(3) if pivot is None else np.asarray(pivot, np.float64)
    m[:3, :3] = rs
    m[:3, 3] = p - rs @ p + (np.zeros(3) if offset is None else np.asarray(offset, np.float64))
    return m


def step_powers(step: np.ndarray, count: int) -> np.ndarray:
    """(count, 4, 4): step^1, step^2, ..., step^count (copy k of an array of duplicates)."""
    out = np.empty((count, 4, 4))
    cur = np.eye(4)
    for k in range(count):  # count 4x4 products (count <= the copy limit), not per vertex
        cur = step @ cur
        out[k] = cur
    return out


def align_z(directions: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotations taking +Z onto each direction (n, 3) by the smallest turn (a
    direction of length 0 gives the identity; -Z a half turn about X)."""
    d = np.asarray(directions, np.float64)
    n = np.linalg.norm(d, axis=1)
    u = np.divide(d, n[:, None], out=np.tile([0.0, 0.0, 1.0], (len(d), 1)), where=n[:, None] > 0)
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, u)  # axis * sin
    c = u[:, 2]  # cos
    k = np.zeros((len(d), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    k[:, 1, 0], k[:, 2, 0], k[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(c > -1 + 1e-12, 1.0 / (1.0 + c), 0.0)
    r = np.eye(3) + k + (k @ k) * f[:, None, None]
    flip = c <= -1 + 1e-12
    r[flip] = np.diag([1.0, -1.0, -1.0])
    return r


def jitter(
    n: int, seed: int, scale_jitter: float, rotation_jitter_deg: float
) -> tuple[np.ndarray, np.ndarray]:
    """Seeded per-instance variation: (scale factors (n,) uniform in 1 +- scale_jitter,
    rotations (n, 3, 3) about uniformly random axes by angles uniform in +-rotation_jitter_deg).
    The same seed gives the same values."""
    # Imported here, not with the module: the MCP server imports this module for the
    # placement contracts and never rotates anything; scipy.spatial took 0.25 s of its start.
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    s = 1.0 + scale_jitter * rng.uniform(-1.0, 1.0, n)
    ax = rng.normal(size=(n, 3))
    ax /= np.maximum(np.linalg.norm(ax, axis=1, keepdims=True), 1e-300)
    ang = np.radians(rotation_jitter_deg) * rng.uniform(-1.0, 1.0, n)
    return s, Rotation.from_rotvec(ax * ang[:, None]).as_matrix().reshape(n, 3, 3)


def instance_matrices(points: np.ndarray, rotations: np.ndarray, scales: np.ndarray) -> np.ndarray:
    """(n, 4, 4): at each point (n, 3), rotation (n, 3, 3) times a uniform scale (n,)."""
    n = len(points)
    m = np.zeros((n, 4, 4))
    m[:, :3, :3] = rotations * np.asarray(scales, np.float64)[:, None, None]
    m[:, :3, 3] = points
    m[:, 3, 3] = 1.0
    return m


def realize(mesh: MeshArrays, matrices: np.ndarray, cap: int | None = None) -> MeshArrays:
    """One mesh holding a copy of mesh under each matrix (k, 4, 4), in matrix order.

    A matrix with a negative determinant (a mirror) reverses its copy's faces so they still
    face outward. cap: the most vertices the result may have (LimitExceeded before
    allocating)."""
    k = len(matrices)
    nv = mesh.n_vertices
    if cap is not None and k * nv > cap:
        raise LimitExceeded(
            "points", f"{k:,} copies x {nv:,} vertices = {k * nv:,} vertices, over the cap {cap:,}"
        )
    if k == 0:
        raise InvalidInput("points", "no placement: nothing to realize")
    mats = np.asarray(matrices, np.float64)
    v = mesh.vertices.astype(np.float64)
    verts = np.einsum("kij,vj->kvi", mats[:, :3, :3], v) + mats[:, None, :3, 3]
    nc, nf = len(mesh.corner_verts), mesh.n_faces
    corners = mesh.corner_verts[None, :] + (np.arange(k) * nv)[:, None]
    mirror = np.linalg.det(mats[:, :3, :3]) < 0
    if mirror.any():
        # Reverse each face's corner order in the mirrored copies.
        idx = np.arange(nc)
        face_of = np.repeat(np.arange(nf), mesh.face_sizes)
        pos = idx - mesh.face_starts[face_of]
        rev = mesh.face_starts[face_of] + mesh.face_sizes[face_of] - 1 - pos
        corners[mirror] = corners[mirror][:, rev]
    return MeshArrays(
        vertices=verts.reshape(-1, 3),
        corner_verts=corners.ravel(),
        face_starts=(mesh.face_starts[None, :] + (np.arange(k) * nc)[:, None]).ravel(),
        face_sizes=np.tile(mesh.face_sizes, k),
        edges=(mesh.edges[None, :, :] + (np.arange(k) * nv)[:, None, None]).reshape(-1, 2),
        material_indices=(
            None if mesh.material_indices is None else np.tile(mesh.material_indices, k)
        ),
    )
