"""The heart data (recipes.heart): chambers inside the lofted myocardium, disjoint chambers."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from recipes.errors import InvalidInput
from recipes.heart import (
    CATALOGUE_CHAMBERS,
    HEART_CHAMBERS,
    HEART_HEIGHT,
    HEART_SHELL_PROFILE,
    HeartSpec,
    chamber_overlaps,
    chambers_inside,
)
from recipes.measure import mesh_stats
from recipes.mesh import MeshArrays


def simple_loft(profile, total_height: float, segments: int = 64) -> MeshArrays:
    """A closed loft for the test: the catalogue's gen_profile rings (ellipse + sine bump),
    quads between rings split in two triangles, apex and base closed by fans to the rings'
    centres. Counter-clockwise seen from outside."""
    ang = 2 * np.pi * np.arange(segments) / segments
    deg = np.degrees(ang) % 360
    rings = []
    for zn, rx, ry, ox, bs, be, bk in profile:
        x, y = rx * np.cos(ang), ry * np.sin(ang)
        if bk > 0 and bs < be:
            t = (deg - bs) / (be - bs)
            b = np.where((deg >= bs) & (deg <= be), bk * np.sin(np.pi * t), 0.0)
            x, y = x + b * np.cos(ang), y + b * np.sin(ang)
        rings.append(np.c_[x + ox, y, np.full(segments, zn * total_height)])
    V = np.concatenate(rings)
    S, R = segments, len(rings)
    j = np.arange(S)
    j1 = (j + 1) % S
    r = np.arange(R - 1)[:, None]
    a, b, c, d = (
        (r * S + j).ravel(),
        (r * S + j1).ravel(),
        ((r + 1) * S + j1).ravel(),
        ((r + 1) * S + j).ravel(),
    )
    apex, base = len(V), len(V) + 1
    V = np.concatenate(
        [V, [[*rings[0][:, :2].mean(0), 0.0]], [[*rings[-1][:, :2].mean(0), total_height]]]
    )
    tris = np.concatenate(
        [
            np.c_[a, b, c],
            np.c_[a, c, d],
            np.c_[np.full(S, apex), j1, j],
            np.c_[np.full(S, base), (R - 1) * S + j, (R - 1) * S + j1],
        ]
    )
    return MeshArrays.from_faces(V, tris)


@pytest.fixture(scope="module")
def shell():
    m = simple_loft(HEART_SHELL_PROFILE, HEART_HEIGHT)
    st = mesh_stats(m)
    assert st["watertight"] and st["volume"] > 0
    return m


def test_units_are_metres(shell):
    st = mesh_stats(shell)
    w, d, h = st["dimensions"]
    assert np.isclose(h, 0.13)
    assert 0.080 < w < 0.095 and 0.058 < d < 0.070  # Gray's: 8-9 cm wide, ~6 cm deep
    for ch in HEART_CHAMBERS.values():
        assert max(ch.semi_axes) < 0.05 and 0 < ch.center[2] < 0.13


def test_chambers_inside_own_loft(shell):
    report = chambers_inside(shell)
    for name, r in report.items():
        assert r["inside"], name
        assert r["min_wall_m"] > 0.002, (name, r)
        assert r["ok"], (name, r)
    assert report["LV"]["min_wall_m"] >= 0.006  # LV myocardium, thinnest at the apex
    assert report["RV"]["min_wall_m"] >= 0.003  # RV free wall


@pytest.mark.skipif(
    importlib.util.find_spec("recipes.loft") is None,
    reason="recipes.loft (build_shell) is not written yet; the own-loft test covers the check",
)
def test_chambers_inside_build_shell():
    from recipes.loft import build_shell

    shell = build_shell(HEART_SHELL_PROFILE, total_height=HEART_HEIGHT, unit=1.0, segments=64)
    st = mesh_stats(shell)
    assert st["watertight"], "build_shell with caps must give a closed shell"
    for name, r in chambers_inside(shell).items():
        assert r["inside"] and r["min_wall_m"] > 0.002, (name, r)


def test_catalogue_chambers_break_through(shell):
    """Why the table was changed: taken as written, LV and RV pierce the shell."""
    report = chambers_inside(shell, CATALOGUE_CHAMBERS, subdivisions=2)
    assert not report["LV"]["inside"] and report["LV"]["min_wall_m"] < -0.005
    assert not report["RV"]["inside"]
    cat = chamber_overlaps(CATALOGUE_CHAMBERS)
    assert cat["LV-LA"]["intersect"] and cat["LA-RA"]["intersect"]


def test_chambers_disjoint_with_septa():
    ov = chamber_overlaps()
    assert not any(v["intersect"] for v in ov.values()), ov
    assert ov["LV-RV"]["gap_m"] >= 0.005  # interventricular septum
    assert ov["LA-RA"]["gap_m"] >= 0.002  # interatrial septum
    assert ov["LV-LA"]["gap_m"] >= 0.002 and ov["RV-RA"]["gap_m"] >= 0.002  # AV planes


def test_wall_measurement_detects_breakthrough(shell):
    spec = HeartSpec().with_overrides(chambers={"LV": {"semi_axes": (0.05, 0.016, 0.031)}})
    r = chambers_inside(shell, spec.chambers, subdivisions=2)["LV"]
    assert not r["inside"] and not r["ok"] and r["min_wall_m"] < 0
    assert 0 < r["outside_fraction"] < 1


def test_spec_overrides_validate():
    spec = HeartSpec().with_overrides(
        segments=32, chambers={"RA": {"center": (-0.017, -0.006, 0.095)}}
    )
    assert spec.segments == 32 and spec.chambers["RA"].center[2] == 0.095
    assert spec.chambers["RA"].semi_axes == HEART_CHAMBERS["RA"].semi_axes
    assert HeartSpec().chambers["RA"].center[2] == 0.097  # defaults untouched
    with pytest.raises(InvalidInput) as e:
        HeartSpec().with_overrides(chambers={"LV": {"semi_axes": (0.02, -1, 0.03)}})
    assert e.value.field == "chambers.LV.semi_axes[1]"
    with pytest.raises(InvalidInput) as e:
        HeartSpec().with_overrides(chambers={"XX": {"center": (0, 0, 0)}})
    assert e.value.field == "chambers.XX"
    with pytest.raises(InvalidInput) as e:
        HeartSpec().with_overrides(chambers={"LV": {"rotation": np.diag([1.0, 1.0, -1.0])}})
    assert e.value.field == "chambers.LV.rotation"
