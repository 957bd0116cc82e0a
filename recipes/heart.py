"""The catalogue's heart as data (one unit system: metres) and the checks that place its chambers.

UNITS. 1 BU = 1 m, a 0.13 m heart. The catalogue mixes two scales: its shell table
(HEART_FRAMES, "rx/ry in cm", total_height=13.0, times UNIT = 0.1) builds a 1.3 BU shell, while
its add_cavity calls give centres and semi-axes that only make sense in metres (LV semi-axes
0.025 x 0.020 x 0.045 for a 0.13 m heart). Taken literally the chambers would sit in the lower
tenth of a ten-times larger shell. Here the shell table is converted cm -> m (x 0.01, the bump
height too, as the catalogue scales bump_k by UNIT) and used with build_shell(unit=1.0,
total_height=0.13); the chamber table stays in metres. Axes as in the catalogue: z from the
apex (z = 0) to the base (z = 0.13), the left heart on +x.

SHELL. The catalogue's three rows (apex, widest section at 54 % of the height, base) are kept
exactly; a loft through three rings is a double cone, whose walls are straight lines from the
apex ring to the widest ring, which leaves no room for the ventricles low down (the catalogue
LV would break through at its lower half). Intermediate rows give the rounded outline of a
real heart: a convex, bluntly rounded apex region (quarter-ellipse from the 6 mm apex ring to
the widest ring) and a domed base (quarter-ellipse from the widest ring to the 10 x 8 mm top
ring, the catalogue's vessel stump). The widest section 86 x 62 mm and height 130 mm match
Gray's Anatomy (42nd ed., heart: ~12 cm base to apex, 8-9 cm transversely, ~6 cm
antero-posteriorly). The catalogue's bump (180-340 deg, 4.3 mm) is kept on its row only.
Note: it bulges the -y (posterior) side, while the catalogue's RV sits at +y; kept as given.

CHAMBERS (cavity ellipsoids; a chamber is its blood pool, the shell minus the chambers is the
myocardium). Reference values: Lang et al., "Recommendations for Cardiac Chamber
Quantification by Echocardiography in Adults", J Am Soc Echocardiogr 28(1), 2015 (ASE/EACVI):
LV end-diastolic diameter 4.2-5.8 cm (men), 3.8-5.2 cm (women); septal and posterior wall
0.6-1.0 cm (men), 0.6-0.9 cm (women); RV free wall <= 0.5 cm; RV basal diameter <= 4.1 cm;
LA antero-posterior diameter 3.0-4.0 cm (men). Walls are thinnest at the LV apex (the
apical myocardium is thinner than the base) and at the atria (2-3 mm, Gray's).

Catalogue chamber values and what was changed (minimal changes, each needed; the values
below were checked by :func:`chambers_inside` on the lofted shell at 64 segments; see
tests/core/test_heart.py):

* LV, catalogue centre (0.02, 0, 0.04), semi-axes (0.025, 0.020, 0.045): spans z -0.005..0.085,
  below the apex (z = 0) and into the LA, and reaches x = 0.045, beyond the shell's
  widest point (0.041). Changed to centre (0.011, -0.001, 0.048), semi-axes (0.020, 0.016,
  0.031): diameter 4.0 x 3.2 cm (ASE normal range for women; the lower end), cavity length
  6.2 cm; wall >= 7 mm everywhere (measured 7.2 mm at its thinnest), i.e. inside the
  ASE 6-10 mm range.
* RV, catalogue (-0.02, 0.015, 0.04), (0.016, 0.012, 0.038): reaches z = 0.002 (apex) and is
  within 3 mm of the LV (no room for a septum). Changed to centre (-0.022, 0.008, 0.050),
  semi-axes (0.009, 0.011, 0.028): septum 5.5 mm to the LV (ASE septum 6-10 mm; our ellipsoid
  gap is its thinnest point), free wall >= 3.5 mm (ASE <= 5 mm).
* LA, catalogue (0.01, -0.01, 0.085), (0.017, 0.013, 0.016): overlaps the LV (their catalogue
  ellipsoids intersect) and the RA. Changed to centre (0.013, -0.008, 0.097), semi-axes
  (0.014, 0.012, 0.014): wall >= 4 mm, 5 mm above the LV (the mitral plane).
* RA, catalogue (-0.02, -0.01, 0.085), (0.018, 0.015, 0.021): overlaps the LA. Changed to
  centre (-0.017, -0.006, 0.097), semi-axes (0.013, 0.013, 0.016): wall >= 4 mm, 3.4 mm
  interatrial septum (the thinnest septum, as in real hearts).
  The atria are small against ASE volumes (LA 9.9 ml, RA 11.3 ml here): the catalogue's base
  narrows to a 2 cm vessel stump, which leaves little room above the ventricles.

The atria and ventricles are kept disjoint (no chamber intersects another): the valves and
septa are real walls of fibrous tissue/myocardium, and a boolean of two touching cutters
would merge the cavities. Pass overlapping chambers through HeartSpec overrides if wanted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from . import checks
from .ellipsoid import icosphere, inside_ellipsoid, rotation_matrix
from .errors import InvalidInput
from .mesh import MeshArrays
from .meshops import point_mesh_distance, triangulate, winding_numbers

#: Heart height, apex to base (m).
HEART_HEIGHT = 0.13

#: The catalogue's HEART_FRAMES as written: (z_norm, rx, ry, offset_x, bump_start_deg,
#: bump_end_deg, bump_k), lengths in cm, total height 13 cm.
CATALOGUE_HEART_FRAMES_CM = (
    (0.00, 0.6, 0.6, 0.0, 0, 0, 0.00),
    (0.54, 4.3, 3.1, -0.2, 180, 340, 0.43),
    (1.00, 1.0, 0.8, 0.0, 0, 0, 0.00),
)


def _rounded_profile() -> tuple[tuple[float, ...], ...]:
    """The shell table in metres: the catalogue's 3 rows plus rounded intermediate rows."""
    r_apex, (rx_m, ry_m), (rx_b, ry_b) = 0.006, (0.043, 0.031), (0.010, 0.008)
    z_max = 0.54
    rows: list[tuple[float, ...]] = []
    below = (0.0, 0.02, 0.05, 0.09, 0.14, 0.20, 0.27, 0.35, 0.44)
    for z in below:
        t = 1.0 - z / z_max  # 1 at the apex, 0 at the widest row
        f = math.sqrt(max(0.0, 1.0 - t * t))
        rows.append(
            (
                z,
                r_apex + (rx_m - r_apex) * f,
                r_apex + (ry_m - r_apex) * f,
                -0.002 * (1 - t),
                0,
                0,
                0,
            )
        )
    rows.append((0.54, 0.043, 0.031, -0.002, 180, 340, 0.0043))
    above = (0.63, 0.72, 0.80, 0.87, 0.92, 0.96, 0.985)
    for z in above:
        u = (z - z_max) / (1.0 - z_max)  # 0 at the widest row, 1 at the base
        f = math.sqrt(max(0.0, 1.0 - u * u))
        rows.append(
            (z, rx_b + (rx_m - rx_b) * f, ry_b + (ry_m - ry_b) * f, -0.002 * (1 - u), 0, 0, 0)
        )
    rows.append((1.00, 0.010, 0.008, 0.0, 0, 0, 0))
    return tuple(tuple(round(x, 5) if isinstance(x, float) else x for x in r) for r in rows)


