"""Loft from a table of elliptic profiles: the catalogue's build_shell ("LOFT DA PROFILI").

The technique (parameters, the heart table in metres):
server/catalogue/techniques/profile-loft.toml; the table as published, in cm: HEART_PROFILE.

Each table row (z_norm, rx, ry, offset_x, bump_start_deg, bump_end_deg, bump_k) is one ring:
an ellipse of semi-axes rx, ry centred at (offset_x, 0) at height z_norm * total_height, with
an optional outward bump (the heart's right-ventricle bulge) of size bump_k * sin(pi t) over
the angular range [bump_start, bump_end] degrees (t goes 0 -> 1 across it), added along the
ring angle's direction, exactly as the catalogue's gen_profile. Table lengths (cm for the
heart) are multiplied by `unit` (0.1: 1 Blender unit = 10 cm, the catalogue's UNIT).

Beyond the catalogue: `rings_between` extra rings per table interval, interpolated by a
monotone cubic (PCHIP, Fritsch & Carlson, SIAM J. Numer. Anal. 17:238, 1980) in z of rx, ry,
offset_x and each vertex's bump displacement, so the shell is smooth (C1) yet never bulges
beyond the table (no overshoot; bump angle ranges do not interpolate, their displacements
do); and caps, so the shell is a closed manifold with outward normals: an end ring of
(near-)zero size collapses to one apex vertex with a triangle fan, any other end gets an
n-gon.
"""

from __future__ import annotations

import math

import numpy as np

from . import checks
from .errors import InvalidInput
from .mesh import MeshArrays

MIN_SEGMENTS = 3
MAX_SEGMENTS = 512
MAX_ROWS = 10_000
MAX_RINGS_BETWEEN = 1_000

#: The catalogue's heart table (build_shell docstring): apex, widest section with the right
#: ventricle bump over 180-340 deg, base. Units cm, total height 13 cm (an adult heart is
#: ~12 cm base to apex, ~8-9 cm wide, ~6 cm deep: Gray's Anatomy, 41st ed., ch. 57). Kept as
#: published (3 rows); use rings_between for a smooth shell. The same rows in metres:
#: server/catalogue/techniques/profile-loft.toml; recipes/heart.py keeps its own copy as
#: CATALOGUE_HEART_FRAMES_CM.
HEART_PROFILE: tuple[tuple[float, float, float, float, float, float, float], ...] = (
    (0.00, 0.6, 0.6, 0.0, 0.0, 0.0, 0.00),  # apex
    (0.54, 4.3, 3.1, -0.2, 180.0, 340.0, 0.43),  # widest section, right-ventricle bump
    (1.00, 1.0, 0.8, 0.0, 0.0, 0.0, 0.00),  # base
)
HEART_TOTAL_HEIGHT_CM = 13.0
HEART_SOURCE = "catalogue, LOFT DA PROFILI - build_shell: HEART_FRAMES, total_height=13.0 cm"


def _ring_angles(segments: int) -> np.ndarray:
    return 2.0 * math.pi * np.arange(segments) / segments


def _bump(angles: np.ndarray, start: float, end: float, k: float) -> np.ndarray:
    """Radial bump (segments,) of the catalogue: k sin(pi t) inside [start, end] degrees."""
    if k == 0.0 or start >= end:
        return np.zeros(len(angles))
    deg = np.degrees(angles) % 360.0
    inside = (deg >= start) & (deg <= end)
    t = (deg - start) / (end - start)
    return np.where(inside, k * np.sin(math.pi * t), 0.0)


def _check_bump(start: float, end: float, k: float, field: str) -> None:
    if k < 0.0:
        raise InvalidInput(f"{field}.bump_k", f"must be >= 0, got {k:g}")
    if k > 0.0 and not (0.0 <= start < end <= 360.0):
        raise InvalidInput(
            f"{field}.bump_start_deg",
            f"a bump needs 0 <= bump_start_deg < bump_end_deg <= 360, got {start:g}..{end:g}",
        )


