"""The catalogue's heart as data (one unit system: metres) and the checks that place its chambers.

The technique: server/catalogue/techniques/anatomical-heart.toml and profile-loft.toml; the
catalogue's own tables as it writes them are CATALOGUE_HEART_FRAMES_CM and CATALOGUE_CHAMBERS
below; the adult preset against published ranges: docs/anatomy.md.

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
  6.2 cm; wall >= 7 mm everywhere (7.0 mm at its thinnest, certified lower bound), i.e.
  inside the ASE 6-10 mm range.
* RV, catalogue (-0.02, 0.015, 0.04), (0.016, 0.012, 0.038): reaches z = 0.002 (apex) and is
  within 3 mm of the LV (no room for a septum). Changed to centre (-0.022, 0.008, 0.050),
  semi-axes (0.009, 0.011, 0.028): septum 5.3 mm to the LV (ASE septum 6-10 mm; our ellipsoid
  gap is its thinnest point), free wall >= 3.5 mm (ASE <= 5 mm).
* LA, catalogue (0.01, -0.01, 0.085), (0.017, 0.013, 0.016): overlaps the LV (their catalogue
  ellipsoids intersect) and the RA. Changed to centre (0.013, -0.008, 0.097), semi-axes
  (0.014, 0.012, 0.014): wall >= 4 mm, 5 mm above the LV (the mitral plane).
* RA, catalogue (-0.02, -0.01, 0.085), (0.018, 0.015, 0.021): overlaps the LA. Changed to
  centre (-0.017, -0.006, 0.097), semi-axes (0.013, 0.013, 0.016): wall >= 4 mm, 3.1 mm
  interatrial septum (the thinnest septum, as in real hearts).
  The atria are small against ASE volumes (LA 9.9 ml, RA 11.3 ml here): the catalogue's base
  narrows to a 2 cm vessel stump, which leaves little room above the ventricles.

WALLS AND SEPTA are certified lower bounds: :func:`surface_minimum` (branch and bound over
the analytic chamber surface with a proven covering radius per patch) and :func:`ellipsoid_gap`
(the exact distance of two ellipsoids by separating-plane duality). Before issue 13 they were
minima over 642 samples, i.e. upper bounds (septa 3.36 and 5.52 mm where the truth is 3.08 and
5.33 mm).

ADULT preset (:func:`heart_preset` "adult", ADULT_*): a 17.2 cm shell (wider base for the atria)
with LV 133, RV 139, LA 71, RA 68 ml, LV wall >= 8.5 mm, septum 7.2 mm, RV wall >= 3.2 mm:
inside Hudsmith et al., J Cardiovasc Magn Reson 7:775, 2005 (SSFP CMR, mean +/- 2 SD, both sexes)
and the ASE walls above; docs/anatomy.md has every figure beside its table.

The atria and ventricles are kept disjoint (no chamber intersects another): the valves and
septa are real walls of fibrous tissue/myocardium, and a boolean of two touching cutters
would merge the cavities. Pass overlapping chambers through HeartSpec overrides if wanted.
"""

from __future__ import annotations

import math
from collections.abc import Callable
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


def _rounded_profile(
    r_apex: float = 0.006,
    widest: tuple[float, float] = (0.043, 0.031),
    top: tuple[float, float] = (0.010, 0.008),
    offset: float = -0.002,
    bump: float = 0.0043,
) -> tuple[tuple[float, ...], ...]:
    """The shell table in metres: 3 rows (apex ring r_apex, widest ring at 54 % of the height,
    top ring) plus rounded intermediate rows; the defaults are the catalogue's rows."""
    (rx_m, ry_m), (rx_b, ry_b) = widest, top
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
                offset * (1 - t),
                0,
                0,
                0,
            )
        )
    rows.append((0.54, rx_m, ry_m, offset, 180, 340, bump))
    above = (0.63, 0.72, 0.80, 0.87, 0.92, 0.96, 0.985)
    for z in above:
        u = (z - z_max) / (1.0 - z_max)  # 0 at the widest row, 1 at the base
        f = math.sqrt(max(0.0, 1.0 - u * u))
        rows.append(
            (z, rx_b + (rx_m - rx_b) * f, ry_b + (ry_m - ry_b) * f, offset * (1 - u), 0, 0, 0)
        )
    rows.append((1.00, rx_b, ry_b, 0.0, 0, 0, 0))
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


