"""Closed, manifold, outward-oriented ellipsoid meshes (boolean cutters, chamber models).

An icosahedron is subdivided by edge midpoints (each triangle -> 4), projected on the unit
sphere (the recipes' one builder, :func:`recipes.primitives.unit_icosphere`: one new vertex
per undirected edge through a 1-D integer key, no per-face Python loop), then scaled by the
semi-axes, rotated and moved to the centre.

Counts at subdivision s: vertices 10 * 4**s + 2, triangles 20 * 4**s (s = 3: 642 / 1280).
Blender's ``primitive_ico_sphere_add(subdivisions=k)`` counts the bare icosahedron as k = 1, so
our s equals Blender's k - 1 (the catalogue's cutter, k = 3, is our s = 2: 162 vertices; the
technique: server/catalogue/techniques/boolean-cavity.toml).

Every vertex lies on the ellipsoid, so the mesh is an inscribed polyhedron whose volume is
smaller than the analytic 4/3 pi a b c (by 3.4 % at s = 2, 0.86 % at s = 3, 0.22 % at s = 4):
a boolean carves the tessellation's volume, :func:`ellipsoid_volumes` reports both.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import checks
from .errors import InvalidInput
from .mesh import MeshArrays, vec3
from .meshops import signed_volume
from .primitives import unit_icosphere
from .transforms import euler_xyz_matrix

MAX_SUBDIVISIONS = 6


def icosphere(subdivisions: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Unit sphere from a subdivided icosahedron (:func:`recipes.primitives.unit_icosphere`).

    subdivisions: 0..6. Returns (vertices (10*4**s + 2, 3) float64 on the unit sphere,
    triangles (20*4**s, 3) int64, counter-clockwise seen from outside).
    """
    return unit_icosphere(checks.integer(subdivisions, "subdivisions", 0, MAX_SUBDIVISIONS))


def rotation_matrix(rotation: Any, field: str = "rotation") -> np.ndarray:
    """rotation as a proper 3x3 rotation matrix (float64).

    Accepts None (identity), a 3x3 matrix (orthonormal to 1e-6 with determinant +1; a
    reflection would turn the mesh inside out) or (3,) Euler XYZ angles in degrees.
    """
    if rotation is None:
        return np.eye(3)
    try:
        arr = np.asarray(rotation, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInput(field, "must be a 3x3 matrix or 3 Euler XYZ angles in degrees") from None
    if arr.shape == (3,):
        return euler_xyz_matrix(arr, field)
    if arr.shape != (3, 3) or not np.isfinite(arr).all():
        raise InvalidInput(field, f"must be a 3x3 matrix or 3 Euler angles, got shape {arr.shape}")
    if not np.allclose(arr @ arr.T, np.eye(3), atol=1e-6) or np.linalg.det(arr) < 0:
        raise InvalidInput(field, "must be a rotation: orthonormal with determinant +1")
    return arr


def ellipsoid_points(
    unit_points: np.ndarray, center: Any, semi_axes: Any, rotation: Any = None
) -> np.ndarray:
    """Map points of the unit sphere (m, 3) onto the ellipsoid: centre + R @ (semi_axes * u)."""
    c = vec3(center, "center")
    s = checks.positive_array(semi_axes, "semi_axes", 3)
    R = rotation_matrix(rotation)
    return c + (np.asarray(unit_points, np.float64) * s) @ R.T


def ellipsoid(
    center: Any = (0.0, 0.0, 0.0),
    semi_axes: Any = (1.0, 1.0, 1.0),
    rotation: Any = None,
    subdivisions: int = 3,
    max_vertices: int | None = None,
) -> MeshArrays:
    """Closed, manifold, outward-oriented triangle mesh of an ellipsoid.

    center (3,) and semi_axes (3,) > 0 in scene units (metres for the heart); rotation: None,
    3x3 rotation matrix or (3,) Euler XYZ degrees, applied about the centre (the semi-axes are
    along the rotated local X, Y, Z). subdivisions 0..6 (10*4**s + 2 vertices).
    Returns MeshArrays with (20*4**s) triangles.
    """
    s = checks.integer(subdivisions, "subdivisions", 0, MAX_SUBDIVISIONS)
    checks.vertex_cap(10 * 4**s + 2, max_vertices, "subdivisions")
    U, F = icosphere(s)
    return MeshArrays.from_faces(ellipsoid_points(U, center, semi_axes, rotation), F)


def ellipsoid_volume(a: float, b: float, c: float) -> float:
    """Analytic ellipsoid volume 4/3 pi a b c (cubic units of the semi-axes)."""
    a = checks.number(a, "a", 0, lo_open=True)
    b = checks.number(b, "b", 0, lo_open=True)
    c = checks.number(c, "c", 0, lo_open=True)
    return 4.0 / 3.0 * math.pi * a * b * c


def ellipsoid_volumes(semi_axes: Any, subdivisions: int = 3) -> dict[str, float]:
    """Volumes of an ellipsoid with semi_axes (3,): 'analytic' (4/3 pi a b c), 'tessellated'
    (the inscribed mesh that :func:`ellipsoid` builds at this subdivision level, i.e. what a
    boolean really removes) and 'ratio' = tessellated / analytic (< 1)."""
    s3 = checks.positive_array(semi_axes, "semi_axes", 3)
    U, F = icosphere(subdivisions)
    tess = signed_volume(U * s3, F)
    exact = ellipsoid_volume(*s3)
    return {"analytic": exact, "tessellated": tess, "ratio": tess / exact}


def inside_ellipsoid(points: Any, center: Any, semi_axes: Any, rotation: Any = None) -> np.ndarray:
    """Implicit value q(p) = |R^T (p - c) / s|^2 for points (m, 3): < 1 inside, 1 on, > 1
    outside the analytic ellipsoid. Returns (m,) float64."""
    P = checks.points(points, "points")
    c = vec3(center, "center")
    s = checks.positive_array(semi_axes, "semi_axes", 3)
    R = rotation_matrix(rotation)
    local = (P - c) @ R / s
    return np.einsum("ij,ij->i", local, local)