def profile_ring(
    rx: float,
    ry: float,
    segments: int = 32,
    offset_x: float = 0.0,
    bump_start_deg: float = 0.0,
    bump_end_deg: float = 0.0,
    bump_k: float = 0.0,
) -> np.ndarray:
    """One ring (segments, 2): ellipse rx, ry (> 0) centred at (offset_x, 0), vertex i at
    angle 2 pi i / segments (counter-clockwise), plus the bump bump_k * sin(pi t) (>= 0, same
    units) along the angle's direction for angles in [bump_start_deg, bump_end_deg]."""
    k = checks.integer(segments, "segments", MIN_SEGMENTS, MAX_SEGMENTS)
    a = checks.number(rx, "rx", 0.0, lo_open=True)
    b = checks.number(ry, "ry", 0.0, lo_open=True)
    ox = checks.number(offset_x, "offset_x")
    bs = checks.number(bump_start_deg, "bump_start_deg")
    be = checks.number(bump_end_deg, "bump_end_deg")
    bk = checks.number(bump_k, "bump_k")
    _check_bump(bs, be, bk, "profile")
    ang = _ring_angles(k)
    bump = _bump(ang, bs, be, bk)
    c, s = np.cos(ang), np.sin(ang)
    return np.stack([(a + bump) * c + ox, (b + bump) * s], axis=1)


def pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Fritsch-Carlson derivatives (m, c) of monotone cubic interpolation through (x, y (m, c)).

    Interior: weighted harmonic mean of the adjacent secant slopes, 0 where they differ in
    sign (a local extremum stays flat, so no overshoot); ends: the three-point formula
    limited as in SciPy's PchipInterpolator. Two points: the secant (linear).
    """
    h = np.diff(x)[:, None]
    delta = np.diff(y, axis=0) / h
    m = len(x)
    d = np.zeros_like(y)
    if m == 2:
        d[:] = delta[0]
        return d
    w1 = 2.0 * h[1:] + h[:-1]
    w2 = h[1:] + 2.0 * h[:-1]
    same = (delta[:-1] * delta[1:]) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        hm = (w1 + w2) / (w1 / delta[:-1] + w2 / delta[1:])
    d[1:-1] = np.where(same, hm, 0.0)

    def edge(h0, h1, m0, m1):
        dd = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
        dd = np.where(np.sign(dd) != np.sign(m0), 0.0, dd)
        clip = (np.sign(m0) != np.sign(m1)) & (np.abs(dd) > np.abs(3.0 * m0))
        return np.where(clip, 3.0 * m0, dd)

    d[0] = edge(h[0], h[1], delta[0], delta[1])
    d[-1] = edge(h[-1], h[-2], delta[-1], delta[-2])
    return d


def pchip_eval(x: np.ndarray, y: np.ndarray, xq: np.ndarray) -> np.ndarray:
    """Monotone cubic interpolant of (x (m,), y (m, c)) at xq (q,) within [x0, x_-1] -> (q, c)."""
    d = pchip_slopes(x, y)
    i = np.clip(np.searchsorted(x, xq, side="right") - 1, 0, len(x) - 2)
    h = x[i + 1] - x[i]
    t = ((xq - x[i]) / h)[:, None]
    hh = h[:, None]
    t2, t3 = t * t, t * t * t
    return (
        (2 * t3 - 3 * t2 + 1) * y[i]
        + (t3 - 2 * t2 + t) * hh * d[i]
        + (-2 * t3 + 3 * t2) * y[i + 1]
        + (t3 - t2) * hh * d[i + 1]
    )


def _table(profiles: object) -> np.ndarray:
    try:
        arr = np.asarray(profiles, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInput("profiles", "must be rows of 7 numbers") from None
    if arr.ndim != 2 or arr.shape[1] != 7:
        raise InvalidInput(
            "profiles",
            "each row must be (z_norm, rx, ry, offset_x, bump_start_deg, bump_end_deg, "
            f"bump_k); got shape {arr.shape}",
        )
    if not (2 <= len(arr) <= MAX_ROWS):
        raise InvalidInput("profiles", f"needs 2..{MAX_ROWS} rows, got {len(arr)}")
    names = ("z_norm", "rx", "ry", "offset_x", "bump_start_deg", "bump_end_deg", "bump_k")
    bad = ~np.isfinite(arr)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise InvalidInput(f"profiles[{i}].{names[j]}", "must be a finite number")
    for i, row in enumerate(arr):
        z, rx, ry = row[:3]
        if not 0.0 <= z <= 1.0:
            raise InvalidInput(f"profiles[{i}].z_norm", f"must be in [0, 1], got {z:g}")
        if i and z <= arr[i - 1, 0]:
            raise InvalidInput(
                f"profiles[{i}].z_norm",
                f"rows must be sorted by strictly increasing z_norm ({arr[i - 1, 0]:g} then {z:g})",
            )
        if rx <= 0.0:
            raise InvalidInput(f"profiles[{i}].rx", f"must be > 0, got {rx:g}")
        if ry <= 0.0:
            raise InvalidInput(f"profiles[{i}].ry", f"must be > 0, got {ry:g}")
        _check_bump(row[4], row[5], row[6], f"profiles[{i}]")
    return arr


def build_shell(
    profiles: object,
    total_height: float,
    unit: float = 0.1,
    segments: int = 32,
    rings_between: int = 0,
    cap_apex: bool = True,
    cap_base: bool = True,
    apex_tolerance: float = 1e-3,
    max_vertices: int | None = None,
) -> MeshArrays:
    """Loft a shell through a profile table (catalogue build_shell) -> MeshArrays.

    profiles:      rows (z_norm, rx, ry, offset_x, bump_start_deg, bump_end_deg, bump_k),
                   z_norm in [0, 1] strictly increasing, rx, ry > 0, bump_k >= 0 (table
                   units, e.g. cm); at least 2 rows.
    total_height:  height of z_norm = 1, table units, > 0.
    unit:          model units per table unit (> 0); 0.1 = the catalogue's UNIT.
    segments:      vertices per ring, 3..512.
    rings_between: extra rings per table interval (PCHIP-interpolated), 0..1000.
    cap_apex, cap_base: close the first / last ring (n-gon, or a single apex vertex when the
                   ring is tiny), making the shell a closed manifold with outward normals.
    apex_tolerance: an end ring whose largest radius is below this fraction of the largest
                   radius of the shell collapses to one vertex at its centre.
    Returns MeshArrays: quads between rings, n-gon caps or triangle fans at collapsed ends;
    ring 0 at z = 0 (z_norm = 0 row first), counter-clockwise seen from +Z.
    """
    tab = _table(profiles)
    h = checks.number(total_height, "total_height", 0.0, lo_open=True)
    u = checks.number(unit, "unit", 0.0, lo_open=True)
    k = checks.integer(segments, "segments", MIN_SEGMENTS, MAX_SEGMENTS)
    extra = checks.integer(rings_between, "rings_between", 0, MAX_RINGS_BETWEEN)
    tol = checks.number(apex_tolerance, "apex_tolerance", 0.0, 0.5)
    rows = len(tab)
    n_rings = rows + (rows - 1) * extra
    checks.vertex_cap(n_rings * k, max_vertices)

    ang = _ring_angles(k)
    bumps = np.stack([_bump(ang, r[4], r[5], r[6]) for r in tab])  # (rows, k), few rows
    # Interpolated quantities per row: rx, ry, offset_x, then the k bump displacements.
    data = np.hstack([tab[:, 1:4], bumps])
    zq = np.concatenate(
        [np.linspace(tab[i, 0], tab[i + 1, 0], extra + 2)[:-1] for i in range(rows - 1)]
        + [tab[-1:, 0]]
    )
    vals = pchip_eval(tab[:, 0], data, zq) if extra else data
    rx, ry, ox = vals[:, 0], vals[:, 1], vals[:, 2]
    bump = np.maximum(vals[:, 3:], 0.0)
    c, s = np.cos(ang), np.sin(ang)
    x = ((rx[:, None] + bump) * c[None, :] + ox[:, None]) * u
    y = ((ry[:, None] + bump) * s[None, :]) * u
    z = np.broadcast_to((zq * h * u)[:, None], x.shape)
    rings = np.stack([x, y, z], axis=-1)  # (n_rings, k, 3)

    size = np.maximum(rx, ry) + bump.max(axis=1)
    small = size <= tol * size.max()
    if small[1:-1].any():
        i = int(np.argmax(small[1:-1])) + 1
        raise InvalidInput("profiles", f"ring {i} is degenerate (radius ~0) inside the shell")
    collapse_first = bool(cap_apex and small[0])
    collapse_last = bool(cap_base and small[-1])

    verts = [rings.reshape(-1, 3)]
    n_ring_verts = n_rings * k
    ri = np.arange(n_rings - 1)[:, None]
    j = np.arange(k)[None, :]
    j1 = (j + 1) % k
    # Side quads: ring i j, ring i j+1, ring i+1 j+1, ring i+1 j (outward; see module doc).
    quads = np.stack([ri * k + j, ri * k + j1, (ri + 1) * k + j1, (ri + 1) * k + j], -1)
    first_band, last_band = 0, n_rings - 2
    faces: list[np.ndarray] = []
    sizes: list[np.ndarray] = []
    keep = np.ones(n_rings - 1, bool)
    centre_of = {}
    if collapse_first:
        keep[first_band] = False
        centre_of["first"] = n_ring_verts + len(verts) - 1
        verts.append(np.array([[ox[0] * u, 0.0, zq[0] * h * u]]))
    if collapse_last:
        keep[last_band] = False
        centre_of["last"] = n_ring_verts + sum(len(v) for v in verts[1:])
        verts.append(np.array([[ox[-1] * u, 0.0, zq[-1] * h * u]]))
    body = quads[keep].reshape(-1, 4)
    faces.append(body.ravel())
    sizes.append(np.full(len(body), 4))
    jj = np.arange(k)
    jn = (jj + 1) % k
    if collapse_first:
        # The apex replaces ring 0: triangles (apex, ring 1 j+1, ring 1 j) face outward.
        tri = np.stack([np.full(k, centre_of["first"]), k + jn, k + jj], 1)
        faces.append(tri.ravel())
        sizes.append(np.full(k, 3))
    elif cap_apex:
        faces.append(jj[::-1])  # facing -Z
        sizes.append(np.array([k]))
    if collapse_last:
        base = (n_rings - 2) * k
        tri = np.stack([base + jj, base + jn, np.full(k, centre_of["last"])], 1)
        faces.append(tri.ravel())
        sizes.append(np.full(k, 3))
    elif cap_base:
        faces.append((n_rings - 1) * k + jj)  # facing +Z
        sizes.append(np.array([k]))
    all_sizes = np.concatenate(sizes)
    mesh = MeshArrays(
        vertices=np.vstack(verts),
        corner_verts=np.concatenate(faces),
        face_starts=np.concatenate([[0], np.cumsum(all_sizes)[:-1]]),
        face_sizes=all_sizes,
    )
    return _drop_unused(mesh)


def _drop_unused(mesh: MeshArrays) -> MeshArrays:
    """Remove vertices no face uses (a collapsed ring's) and renumber the corners."""
    used = np.zeros(mesh.n_vertices, bool)
    used[mesh.corner_verts] = True
    if used.all():
        return mesh
    new_index = np.cumsum(used) - 1
    return MeshArrays(
        vertices=mesh.vertices[used],
        corner_verts=new_index[mesh.corner_verts],
        face_starts=mesh.face_starts,
        face_sizes=mesh.face_sizes,
    )
