"""Sweep topology and geometry: counts, watertightness, volume against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from recipes.errors import InvalidInput, LimitExceeded
from recipes.frames import rotation_minimizing_frames
from recipes.measure import mesh_stats
from recipes.sweep import sweep


def line(n: int, length: float = 2.0) -> np.ndarray:
    return np.stack([np.zeros(n), np.zeros(n), np.linspace(0, length, n)], axis=1)


def prism_volume(k: int, r: float, h: float) -> float:
    """Volume of a regular k-gon prism of circumradius r and height h."""
    return 0.5 * k * r * r * np.sin(2 * np.pi / k) * h


def test_capped_tube_counts_and_watertight_volume() -> None:
    n, k, r = 11, 32, 0.5
    m = sweep(rotation_minimizing_frames(line(n)), segments=k, radius=r)
    s = mesh_stats(m)
    assert (s["vertices"], s["faces"]) == (n * k, (n - 1) * k + 2)
    assert s["watertight"] and s["boundary_edges"] == 0 and s["closed_shells"] == 1
    assert s["volume"] == pytest.approx(prism_volume(k, r, 2.0), rel=1e-6)


def test_open_tube_has_two_boundary_loops() -> None:
    m = sweep(rotation_minimizing_frames(line(5)), segments=16, caps=False)
    s = mesh_stats(m)
    assert s["boundary_edges"] == 32 and s["is_manifold"] and not s["watertight"]
    assert s["volume"] is None


def test_closed_spine_makes_a_torus_with_genus_one() -> None:
    u = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    pts = np.stack([2 * np.cos(u), 2 * np.sin(u), np.zeros_like(u)], axis=1)
    m = sweep(rotation_minimizing_frames(pts, closed=True), segments=24, radius=0.5, closed=True)
    s = mesh_stats(m)
    assert s["watertight"] and s["faces"] == 64 * 24
    # Euler characteristic of a torus is 0.
    assert s["vertices"] - s["edges"] + s["faces"] == 0
    # Pappus: volume = section area x path length of its centroid; both polygonal here, which
    # Pappus does not make exact at the mitred joints, hence 0.5 %.
    section_area = 0.5 * 24 * 0.25 * np.sin(2 * np.pi / 24)
    path = 64 * 2 * 2 * np.sin(np.pi / 64)
    assert s["volume"] == pytest.approx(section_area * path, rel=5e-3)


def test_taper_radii_follow_each_ring() -> None:
    n, k = 6, 12
    radii = np.linspace(1.0, 0.2, n)
    m = sweep(rotation_minimizing_frames(line(n)), segments=k, radius=radii)
    rings = m.vertices.reshape(n, k, 3)
    assert np.allclose(np.linalg.norm(rings[:, :, :2], axis=2), radii[:, None], atol=1e-6)


def test_clockwise_custom_section_is_reoriented_and_stays_outward() -> None:
    square_cw = [[-1, -1], [-1, 1], [1, 1], [1, -1]]
    m = sweep(rotation_minimizing_frames(line(3, 1.0)), section=square_cw, radius=0.5)
    s = mesh_stats(m)
    assert s["watertight"] and s["volume"] == pytest.approx(1.0, rel=1e-6)


def test_vertices_are_float32_and_faces_index_them() -> None:
    m = sweep(rotation_minimizing_frames(line(4)), segments=8)
    assert m.vertices.dtype == np.float32 and m.corner_verts.dtype == np.int32
    assert m.corner_verts.max() == len(m.vertices) - 1


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"section": [[0, 0], [1, 1], [1, 0], [0, 1]]}, "section"),  # bow tie: self-crossing
        ({"section": [[0, 0], [1, 0], [2, 0]]}, "section"),  # zero area
        ({"section": [[0, 0], [1, 0]]}, "section"),
        ({"segments": 2}, "segments"),
        ({"segments": 513}, "segments"),
        ({"radius": 0.0}, "radius[0]"),
        ({"radius": [1.0, -1.0, 1.0]}, "radius[1]"),
        ({"radius": [1.0, 1.0]}, "radius"),
    ],
)
def test_bad_sweep_input_is_refused_naming_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(InvalidInput) as exc:
        sweep(rotation_minimizing_frames(line(3)), **kwargs)
    assert exc.value.field == field


def test_vertex_cap_refuses_before_building() -> None:
    with pytest.raises(LimitExceeded) as exc:
        sweep(rotation_minimizing_frames(line(1000)), segments=512, max_vertices=100_000)
    assert "512,000" in exc.value.message and "100,000" in exc.value.message