#: Shell loft table in metres (use with unit=1.0, total_height=HEART_HEIGHT): rows
#: (z_norm, rx, ry, offset_x, bump_start_deg, bump_end_deg, bump_k).
HEART_SHELL_PROFILE = _rounded_profile()


@dataclass(frozen=True)
class Chamber:
    """A cavity ellipsoid: centre (3,) and semi_axes (3,) in metres, rotation None, a 3x3
    matrix or Euler XYZ degrees (3,) about the centre."""

    name: str
    center: tuple[float, float, float]
    semi_axes: tuple[float, float, float]
    rotation: Any = None

    def volume(self) -> float:
        """Analytic volume 4/3 pi a b c (m^3; x 1e6 for ml)."""
        a, b, c = self.semi_axes
        return 4.0 / 3.0 * math.pi * a * b * c


#: The four chambers in metres (see the module docstring for the changes to the catalogue).
HEART_CHAMBERS: dict[str, Chamber] = {
    "LV": Chamber("LV", (0.011, -0.001, 0.048), (0.020, 0.016, 0.031)),
    "RV": Chamber("RV", (-0.022, 0.008, 0.050), (0.009, 0.011, 0.028)),
    "LA": Chamber("LA", (0.013, -0.008, 0.097), (0.014, 0.012, 0.014)),
    "RA": Chamber("RA", (-0.017, -0.006, 0.097), (0.013, 0.013, 0.016)),
}

