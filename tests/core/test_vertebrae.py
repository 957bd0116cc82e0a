"""Vertebral chains: bodies on the circle of a constant bend with tangent axes, the lumbar
preset's total lordosis and anterior convexity, closed cylinders of the prism volume."""

from __future__ import annotations

import math

import numpy as np
import pytest

from recipes import vertebrae as vb
from recipes.errors import InvalidInput
from recipes.measure import mesh_stats

from .meshcheck import is_watertight, signed_volume


def prism_volume(k, r, h):
    return 0.5 * k * r * r * math.sin(2 * math.pi / k) * h


def test_constant_bend_puts_bodies_on_a_circle_with_tangent_axes():
    s, a, n = 0.033, 8.0, 9
    c = vb.vertebral_chain(n, s, a, upright=False)
    R = s / (2 * math.sin(math.radians(a) / 2))
    # Centre of the circle through the first three centres (all in the XZ plane).
    p = c.centers
    assert np.abs(p[:, 1]).max() < 1e-15
    A = np.array(
        [
            [2 * (p[1, 0] - p[0, 0]), 2 * (p[1, 2] - p[0, 2])],
            [2 * (p[2, 0] - p[0, 0]), 2 * (p[2, 2] - p[0, 2])],
        ]
    )
    rhs = np.array(
        [
            p[1, 0] ** 2 + p[1, 2] ** 2 - p[0, 0] ** 2 - p[0, 2] ** 2,
            p[2, 0] ** 2 + p[2, 2] ** 2 - p[0, 0] ** 2 - p[0, 2] ** 2,
        ]
    )
    cx, cz = np.linalg.solve(A, rhs)
    centre = np.array([cx, 0.0, cz])
    radial = p - centre
    assert np.allclose(np.linalg.norm(radial, axis=1), R, rtol=1e-12)
    axes = c.matrices[:, :3, 2]
    assert np.abs(np.einsum("ij,ij->i", axes, radial)).max() < 1e-12  # tangent
    assert np.linalg.norm(np.diff(p, axis=0), axis=1) == pytest.approx(np.full(n - 1, s))


def test_zero_bend_stacks_bodies_vertically_at_the_spacing():
    c = vb.vertebral_chain(6, 0.04, 0.0, base=(1, 2, 3))
    assert np.allclose(c.centers, [[1, 2, 3 + 0.04 * i] for i in range(6)], atol=1e-15)
    assert np.allclose(c.matrices[:, :3, 2], [0, 0, 1])


def test_lumbar_preset_has_its_total_lordosis_and_bulges_anteriorly():
    c = vb.lumbar_spine()
    axes = c.matrices[:, :3, 2]
    total = math.degrees(math.acos(np.clip(axes[0] @ axes[-1], -1, 1)))
    assert total == pytest.approx(sum(vb.LUMBAR_PRESET["angles_deg"]), abs=1e-9)
    chord = c.centers[-1] - c.centers[0]
    assert np.allclose(chord / np.linalg.norm(chord), [0, 0, 1], atol=1e-12)  # upright
    assert c.centers[1:-1, 0].min() > 0.005  # convex toward +X (anterior)
    assert c.names == ["L5", "L4", "L3", "L2", "L1"]
    t = np.arange(5) / 4
    assert np.allclose(c.heights, 0.025 * (1 - 0.1 * np.abs(t - 0.5)))


def test_bodies_are_closed_cylinders_of_the_prism_volume():
    k = 24
    c = vb.lumbar_spine(segments=k)
    s = mesh_stats(c.mesh)
    assert s["watertight"] and s["closed_shells"] == 5
    expect = sum(prism_volume(k, 0.022, h) for h in c.heights)
    assert s["volume"] == pytest.approx(expect, rel=1e-5)  # float32 vertices
    assert is_watertight(c.mesh)
    assert signed_volume(c.mesh) == pytest.approx(expect, rel=1e-5)


def test_cylinders_are_aligned_with_their_body_axes():
    k = 16
    c = vb.lumbar_spine(segments=k)
    v = c.mesh.vertices.astype(float).reshape(5, 2 * k, 3)
    for i in range(5):
        rel = v[i] - c.centers[i]
        along = rel @ c.matrices[i, :3, 2]
        assert np.allclose(
            np.sort(along), np.repeat([-c.heights[i] / 2, c.heights[i] / 2], k), atol=1e-7
        )


def test_consecutive_bodies_do_not_overlap():
    c = vb.lumbar_spine(segments=32)
    v = c.mesh.vertices.astype(float).reshape(5, 64, 3)
    for i in range(4):
        top = c.centers[i] + 0.5 * c.heights[i] * c.matrices[i, :3, 2]
        above = (v[i + 1] - top) @ c.matrices[i, :3, 2]
        assert above.min() > 0.0


def test_bad_inputs_name_the_field():
    with pytest.raises(InvalidInput, match="angles_deg"):
        vb.vertebral_chain(5, 0.03, [1, 2, 3])
    with pytest.raises(InvalidInput, match="spacing"):
        vb.vertebral_chain(5, -0.03)
    with pytest.raises(InvalidInput, match=r"heights\[2\]"):
        vb.vertebral_chain(3, 0.03, 0.0, heights=[0.02, 0.02, 0.0])
    with pytest.raises(InvalidInput, match="count"):
        vb.vertebral_chain(0)
