"""Helices: closed-form positions and pitch, strand phases, rung cylinders oriented by the
minimal rotation, the full model as closed named parts, presets with sources."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipes import helix
from recipes.errors import InvalidInput
from recipes.measure import mesh_stats


def test_helix_points_match_the_parametric_helix():
    p = helix.helix_points(50, 0.34, math.radians(36), 1.0, phase=0.3)
    assert np.allclose(np.hypot(p[:, 0], p[:, 1]), 1.0)
    assert np.allclose(p[:, 2], 0.34 * np.arange(50))
    ang = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))
    assert np.allclose(np.diff(ang), math.radians(36))
    assert ang[0] == pytest.approx(0.3)


def test_b_dna_preset_gives_ten_pairs_and_3_4_nm_per_turn():
    pre = helix.HELIX_PRESETS["b_dna"]
    p = helix.helix_points(11, pre.rise, pre.twist, pre.radius)
    assert np.allclose(p[10, :2], p[0, :2], atol=1e-12)  # one full turn after 10 steps
    assert p[10, 2] == pytest.approx(3.4)
    assert "Watson" in pre.source


def test_collagen_preset_values_and_three_strands():
    pre = helix.HELIX_PRESETS["collagen"]
    assert (pre.rise, round(math.degrees(pre.twist), 9), pre.radius) == (0.286, 108.0, 0.46)
    s = helix.helix_strands(30, pre.rise, pre.twist, pre.radius, strands=3)
    rot = np.array(
        [
            [math.cos(2 * math.pi / 3), -math.sin(2 * math.pi / 3), 0],
            [math.sin(2 * math.pi / 3), math.cos(2 * math.pi / 3), 0],
            [0, 0, 1],
        ]
    )
    assert np.allclose(s[1], s[0] @ rot.T)
    assert np.allclose(s[2], s[1] @ rot.T)


def test_second_strand_is_the_first_turned_half_a_circle():
    s = helix.helix_strands(20, 0.34, math.radians(36), 1.0, strands=2)
    assert np.allclose(s[1][:, :2], -s[0][:, :2])
    assert np.allclose(s[1][:, 2], s[0][:, 2])


def test_rungs_join_the_pairs_and_are_closed_cylinders():
    k = 10
    s = helix.helix_strands(12, 0.34, math.radians(36), 1.0, 2)
    m = helix.base_pair_rungs(s[0], s[1], 0.05, segments=k)
    v = m.vertices.astype(float).reshape(12, 2, k, 3)
    # Cap centroids are the paired points (bottom ring at strand_a, top ring at strand_b).
    assert np.allclose(v[:, 0].mean(axis=1), s[0], atol=1e-6)
    assert np.allclose(v[:, 1].mean(axis=1), s[1], atol=1e-6)
    # Ring radius is the rung radius, normal to the rung.
    d = (s[1] - s[0]) / np.linalg.norm(s[1] - s[0], axis=1, keepdims=True)
    rel = v[:, 0] - s[0][:, None, :]
    assert np.allclose(np.linalg.norm(rel, axis=2), 0.05, atol=1e-6)
    assert np.abs(np.einsum("nkj,nj->nk", rel, d)).max() < 1e-6
    st = mesh_stats(m)
    assert st["watertight"] and st["closed_shells"] == 12
    expect = 12 * 0.5 * k * 0.05**2 * math.sin(2 * math.pi / k) * 2.0
    assert st["volume"] == pytest.approx(expect, rel=1e-5)


def test_rung_orientation_is_the_minimal_rotation_from_z():
    from recipes.cylinders import segment_matrices

    rng = np.random.default_rng(3)
    a = rng.normal(size=(50, 3))
    b = a + rng.normal(size=(50, 3))
    m = segment_matrices(a, b)
    d = (b - a) / np.linalg.norm(b - a, axis=1, keepdims=True)
    R = m[:, :3, :3]
    assert np.allclose(R[:, :, 2], d)  # +Z goes to the rung direction
    # The shortest arc fixes the axis z x d (and so never spins the rung about itself).
    ax = np.cross([0, 0, 1.0], d)
    ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    assert np.allclose(np.einsum("nij,nj->ni", R, ax), ax, atol=1e-12)


def test_helix_model_returns_named_closed_parts():
    parts = helix.helix_model(steps=20, strand_segments=8, rung_segments=6)
    assert set(parts) == {"strand_1", "strand_2", "rungs"}
    for name, mesh in parts.items():
        st = mesh_stats(mesh)
        assert st["watertight"], name
        assert st["volume"] > 0, name
    # Strand tubes follow the helix: ring centroids at the helix radius.
    v = parts["strand_1"].vertices.astype(float).reshape(20, 8, 3).mean(axis=1)
    assert np.allclose(np.hypot(v[:, 0], v[:, 1]), 1.0, atol=1e-3)


def test_scale_multiplies_every_length():
    a = helix.helix_model(steps=10, scale=1.0)["rungs"].vertices
    b = helix.helix_model(steps=10, scale=helix.VISIBILITY_SCALE)["rungs"].vertices
    assert np.allclose(b, 10 * a, rtol=1e-5, atol=1e-5)


def test_bad_inputs_name_the_field():
    with pytest.raises(InvalidInput, match="steps"):
        helix.helix_points(1, 0.3, 0.5, 1.0)
    with pytest.raises(InvalidInput, match="radius"):
        helix.helix_points(10, 0.3, 0.5, 0.0)
    with pytest.raises(InvalidInput, match="strands"):
        helix.helix_strands(10, 0.3, 0.5, 1.0, strands=4)
    with pytest.raises(InvalidInput, match="rungs"):
        helix.helix_model(strands=3)
    with pytest.raises(InvalidInput, match="strand_radius"):
        helix.helix_model(strand_radius=2.0)
    s = helix.helix_strands(5, 0.3, 0.5, 1.0)
    with pytest.raises(InvalidInput, match=r"strand_b\[0\]"):
        helix.base_pair_rungs(s[0], s[0], 0.1)