#: The adult preset (see the module docstring, ADULT): height (m), shell table (m), chambers.
ADULT_HEART_HEIGHT = 0.172
ADULT_SHELL_PROFILE = _rounded_profile(0.018, (0.066, 0.050), (0.047, 0.038), -0.005, 0.0)
ADULT_CHAMBERS: dict[str, Chamber] = {
    "LV": Chamber("LV", (0.022, -0.002, 0.061), (0.026, 0.026, 0.047)),
    "RV": Chamber("RV", (-0.034, 0.003, 0.065), (0.023, 0.030, 0.048)),
    "LA": Chamber("LA", (0.025, -0.004, 0.139), (0.026, 0.025, 0.026)),
    "RA": Chamber("RA", (-0.031, -0.002, 0.142), (0.025, 0.027, 0.024)),
}

#: Preset names for build_heart; "schematic" is the catalogue's heart (the default).
HEART_PRESETS = ("schematic", "adult")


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


def heart_preset(name: str = "schematic") -> HeartSpec:
    """The HeartSpec of a preset: "schematic" (HeartSpec(), the catalogue's heart) or "adult"
    (ADULT_*: chamber volumes and walls within adult reference ranges, docs/anatomy.md)."""
    if name == "schematic":
        return HeartSpec()
    if name == "adult":
        return HeartSpec(ADULT_SHELL_PROFILE, ADULT_HEART_HEIGHT, 64, dict(ADULT_CHAMBERS))
    raise InvalidInput("preset", f"must be one of {', '.join(HEART_PRESETS)}, got {name!r}")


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


#: Default certified tolerance of the wall bounds (m): the reported minimum is at most this
#: far below the smallest value actually attained on the chamber surface.
WALL_TOLERANCE = 2e-5


def surface_minimum(
    chamber: Chamber,
    f: Callable[[np.ndarray], np.ndarray],
    tol: float = WALL_TOLERANCE,
    subdivisions: int = 3,
    max_levels: int = 16,
) -> dict[str, Any]:
    """A certified lower bound of min f over the chamber's analytic ellipsoid surface.

    f: points (m, 3) -> values (m,), 1-Lipschitz in the point (|f(x) - f(y)| <= |x - y|):
    a distance to a set, or a signed distance to a closed surface, is.

    Why the result is a lower bound. The surface is x(u) = c + R S u, u on the unit sphere.
    The icosphere's flat triangles radially project onto spherical triangles that tile the
    sphere (and each split into 4 by normalized edge midpoints tiles its parent). For u in
    the spherical triangle of flat triangle (a, b, c), its radial projection p lies in the flat
    triangle with |u - p| <= 1 - d (d: the distance of the triangle's plane from the origin),
    so |x(u) - x(p)| <= s_max (1 - d). x(p) lies in the image triangle X_a X_b X_c; for any
    point y of a triangle and any point o, min_k |y - X_k|^2 <= sum_k w_k |y - X_k|^2 =
    sum_k w_k |X_k - o|^2 - |y - o|^2 <= max_k |X_k - o|^2 (barycentric weights w), so with o
    the centroid y is within r = max_k |X_k - o| of a vertex. Hence every surface point of the
    patch is within h = s_max (1 - d) + r of a vertex X_k, and by the Lipschitz property
    f >= min_k f(X_k) - h on the whole patch. The minimum over all patches of that bound is
    <= the true minimum. Patches whose bound is below the best value found minus tol are
    split (branch and bound) until none is, or max_levels is reached (the bound stays valid
    either way, only less tight).

    Returns {lower (the certified bound), upper (the smallest value attained at a surface
    point: lower <= true min <= upper), at (3,) that point, evaluations, samples (the level-0
    values, (10*4**s + 2,))}.
    """
    U, F = icosphere(subdivisions)
    R = rotation_matrix(chamber.rotation)
    S = np.asarray(chamber.semi_axes, np.float64)
    c = np.asarray(chamber.center, np.float64)
    s_max = float(S.max())

    def world(u: np.ndarray) -> np.ndarray:
        return c + (u * S) @ R.T

    X0 = world(U)
    v0 = np.asarray(f(X0), np.float64)
    j = int(np.argmin(v0))
    best, at, evals = float(v0[j]), X0[j], len(X0)
    A, B, C = U[F[:, 0]], U[F[:, 1]], U[F[:, 2]]
    fa, fb, fc = v0[F[:, 0]], v0[F[:, 1]], v0[F[:, 2]]
    done = math.inf
    for level in range(max_levels + 1):
        n = np.cross(B - A, C - A)
        d = np.abs(np.einsum("ij,ij->i", n, A)) / np.linalg.norm(n, axis=1)
        XA, XB, XC = world(A), world(B), world(C)
        g = (XA + XB + XC) / 3.0
        r = np.sqrt(np.max([((X - g) ** 2).sum(1) for X in (XA, XB, XC)], axis=0))
        low = np.minimum(np.minimum(fa, fb), fc) - (s_max * (1.0 - d) + r)
        split = low < best - tol
        if not split.any() or level == max_levels:
            break
        if (~split).any():
            done = min(done, float(low[~split].min()))
        A, B, C, fa, fb, fc = A[split], B[split], C[split], fa[split], fb[split], fc[split]
        mids = [
            (P + Q) / np.linalg.norm(P + Q, axis=1)[:, None] for P, Q in ((A, B), (B, C), (C, A))
        ]
        Xm = world(np.concatenate(mids))
        vm = np.asarray(f(Xm), np.float64)
        evals += len(Xm)
        jm = int(np.argmin(vm))
        if vm[jm] < best:
            best, at = float(vm[jm]), Xm[jm]
        m = len(A)
        fab, fbc, fca = vm[:m], vm[m : 2 * m], vm[2 * m :]
        Mab, Mbc, Mca = mids
        A, B, C = (
            np.concatenate([A, Mab, Mca, Mab]),
            np.concatenate([Mab, B, Mbc, Mbc]),
            np.concatenate([Mca, Mbc, C, Mca]),
        )
        fa, fb, fc = (
            np.concatenate([fa, fab, fca, fab]),
            np.concatenate([fab, fb, fbc, fbc]),
            np.concatenate([fca, fbc, fc, fca]),
        )
    lower = min(done, float(low.min()))
    return {"lower": lower, "upper": best, "at": np.asarray(at).tolist(), "evaluations": evals,
            "samples": v0}  # fmt: skip