#: The catalogue's add_cavity values as written (metres), for comparison.
CATALOGUE_CHAMBERS: dict[str, Chamber] = {
    "LV": Chamber("LV", (0.02, 0.0, 0.04), (0.025, 0.020, 0.045)),
    "RV": Chamber("RV", (-0.02, 0.015, 0.04), (0.016, 0.012, 0.038)),
    "LA": Chamber("LA", (0.01, -0.01, 0.085), (0.017, 0.013, 0.016)),
    "RA": Chamber("RA", (-0.02, -0.01, 0.085), (0.018, 0.015, 0.021)),
}

#: Minimum plausible wall (m) per chamber: the checks' defaults (module docstring sources).
MIN_WALL = {"LV": 0.006, "RV": 0.003, "LA": 0.002, "RA": 0.002}

#: Material slots: 0 = outer myocardium, 1 = cavity lining (endocardium); linear RGBA.
MATERIALS: dict[str, dict[str, Any]] = {
    "myocardium": {"slot": 0, "color": (0.45, 0.05, 0.06, 1.0)},
    "endocardium": {"slot": 1, "color": (0.80, 0.42, 0.42, 1.0)},
}


@dataclass(frozen=True)
class HeartSpec:
    """Everything that builds the heart, in metres: shell profile rows, total height, loft
    segments, the chambers (name -> Chamber), the material names/colours."""

    profile: tuple[tuple[float, ...], ...] = HEART_SHELL_PROFILE
    total_height: float = HEART_HEIGHT
    segments: int = 64
    chambers: dict[str, Chamber] = field(default_factory=lambda: dict(HEART_CHAMBERS))
    materials: dict[str, dict[str, Any]] = field(default_factory=lambda: dict(MATERIALS))

    def with_overrides(self, **overrides: Any) -> HeartSpec:
        """A copy with fields replaced. ``chambers`` may map a name to a Chamber or to a dict
        with any of center / semi_axes / rotation (merged into the existing chamber; a new
        name needs center and semi_axes). Values are validated (InvalidInput names the field).
        """
        spec = self
        chambers = overrides.pop("chambers", None)
        unknown = set(overrides) - {"profile", "total_height", "segments", "materials"}
        if unknown:
            raise InvalidInput(sorted(unknown)[0], "is not a HeartSpec field")
        if "total_height" in overrides:
            overrides["total_height"] = checks.number(
                overrides["total_height"], "total_height", 0.01, 10.0
            )
        if "segments" in overrides:
            overrides["segments"] = checks.integer(overrides["segments"], "segments", 8, 512)
        spec = replace(spec, **overrides)
        if chambers is not None:
            merged = dict(spec.chambers)
            for name, value in dict(chambers).items():
                merged[name] = _chamber(name, value, merged.get(name))
            spec = replace(spec, chambers=merged)
        return spec


def _chamber(name: str, value: Any, base: Chamber | None) -> Chamber:
    f = f"chambers.{name}"
    if isinstance(value, Chamber):
        value = {"center": value.center, "semi_axes": value.semi_axes, "rotation": value.rotation}
    if not isinstance(value, dict):
        raise InvalidInput(f, "must be a Chamber or a dict of center / semi_axes / rotation")
    extra = set(value) - {"center", "semi_axes", "rotation"}
    if extra:
        raise InvalidInput(f"{f}.{sorted(extra)[0]}", "unknown chamber field")
    if base is None and not {"center", "semi_axes"} <= set(value):
        raise InvalidInput(f, "a new chamber needs center and semi_axes")
    c = value.get("center", base.center if base else None)
    s = value.get("semi_axes", base.semi_axes if base else None)
    r = value.get("rotation", base.rotation if base else None)
    c3 = checks.points([c], f"{f}.center")[0]
    s3 = checks.positive_array(s, f"{f}.semi_axes", 3)
    if s3.max() > 1.0:
        raise InvalidInput(f"{f}.semi_axes", f"must be <= 1 m (metres), got {s3.max():g}")
    rotation_matrix(r, f"{f}.rotation")
    return Chamber(name, tuple(c3.tolist()), tuple(s3.tolist()), r)


