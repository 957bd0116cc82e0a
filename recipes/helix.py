"""Parametric helices: DNA, collagen and other repetitive strands (catalogue, "ELICHE").

A helix of `steps` points about +Z: point i at angle phase + i * twist, height i * rise:
    p_i = (r cos(phase + i twist), r sin(phase + i twist), i rise).
The pitch (rise per turn) is 2 pi rise / twist. Strands of one molecule share rise and twist
and differ in phase: 2 strands at pi (the catalogue's double helix), 3 at 2 pi / 3.

Units: the presets are in nanometres; `scale` multiplies every length. The catalogue calls
its B-DNA numbers (rise 0.34, radius 1.0) "x10 for visibility" relative to 0.034 "Blender
units"; 0.34 is in fact the real rise in nm, so with scale=1 one Blender unit is 1 nm and
VISIBILITY_SCALE = 10 (1 unit = 1 angstrom) is the catalogue's factor applied on top.

The technique (parameters, typical values): server/catalogue/techniques/double-helix.toml; the
presets' numbers and sources: HELIX_PRESETS below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import checks
from .cylinders import capped_cylinders, segment_matrices
from .errors import InvalidInput
from .frames import rotation_minimizing_frames
from .mesh import MeshArrays
from .sweep import sweep

#: Largest number of points per strand.
MAX_STEPS = 1_000_000
#: The catalogue's "x10 per visibilita" factor (nm -> angstrom-sized units).
VISIBILITY_SCALE = 10.0


@dataclass(frozen=True)
class HelixPreset:
    """Geometry of a natural helix; lengths in nanometres, twist in radians per step."""

    name: str
    rise: float
    twist: float
    radius: float
    strands: int
    units_per_turn: float
    source: str


HELIX_PRESETS: dict[str, HelixPreset] = {
    "b_dna": HelixPreset(
        name="B-DNA",
        rise=0.34,
        twist=math.radians(36.0),
        radius=1.0,
        strands=2,
        units_per_turn=10.0,
        source=(
            "Watson & Crick, Nature 171:737 (1953): 3.4 A per base pair, 10 per turn, 34 A "
            "pitch, ~20 A diameter; fibre model of Arnott & Hukins, BBRC 47:1504 (1972). "
            "Radius 1.0 nm is the phosphate backbone (diameter ~2.0 nm). Catalogue: "
            "rise=0.34, twist=36 deg, radius=1.0."
        ),
    ),
    "collagen": HelixPreset(
        name="collagen triple helix",
        rise=0.286,
        twist=math.radians(108.0),
        radius=0.46,
        strands=3,
        units_per_turn=10.0 / 3.0,
        source=(
            "Rise 0.286 nm and unit twist 108 deg per residue: the 10/3 model of Rich & Crick, "
            "J. Mol. Biol. 3:483 (1961), after Ramachandran & Kartha, Nature 176:593 (1955); "
            "Bella, Eaton, Brodsky & Berman, Science 266:75 (1994) found ~7/2 symmetry "
            "(~103 deg) in a collagen-like peptide. Radius 0.46 nm is the catalogue's value "
            "(not checked against atomic coordinates here). The three chains are modelled "
            "as phases 0, 2pi/3, 4pi/3 at equal height, a simplification of their one-residue "
            "stagger."
        ),
    ),
}


def helix_points(
    steps: int, rise: float, twist: float, radius: float, phase: float = 0.0
) -> np.ndarray:
    """Points (steps, 3) of a helix about +Z (catalogue helix_spine, vectorized; the
    technique: server/catalogue/techniques/double-helix.toml).

    steps: number of points, 2..1,000,000. rise: height per step (units, != 0 allowed
    negative for a descending helix). twist: radians per step (sign = handedness; positive
    is right-handed with positive rise). radius: > 0 units. phase: start angle, radians.
    """
    n = checks.integer(steps, "steps", 2, MAX_STEPS)
    h = checks.number(rise, "rise")
    tw = checks.number(twist, "twist")
    r = checks.number(radius, "radius", 0.0, lo_open=True)
    ph = checks.number(phase, "phase")
    if h == 0.0 and tw == 0.0:
        raise InvalidInput("rise", "rise and twist cannot both be 0 (every point would coincide)")
    i = np.arange(n, dtype=np.float64)
    a = ph + i * tw
    return np.stack([r * np.cos(a), r * np.sin(a), i * h], axis=1)


def helix_tangents(steps: int, rise: float, twist: float, radius: float, phase: float = 0.0):
    """Exact unit tangents (steps, 3) of the same helix (derivative in the step index)."""
    i = np.arange(int(steps), dtype=np.float64)
    a = phase + i * twist
    t = np.stack(
        [-radius * twist * np.sin(a), radius * twist * np.cos(a), np.full(len(i), rise)], axis=1
    )
    return t / np.linalg.norm(t, axis=1, keepdims=True)


def strand_phases(strands: int) -> np.ndarray:
    """Phases (strands,) radians of evenly spaced strands: 0; 0, pi; 0, 2pi/3, 4pi/3."""
    k = checks.integer(strands, "strands", 1, 3)
    return 2.0 * math.pi * np.arange(k) / k


def helix_strands(
    steps: int, rise: float, twist: float, radius: float, strands: int = 2, phase: float = 0.0
) -> np.ndarray:
    """Strands (strands, steps, 3): helix_points at phase + 2 pi j / strands."""
    return np.stack(
        [helix_points(steps, rise, twist, radius, phase + p) for p in strand_phases(strands)]
    )


def base_pair_rungs(
    strand_a: np.ndarray,
    strand_b: np.ndarray,
    rung_radius: float,
    segments: int = 8,
    max_vertices: int | None = None,
) -> MeshArrays:
    """Rung cylinders from strand_a[i] to strand_b[i], all in one mesh.

    strand_a, strand_b: (n, 3) paired points (units). rung_radius: > 0 units.
    Each rung is centred at the midpoint, its axis turned from +Z by the minimal rotation to
    the pair's direction (the catalogue's rotation_difference), length |b - a|. Returns
    MeshArrays of n closed capped cylinders (2 * segments vertices each).
    """
    a = checks.points(strand_a, "strand_a", 1)
    b = checks.points(strand_b, "strand_b", 1)
    if a.shape != b.shape:
        raise InvalidInput("strand_b", f"needs {len(a)} points like strand_a, got {len(b)}")
    r = checks.number(rung_radius, "rung_radius", 0.0, lo_open=True)
    length = np.linalg.norm(b - a, axis=1)
    bad = length <= 1e-12 * max(1.0, float(np.abs(a).max()))
    if bad.any():
        raise InvalidInput(f"strand_b[{int(np.argmax(bad))}]", "coincides with its pair")
    return capped_cylinders(segment_matrices(a, b), r, length, segments, max_vertices)


def helix_model(
    steps: int = 20,
    rise: float = 0.34,
    twist: float = math.radians(36.0),
    radius: float = 1.0,
    strands: int = 2,
    strand_radius: float = 0.08,
    rung_radius: float | None = None,
    strand_segments: int = 8,
    rung_segments: int = 8,
    rungs: bool = True,
    scale: float = 1.0,
    max_vertices: int | None = None,
) -> dict[str, MeshArrays]:
    """A whole helix model: strands swept into tubes plus base-pair rungs (catalogue
    double_helix), as named parts so the caller can make one object or several.

    steps: points (base pairs) per strand, 2..1,000,000; rise, twist, radius: as
    helix_points (units before `scale`); strands: 1, 2 or 3; strand_radius: tube radius
    (> 0, less than radius); rung_radius: default 0.6 * strand_radius (the catalogue's);
    rungs: only with 2 strands (pairs i of strand 1 and 2); scale: multiplies every length.
    Returns {"strand_1": ..., "strand_2": ..., "rungs": ...}, closed manifolds each.
    """
    s = checks.number(scale, "scale", 0.0, lo_open=True)
    k = checks.integer(strands, "strands", 1, 3)
    sr = checks.number(strand_radius, "strand_radius", 0.0, lo_open=True)
    r = checks.number(radius, "radius", 0.0, lo_open=True)
    if sr >= r:
        raise InvalidInput("strand_radius", f"must be < radius ({r:g}), got {sr:g}")
    rr = (
        0.6 * sr
        if rung_radius is None
        else checks.number(rung_radius, "rung_radius", 0.0, lo_open=True)
    )
    if rungs and k != 2:
        raise InvalidInput("rungs", f"rungs pair two strands; got strands={k}")
    n = checks.integer(steps, "steps", 2, MAX_STEPS)
    per_tube = n * checks.integer(strand_segments, "strand_segments", 3, 512)
    total = k * per_tube + (2 * n * rung_segments if rungs else 0)
    checks.vertex_cap(total, max_vertices)
    pts = helix_strands(n, rise, twist, radius, k) * s
    parts: dict[str, MeshArrays] = {}
    for j, phase in enumerate(strand_phases(k)):
        tan = helix_tangents(n, rise * s, twist, radius * s, phase)
        # Exact tangents: the double-reflection frames then need no tangent estimate.
        frames = rotation_minimizing_frames(pts[j], tangents=tan)
        parts[f"strand_{j + 1}"] = sweep(frames, segments=strand_segments, radius=sr * s)
    if rungs:
        parts["rungs"] = base_pair_rungs(pts[0], pts[1], rr * s, rung_segments)
    return parts