def chambers_inside(
    shell: MeshArrays,
    chambers: dict[str, Chamber] | None = None,
    min_wall: float | dict[str, float] | None = None,
    subdivisions: int = 3,
    tol: float = WALL_TOLERANCE,
    signed_distance: Callable[[np.ndarray], np.ndarray] | None = None,
) -> dict[str, dict[str, Any]]:
    """Whether each chamber lies inside the closed shell with at least min_wall of wall.

    shell: a closed, outward-oriented mesh (metres). chambers: name -> Chamber (default
    HEART_CHAMBERS). min_wall: metres, one value or per name (default MIN_WALL; 0.002 for
    names not in it). subdivisions: the starting samples on each chamber surface (3: 642).
    tol: how far (m) the reported wall may lie below the thinnest wall actually found.
    signed_distance: points (m, 3) -> signed distance to the shell (positive inside); default
    the exact point-to-triangle distance (recipes.meshops.point_mesh_distance), signed by the
    generalized winding number (robust point-in-closed-mesh).

    Method: the wall is min over the analytic ellipsoid surface of the signed distance to the
    shell, a 1-Lipschitz function; :func:`surface_minimum` gives a certified lower bound of it
    (its docstring proves why). So min_wall_m is never above the true thinnest wall, and at
    most tol below the thinnest wall found at an actual surface point (min_wall_upper_m).

    Returns per chamber: {inside (proven: min_wall_m > 0), outside_fraction (of the starting
    samples), min_wall_m (the lower bound; negative: the chamber breaks through, as deep as
    that), min_wall_upper_m, min_wall_required_m, ok (inside and min_wall_m >= required),
    thinnest_at (3,) where the thinnest wall was found, volume_ml (analytic)}.
    """
    chambers = HEART_CHAMBERS if chambers is None else chambers
    sd = signed_distance
    if sd is None:
        F, _ = triangulate(shell)
        V = shell.vertices.astype(np.float64)

        known: list[np.ndarray] = []  # (k, 4): point, signed distance

        def winding_signed(P: np.ndarray) -> np.ndarray:
            # A point within |s| of a point of known signed distance s lies in a ball free
            # of the surface, so on the same side; only the others need a winding number.
            d = point_mesh_distance(P, V, F)
            sign = np.zeros(len(P))
            if known:
                K = np.concatenate(known)
                dist, j = cKDTree(K[:, :3]).query(P)
                same = dist < np.abs(K[j, 3])
                sign[same] = np.sign(K[j[same], 3])
            todo = sign == 0
            if todo.any():
                sign[todo] = np.where(winding_numbers(P[todo], V, F) > 0.5, 1.0, -1.0)
            out = sign * d
            known.append(np.c_[P, out])
            return out

        sd = winding_signed

    out: dict[str, dict[str, Any]] = {}
    for name, ch in chambers.items():
        if isinstance(min_wall, dict):
            need = float(min_wall.get(name, MIN_WALL.get(name, 0.002)))
        elif min_wall is None:
            need = MIN_WALL.get(name, 0.002)
        else:
            need = checks.number(min_wall, "min_wall", 0)
        m = surface_minimum(ch, sd, tol, subdivisions)
        inside = m["lower"] > 0
        out[name] = {
            "inside": bool(inside),
            "outside_fraction": float((m["samples"] <= 0).mean()),
            "min_wall_m": m["lower"],
            "min_wall_upper_m": m["upper"],
            "min_wall_required_m": need,
            "ok": bool(inside and m["lower"] >= need),
            "thinnest_at": m["at"],
            "volume_ml": ch.volume() * 1e6,
        }
    return out


