"""build_shell loft: rings against the catalogue's gen_profile, closed manifolds with
outward normals, volumes against closed forms, apex collapse, PCHIP without overshoot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipes import loft
from recipes.errors import InvalidInput
from recipes.measure import mesh_stats

from .meshcheck import is_watertight, signed_volume


def gen_profile_reference(rx, ry, segments, offset_x, bs, be, bk):
    """The catalogue's gen_profile, point by point."""
    pts = []
    for i in range(segments):
        angle = 2 * math.pi * i / segments
        deg = math.degrees(angle) % 360
        x = rx * math.cos(angle)
        y = ry * math.sin(angle)
        if bk > 0 and bs < be and bs <= deg <= be:
            t = (deg - bs) / (be - bs)
            b = bk * math.sin(math.pi * t)
            x += b * math.cos(angle)
            y += b * math.sin(angle)
        pts.append((x + offset_x, y))
    return np.array(pts)


def polygon_area(k, r):
    return 0.5 * k * r * r * math.sin(2 * math.pi / k)


def test_profile_ring_matches_the_catalogue_gen_profile():
    for args in [
        (4.3, 3.1, 32, -0.2, 180, 340, 0.43),
        (1.0, 0.8, 17, 0.0, 0, 0, 0.0),
        (2.0, 1.0, 64, 0.5, 10, 100, 0.7),
    ]:
        ring = loft.profile_ring(*args)
        assert np.allclose(ring, gen_profile_reference(*args), atol=1e-14)


def test_plain_ring_is_an_ellipse():
    ring = loft.profile_ring(3.0, 2.0, 40, offset_x=1.0)
    assert np.allclose(((ring[:, 0] - 1) / 3) ** 2 + (ring[:, 1] / 2) ** 2, 1.0)


def test_heart_shell_is_a_closed_manifold_with_outward_normals():
    m = loft.build_shell(loft.HEART_PROFILE, loft.HEART_TOTAL_HEIGHT_CM, rings_between=6)
    st = mesh_stats(m)
    assert st["watertight"] and st["is_manifold"]
    assert st["volume"] > 0
    assert is_watertight(m) and signed_volume(m) == pytest.approx(st["volume"], rel=1e-9)
    assert st["dimensions"][2] == pytest.approx(1.3, rel=1e-6)  # 13 cm at UNIT 0.1


def test_constant_profile_gives_the_prism_volume():
    k = 24
    m = loft.build_shell(
        [(0, 2, 2, 0, 0, 0, 0), (1, 2, 2, 0, 0, 0, 0)], 5.0, unit=1.0, segments=k, rings_between=3
    )
    assert mesh_stats(m)["volume"] == pytest.approx(polygon_area(k, 2) * 5, rel=1e-6)


def test_linear_taper_gives_the_frustum_volume():
    # Two rows: PCHIP is the secant, every ring is similar: V = h/3 (A0 + A1 + sqrt(A0 A1)).
    k = 32
    m = loft.build_shell(
        [(0, 1, 1, 0, 0, 0, 0), (1, 3, 3, 0, 0, 0, 0)], 4.0, unit=1.0, segments=k, rings_between=5
    )
    a0, a1 = polygon_area(k, 1), polygon_area(k, 3)
    expect = 4.0 / 3 * (a0 + a1 + math.sqrt(a0 * a1))
    assert mesh_stats(m)["volume"] == pytest.approx(expect, rel=1e-6)


def test_tiny_apex_ring_collapses_to_one_vertex_and_stays_closed():
    rows = [(0, 1e-7, 1e-7, 0, 0, 0, 0), (0.5, 2, 1.5, 0.3, 0, 0, 0), (1, 1e-7, 1e-7, 0, 0, 0, 0)]
    m = loft.build_shell(rows, 10.0, unit=1.0, segments=20, rings_between=4)
    st = mesh_stats(m)
    assert st["watertight"] and st["volume"] > 0 and st["non_manifold_vertices"] == 0
    assert st["vertices"] == (3 + 2 * 4 - 2) * 20 + 2  # two end rings became apexes
    assert (m.face_sizes == 3).sum() == 40


def test_open_ends_leave_boundaries_when_caps_are_off():
    m = loft.build_shell(loft.HEART_PROFILE, 13.0, segments=16, cap_apex=False, cap_base=False)
    st = mesh_stats(m)
    assert st["boundary_edges"] == 32 and not st["watertight"]


def test_interpolated_rings_pass_through_the_table_without_overshoot():
    k = 36
    rows = np.array(loft.HEART_PROFILE)
    m = loft.build_shell(rows, 13.0, unit=1.0, segments=k, rings_between=9)
    v = m.vertices.astype(float).reshape(-1, k, 3)
    z = v[:, 0, 2] / 13.0
    for row in rows:
        i = int(np.argmin(np.abs(z - row[0])))
        ring = loft.profile_ring(row[1], row[2], k, row[3], row[4], row[5], row[6])
        assert np.allclose(v[i, :, :2], ring, atol=1e-5)
    # Monotone cubic: no ring is wider than the widest table row.
    widest = loft.profile_ring(*rows[1, 1:3], k, *rows[1, 3:])
    assert np.abs(v[:, :, 0]).max() <= np.abs(widest[:, 0]).max() + 1e-5


def test_pchip_matches_scipy():
    from scipy.interpolate import PchipInterpolator

    rng = np.random.default_rng(2)
    x = np.sort(rng.uniform(0, 1, 8))
    y = rng.normal(size=(8, 3))
    xq = np.linspace(x[0], x[-1], 200)
    assert np.allclose(loft.pchip_eval(x, y, xq), PchipInterpolator(x, y)(xq), atol=1e-12)


def test_bad_tables_name_the_row_and_field():
    good = list(loft.HEART_PROFILE)
    with pytest.raises(InvalidInput, match=r"profiles\[1\].rx"):
        loft.build_shell([good[0], (0.5, 0.0, 1, 0, 0, 0, 0), good[2]], 13)
    with pytest.raises(InvalidInput, match=r"profiles\[2\].z_norm"):
        loft.build_shell([good[0], good[1], (0.3, 1, 1, 0, 0, 0, 0)], 13)
    with pytest.raises(InvalidInput, match=r"profiles\[0\].z_norm"):
        loft.build_shell([(-0.1, 1, 1, 0, 0, 0, 0), good[2]], 13)
    with pytest.raises(InvalidInput, match=r"profiles\[1\].bump_start_deg"):
        loft.build_shell([good[0], (0.5, 2, 2, 0, 300, 200, 0.4), good[2]], 13)
    with pytest.raises(InvalidInput, match=r"profiles\[1\].bump_k"):
        loft.build_shell([good[0], (0.5, 2, 2, 0, 0, 90, -0.4), good[2]], 13)
    with pytest.raises(InvalidInput, match="profiles"):
        loft.build_shell([good[0]], 13)
    with pytest.raises(InvalidInput, match="total_height"):
        loft.build_shell(good, 0)
    with pytest.raises(InvalidInput, match="segments"):
        loft.build_shell(good, 13, segments=2)
    with pytest.raises(InvalidInput, match="profiles"):
        loft.build_shell([good[0], (0.5, 1e-9, 1e-9, 0, 0, 0, 0), good[2]], 13)
