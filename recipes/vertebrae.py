"""A chain of vertebral bodies placed by propagated frames (catalogue "Colonna vertebrale": server/catalogue/techniques/vertebral-column.toml;
Sez. 7 table: "angle of lordosis/kyphosis per vertebra").

Body i+1 is derived from body i in body i's frame:
    B(i+1) = B(i) . R(a_i / 2) . T(spacing) . R(a_i / 2)
with R a rotation about the local Y axis (the sagittal bend: local Z is the body's axis,
local X points anteriorly). Splitting the segment angle in halves makes every body's axis
the bisector of its incoming and outgoing chords: with a constant angle the bodies lie on a
circle of radius spacing / (2 sin(a / 2)) and each axis is exactly tangent to it — the bodies
follow the curve instead of standing axis-aligned as the catalogue's primitive_cylinder_add
stack does. `upright` then turns the whole chain so its first-to-last chord is +Z.

Lumbar preset (LUMBAR_PRESET): 5 bodies, 33 mm between centres, heights 0.025 m scaled by
1 - 0.1 |t - 0.5| and radius 0.022 m (the catalogue's lumbar_spine), grown upward from L5 to
L1 (the catalogue numbers them bottom-up L1..L5; anatomically L1 is the top). Segmental
lordosis L5-L4 .. L2-L1 = 14, 10, 7, 4 deg (35 deg over L1-L5): an illustrative
distribution consistent with published values — total L1-S1 lordosis ~40-60 deg in adults,
about two thirds of it at L4-S1 (Been & Kalichman, "Lumbar lordosis", Spine J 14:87, 2014;
Damasceno et al., Acta Ortop Bras 14:193, 2006); L5-S1 (~20 deg) is outside this chain.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import checks
from .cylinders import capped_cylinders
from .errors import InvalidInput
from .mesh import MeshArrays
from .propagate import compose_prefix, minimal_rotation_matrices, rigid_matrices

MAX_BODIES = 10_000

LUMBAR_PRESET: dict[str, Any] = {
    "count": 5,
    "spacing": 0.033,
    "angles_deg": [14.0, 10.0, 7.0, 4.0],
    "heights": [0.025 * (1.0 - 0.1 * abs(i / 4 - 0.5)) for i in range(5)],
    "radius": 0.022,
    "names": ["L5", "L4", "L3", "L2", "L1"],
    "units": "m",
    "source": (
        "catalogue lumbar_spine (spacing 33 mm, h = 0.025 (1 - 0.1 |t - 0.5|), r = 0.022); "
        "segmental lordosis after Been & Kalichman 2014, Damasceno et al. 2006 (see module)"
    ),
}


@dataclass
class VertebralChain:
    """matrices (n, 4, 4) body placements (columns: anterior X, lateral Y, axis Z, centre);
    centers (n, 3); heights (n,); radii (n,); names; mesh: one MeshArrays of n capped
    cylinders (closed manifolds), body i's faces after body i-1's."""

    matrices: np.ndarray
    centers: np.ndarray
    heights: np.ndarray
    radii: np.ndarray
    names: list[str]
    mesh: MeshArrays


def vertebral_chain(
    count: int = 5,
    spacing: float = 0.033,
    angles_deg: float | list[float] = 0.0,
    heights: float | list[float] | None = None,
    radius: float | list[float] = 0.022,
    segments: int = 24,
    upright: bool = True,
    base: Any = (0.0, 0.0, 0.0),
    names: list[str] | None = None,
    max_vertices: int | None = None,
) -> VertebralChain:
    """Vertebral bodies along a propagated curve.

    count:      bodies n, 1..10,000.
    spacing:    distance between consecutive body centres (> 0, units; 0.033 m lumbar).
    angles_deg: bend between body i and i+1 in degrees, scalar or (n - 1,); positive bends
                the column concave posteriorly (lordosis: convex toward +X), negative
                gives kyphosis.
    heights:    body heights, scalar or (n,) > 0; None: 0.025 (1 - 0.1 |t - 0.5|), t = i/(n-1).
    radius:     body radii, scalar or (n,) > 0.
    segments:   sides per cylinder, 3..512.
    upright:    rotate the chain (about the first centre) so the chord from the first to the
                last centre points +Z; else body 0 stands on +Z.
    base:       (3,) position of the first body's centre.
    Returns VertebralChain.
    """
    n = checks.integer(count, "count", 1, MAX_BODIES)
    s = checks.number(spacing, "spacing", 0.0, lo_open=True)
    ang = np.asarray(angles_deg, dtype=np.float64)
    if ang.ndim == 0:
        ang = np.full(n - 1, float(ang))
    if ang.shape != (n - 1,):
        raise InvalidInput(
            "angles_deg", f"needs one value or {n - 1} (one per gap), got {ang.size}"
        )
    bad = ~(np.isfinite(ang) & (np.abs(ang) < 180.0))
    if bad.any():
        raise InvalidInput(f"angles_deg[{int(np.argmax(bad))}]", "must be finite, |a| < 180")
    if heights is None:
        t = np.arange(n) / max(n - 1, 1)
        h = 0.025 * (1.0 - 0.1 * np.abs(t - 0.5))
    else:
        h = checks.positive_array(heights, "heights", n)
    r = checks.positive_array(radius, "radius", n)
    b0 = np.asarray(base, dtype=np.float64)
    if b0.shape != (3,) or not np.isfinite(b0).all():
        raise InvalidInput("base", "must be 3 finite numbers")
    label = [f"V{i + 1}" for i in range(n)] if names is None else [str(x) for x in names]
    if len(label) != n:
        raise InvalidInput("names", f"needs {n} names, got {len(label)}")

    # Step i as a rigid transform x -> R_h (R_h x + s e_z) with R_h = Ry(-a_i / 2): rotation
    # R_h^2, translation s R_h e_z. Negative about Y turns +Z toward -X going up, so the
    # chain is convex toward +X (anterior) for positive angles.
    half = -0.5 * np.radians(ang)
    q = np.stack([np.cos(half), np.zeros(n - 1), np.sin(half), np.zeros(n - 1)], 1)
    t = np.stack([s * np.sin(half), np.zeros(n - 1), s * np.cos(half)], 1)
    q_all = np.vstack([[1.0, 0.0, 0.0, 0.0], q])
    t_all = np.vstack([np.zeros(3), t])
    qp, tp = compose_prefix(q_all, t_all)
    mats = rigid_matrices(qp, tp)
    if upright and n > 1:
        chord = mats[-1, :3, 3] - mats[0, :3, 3]
        rot = minimal_rotation_matrices(
            (chord / np.linalg.norm(chord))[None, :], np.array([[0.0, 0.0, 1.0]])
        )[0]
        mats[:, :3, :] = np.einsum("ij,njk->nik", rot, mats[:, :3, :])
    mats[:, :3, 3] += b0
    mesh = capped_cylinders(mats, r, h, segments, max_vertices)
    return VertebralChain(
        matrices=mats, centers=mats[:, :3, 3].copy(), heights=h, radii=r, names=label, mesh=mesh
    )


def lumbar_spine(segments: int = 24, base: Any = (0.0, 0.0, 0.0)) -> VertebralChain:
    """The lumbar preset (L5 at `base`, growing up to L1), see LUMBAR_PRESET."""
    p = LUMBAR_PRESET
    return vertebral_chain(
        count=p["count"],
        spacing=p["spacing"],
        angles_deg=p["angles_deg"],
        heights=p["heights"],
        radius=p["radius"],
        segments=segments,
        base=base,
        names=p["names"],
    )