def chamber_samples(chamber: Chamber, subdivisions: int = 3) -> np.ndarray:
    """Points (10*4**s + 2, 3) on the chamber's analytic surface (icosphere mapped on it)."""
    U, _ = icosphere(subdivisions)
    R = rotation_matrix(chamber.rotation)
    return np.asarray(chamber.center) + (U * np.asarray(chamber.semi_axes)) @ R.T


def chambers_inside(
    shell: MeshArrays,
    chambers: dict[str, Chamber] | None = None,
    min_wall: float | dict[str, float] | None = None,
    subdivisions: int = 3,
) -> dict[str, dict[str, Any]]:
    """Whether each chamber lies inside the closed shell with at least min_wall of wall.

    shell: a closed, outward-oriented mesh (metres). chambers: name -> Chamber (default
    HEART_CHAMBERS). min_wall: metres, one value or per name (default MIN_WALL; 0.002 for
    names not in it). subdivisions: density of the samples on each chamber surface (3: 642).

    Method: points on each analytic ellipsoid surface; inside = generalized winding number
    > 0.5 (robust point-in-closed-mesh); wall = exact point-to-triangle distance to the shell
    (cKDTree-pruned, see recipes.meshops.point_mesh_distance). The wall is measured from
    samples, so the true minimum can be lower by at most the sample spacing's sagitta
    (~ r * (pi / (5 * 2**s)))**2 / 2; a few micrometres at s = 3 for these chambers).

    Returns per chamber: {inside (all samples in), outside_fraction, min_wall_m (negative:
    the deepest sample outside, i.e. the breakthrough depth), min_wall_required_m,
    ok (inside and min_wall_m >= required), thinnest_at (3,) the sample with the thinnest
    wall, volume_ml (analytic)}.
    """
    chambers = HEART_CHAMBERS if chambers is None else chambers
    F, _ = triangulate(shell)
    V = shell.vertices.astype(np.float64)
    out: dict[str, dict[str, Any]] = {}
    for name, ch in chambers.items():
        if isinstance(min_wall, dict):
            need = float(min_wall.get(name, MIN_WALL.get(name, 0.002)))
        elif min_wall is None:
            need = MIN_WALL.get(name, 0.002)
        else:
            need = checks.number(min_wall, "min_wall", 0)
        P = chamber_samples(ch, subdivisions)
        inside = winding_numbers(P, V, F) > 0.5
        d = point_mesh_distance(P, V, F)
        signed = np.where(inside, d, -d)
        i = int(np.argmin(signed))
        out[name] = {
            "inside": bool(inside.all()),
            "outside_fraction": float(1.0 - inside.mean()),
            "min_wall_m": float(signed[i]),
            "min_wall_required_m": need,
            "ok": bool(inside.all() and signed[i] >= need),
            "thinnest_at": P[i].tolist(),
            "volume_ml": ch.volume() * 1e6,
        }
    return out


def chamber_overlaps(
    chambers: dict[str, Chamber] | None = None, subdivisions: int = 4
) -> dict[str, dict[str, Any]]:
    """Pairwise relation of the chambers: {"A-B": {intersect, gap_m}}.

    intersect: some surface sample of one lies strictly inside the other's analytic ellipsoid
    (exact implicit test on samples; two ellipsoids can only meet unseen between samples
    when the overlap is smaller than the sample spacing). gap_m: the smallest distance between
    the two sample sets (an upper bound on the true gap, within the spacing; 0 if intersecting).
    """
    chambers = HEART_CHAMBERS if chambers is None else chambers
    names = list(chambers)
    pts = {n: chamber_samples(chambers[n], subdivisions) for n in names}
    out: dict[str, dict[str, Any]] = {}
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            ca, cb = chambers[a], chambers[b]
            hit = bool(
                (inside_ellipsoid(pts[a], cb.center, cb.semi_axes, cb.rotation) < 1).any()
                or (inside_ellipsoid(pts[b], ca.center, ca.semi_axes, ca.rotation) < 1).any()
            )
            gap = 0.0 if hit else float(cKDTree(pts[b]).query(pts[a])[0].min())
            out[f"{a}-{b}"] = {"intersect": hit, "gap_m": gap}
    return out
