"""The anatomy the tools produce, held inside published reference ranges (docs/anatomy.md has
each figure beside its table and the full citation), measured on real headless Blender."""

from __future__ import annotations

import numpy as np
import pytest

from recipes.heart import HEART_CHAMBERS

pytestmark = pytest.mark.blender

# Hudsmith LE et al., J Cardiovasc Magn Reson 7:775-782, 2005 (SSFP CMR, 63 men, 45 women):
# mean +/- SD; the ranges below are mean +/- 2 SD, men and women, end-diastole (LA: maximal).
HUDSMITH_2005_ML = {
    "LV": {"men": (160 - 58, 160 + 58), "women": (135 - 52, 135 + 52)},
    "RV": {"men": (190 - 66, 190 + 66), "women": (148 - 70, 148 + 70)},
    "LA": {"men": (103 - 60, 103 + 60), "women": (89 - 42, 89 + 42)},
}
# RA: no table held here; the wide approximate adult range of docs/anatomy.md.
RA_APPROX_ML = (50, 100)
# Lang RM et al., J Am Soc Echocardiogr 28:1-39, 2015: septal / posterior wall thickness
# 0.6-1.0 cm (men), 0.6-0.9 cm (women); RV wall <= 0.5 cm.
LV_WALL_MM = (6.0, 9.0)  # inside both sexes' ranges
RV_WALL_MM = (2.0, 5.0)


@pytest.fixture(scope="module")
def adult(bridge):
    bridge.call("clear_scene")
    res, _ = bridge.call("build_heart", {"preset": "adult", "name": "AdultHeart"})
    return res


def test_adult_heart_is_one_manifold_object(adult) -> None:
    h = adult["heart"]
    assert h["preset"] == "adult" and h["one_manifold_object"] and h["closed_shells"] == 5
    assert h["warnings"] == []


def test_adult_chamber_volumes_in_reference_ranges(adult) -> None:
    ch = adult["heart"]["chambers"]
    for name, by_sex in HUDSMITH_2005_ML.items():
        for sex, (lo, hi) in by_sex.items():
            assert lo <= ch[name]["carved_volume_ml"] <= hi, (name, sex, ch[name])
    assert RA_APPROX_ML[0] <= ch["RA"]["carved_volume_ml"] <= RA_APPROX_ML[1]
    for c in ch.values():  # the carved cavity is the analytic chamber (within 1 %)
        assert c["carved_volume_ml"] == pytest.approx(c["volume_ml"], rel=0.01)


def test_adult_walls_in_reference_ranges(adult) -> None:
    h = adult["heart"]
    ch = h["chambers"]
    # LV free wall (its thinnest point to the outer surface) and the interventricular septum.
    assert LV_WALL_MM[0] <= ch["LV"]["min_wall_mm"] <= LV_WALL_MM[1], ch["LV"]
    assert LV_WALL_MM[0] <= h["septa_mm"]["LV-RV"] <= LV_WALL_MM[1], h["septa_mm"]
    assert RV_WALL_MM[0] <= ch["RV"]["min_wall_mm"] <= RV_WALL_MM[1], ch["RV"]
    for c in ch.values():
        assert c["wall_ok"] and c["min_wall_mm"] >= c["min_wall_required_mm"]


def test_schematic_default_is_unchanged(clean) -> None:
    res, _ = clean.call("build_heart", {"subdivision_levels": 0})
    h = res["heart"]
    assert h["preset"] == "schematic" and h["height_m"] == 0.13
    for k, c in h["chambers"].items():
        assert c["volume_ml"] == pytest.approx(HEART_CHAMBERS[k].volume() * 1e6, abs=1e-3)
        assert c["semi_axes_m"] == list(HEART_CHAMBERS[k].semi_axes)


def test_coronary_proximal_diameters_against_dodge_1992(clean) -> None:
    # Dodge JT Jr et al., Circulation 86:232-246, 1992, right-dominant hearts, mean +/- SD as
    # blender_bridge/ops/coronary.py quotes them: LM 4.5 +/- 0.5, LAD 3.7 +/- 0.4,
    # LCX 3.4 +/- 0.5, RCA 3.9 +/- 0.6 mm; held within one SD of the mean.
    dodge = {"LAD": (3.7, 0.4), "LCX": (3.4, 0.5), "RCA": (3.9, 0.6)}
    small = {"attractor_count": 300, "segments": 8, "attractor_seed": 3}  # as test_coronary
    res, _ = clean.call("build_coronary_tree", small)
    c = res["coronary"]
    for a in c["arteries"]:
        mean, sd = dodge[a["name"]]
        assert abs(2e3 * a["proximal_radius_m"] - mean) <= sd, a
    assert abs(2e3 * c["lm_radius_m"] - 4.5) <= 0.5


def test_lumbar_bodies_dimensions(clean) -> None:
    # Wide adult lumbar ranges (docs/anatomy.md): body height 22-30 mm, endplate width 38-52
    # mm. The bodies are circular cylinders: width = depth = 2 r (depth is out of its range,
    # ~30-38 mm, see docs/anatomy.md).
    res, _ = clean.call("build_vertebral_column", {"preset": "lumbar"})
    for b in res["bodies"]:
        assert 0.022 <= b["height"] <= 0.030, b
        assert 0.038 <= 2 * b["radius"] <= 0.052, b
    heights = np.array([b["height"] for b in res["bodies"]])
    assert heights.min() > 0