def _support(c: np.ndarray, M: np.ndarray, n: np.ndarray) -> tuple[float, np.ndarray]:
    """Support function h(n) = max over the ellipsoid {c + M u, |u| <= 1} of n.x, and the
    surface point attaining it."""
    w = M.T @ n
    k = float(np.linalg.norm(w))
    return float(n @ c) + k, c + M @ (w / k)


def ellipsoid_gap(a: Chamber, b: Chamber) -> dict[str, Any]:
    """The exact distance between two ellipsoids, as a certified bracket.

    For convex bodies A, B, dist(A, B) = max over unit n of g(n) = min_B n.y - max_A n.x
    (separating-hyperplane duality), and g(n) <= dist for EVERY unit n (a slab of width g(n)
    separates them). For an ellipsoid {c + M u, |u| <= 1}, max n.x = n.c + |M^T n| exactly.
    g is concave on the unit ball (minus two support functions), so the maximization is a
    convex problem: BFGS from the centre line finds the optimum, and whatever n it returns,
    lower = g(n) is a proven lower bound. upper = |q - p| for the support points p in A, q in
    B of that n (real surface points: an upper bound); at the optimum both are equal.
    lower <= 0 means the ellipsoids meet (no separating direction).

    Returns {lower, upper, p (3,), q (3,), n (3,)} in metres.
    """
    from scipy.optimize import minimize

    ca, cb = np.asarray(a.center, np.float64), np.asarray(b.center, np.float64)
    Ma = rotation_matrix(a.rotation) * np.asarray(a.semi_axes, np.float64)
    Mb = rotation_matrix(b.rotation) * np.asarray(b.semi_axes, np.float64)

    def g(n: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        ha, p = _support(ca, Ma, n)
        hb, q = _support(cb, Mb, -n)
        return -hb - ha, p, q

    def obj(v: np.ndarray) -> tuple[float, np.ndarray]:
        r = float(np.linalg.norm(v))
        val, p, q = g(v / r)  # g(v) = r g(v / r); grad g(v) = q - p
        grad = (q - p) / r - val * v / r**2
        return -val, -grad

    v0 = cb - ca
    if not np.linalg.norm(v0) > 0:
        v0 = np.array([1.0, 0.0, 0.0])
    v0 = v0 / np.linalg.norm(v0)
    res = minimize(obj, v0, jac=True, method="BFGS", options={"gtol": 1e-14, "maxiter": 500})
    best = v0 if -res.fun < g(v0)[0] else res.x
    n = best / np.linalg.norm(best)
    lower, p, q = g(n)
    return {"lower": float(lower), "upper": float(np.linalg.norm(q - p)), "p": p.tolist(),
            "q": q.tolist(), "n": n.tolist()}  # fmt: skip


def chamber_overlaps(
    chambers: dict[str, Chamber] | None = None, subdivisions: int = 4
) -> dict[str, dict[str, Any]]:
    """Pairwise relation of the chambers: {"A-B": {intersect, gap_m, gap_upper_m}}.

    gap_m: a certified lower bound of the exact distance between the two analytic
    ellipsoids (:func:`ellipsoid_gap`: separating-hyperplane duality, never above the true
    septum; equal to it at the optimum, within ~1e-12 m in practice); gap_upper_m: the
    distance between two actual surface points (lower <= true gap <= upper); 0 for both when
    intersecting. intersect: no separating plane exists (gap lower bound <= 0), or some
    surface sample (subdivisions) of one lies strictly inside the other (exact implicit test).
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
            gap = ellipsoid_gap(ca, cb)
            meet = hit or gap["lower"] <= 0
            out[f"{a}-{b}"] = {
                "intersect": meet,
                "gap_m": 0.0 if meet else gap["lower"],
                "gap_upper_m": 0.0 if meet else gap["upper"],
            }
    return out
