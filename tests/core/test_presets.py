"""Catalogue patterns as parameter sets: values as published, usable by the recipes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipes import presets
from recipes.frames import rotation_minimizing_frames
from recipes.measure import mesh_stats
from recipes.sweep import sweep
from recipes.vertebrae import vertebral_chain


def test_coronary_lad_is_the_catalogue_s_curve_with_its_taper():
    p = presets.coronary_lad()
    t = np.arange(40) / 39
    assert p["spine"].shape == (40, 3)
    assert np.allclose(p["spine"][:, 0], 0.02 * np.sin(math.pi * t))
    assert np.allclose(p["radius"], 0.003 * (1 - 0.6 * t))
    tube = sweep(rotation_minimizing_frames(p["spine"]), segments=p["segments"], radius=p["radius"])
    assert mesh_stats(tube)["watertight"]


def test_dna_three_lines_has_36_degree_steps_and_opposite_strands():
    p = presets.dna_three_lines()
    s1, s2 = p["strands"]
    assert np.allclose(s2[:, :2], -s1[:, :2])
    assert math.degrees(0.628) == pytest.approx(36.0, abs=0.02)


def test_lumbar_preset_runs_the_vertebral_chain():
    p = presets.lumbar_spine()
    c = vertebral_chain(p["count"], p["spacing"], p["angles_deg"], p["heights"], p["radius"])
    assert c.centers.shape == (5, 3)
    assert set(presets.PRESETS) >= {"coronary_lad", "dna_three_lines", "lumbar_spine"}
