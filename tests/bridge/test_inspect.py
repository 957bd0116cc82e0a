"""inspect_object over the real headless bridge, against independent answers: a figure-eight
vessel that crosses itself (and lifted apart), a sphere's thickness between 2 cos(2 alpha) and
its diameter, two spheres 3 apart (clearance 1 within the tessellation), two overlapping unit
spheres (the lens volume pi (4 r + d)(2 r - d)^2 / 12), the scene unchanged, and the MCP tool's
summary; bad input refused with the field named."""

from __future__ import annotations

import math

import numpy as np
import pytest

from server.bridge_client import BridgeError
from tests.mcp_helpers import call_tools

pytestmark = pytest.mark.blender


def figure_eight(lift: float, n: int = 200) -> list[list[float]]:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.stack([np.sin(t), np.sin(t) * np.cos(t), lift * np.cos(t)], axis=1).tolist()


def sphere(bridge, name: str, center: tuple, r: float = 1.0, s: int = 4) -> str:
    res, _ = bridge.call(
        "add_ellipsoid", {"center": list(center), "semi_axes": [r] * 3, "subdivisions": s,
                          "name": name},
    )  # fmt: skip
    return res["name"]


def test_self_crossing_vessel(clean) -> None:
    spine = figure_eight(0.0)
    clean.call("build_vessel", {"spine": spine, "radius": 0.05, "closed": True, "name": "X"})
    clean.call(
        "build_vessel",
        {"spine": figure_eight(0.2), "radius": 0.05, "closed": True, "name": "Apart"},
    )
    crossed, _ = clean.call("inspect_object", {"name": "X", "checks": ["intersections"]})
    assert crossed["self_intersections"] > 0
    assert all(np.linalg.norm(p) < 0.15 for p in crossed["intersection_points"])
    assert "self-intersecting" in crossed["problems"][0]
    apart, _ = clean.call("inspect_object", {"name": "Apart", "checks": ["intersections"]})
    assert apart["self_intersections"] == 0 and apart["problems"] == []


def test_sphere_thickness_quality_and_clearance(clean) -> None:
    a = sphere(clean, "A", (0, 0, 0))
    b = sphere(clean, "B", (3, 0, 0))
    before, _ = clean.call("scene_info")
    res, _ = clean.call("inspect_object", {"name": a, "other": b})
    assert res["closed"] and res["self_intersections"] == 0
    assert res["coincident_vertices"] == 0 and res["zero_area_faces"] == 0
    # icosphere s=4: faces within ~0.04 rad of their centre's direction
    assert 2 * math.cos(2 * 0.05) <= res["thickness"] <= 2.0
    assert 0 < res["edge_min"] <= res["edge_mean"] <= res["edge_max"] < 0.1
    assert res["overlapping"] is False
    # inscribed polyhedra: never nearer than 1; the poles' vertices are 1 apart
    assert 1.0 - 1e-6 <= res["clearance"] <= 1.0 + 1e-6
    p, q = (np.array(x) for x in res["clearance_points"])
    assert abs(np.linalg.norm(p - q) - res["clearance"]) < 1e-6
    after, _ = clean.call("scene_info")
    assert [o["name"] for o in after["objects"]] == [o["name"] for o in before["objects"]]


def test_overlap_volume_of_two_unit_spheres(clean) -> None:
    a = sphere(clean, "A", (0, 0, 0))
    b = sphere(clean, "B", (1, 0, 0))
    res, _ = clean.call("inspect_object", {"name": a, "other": b, "checks": ["clearance"]})
    assert res["overlapping"] and res["clearance"] == 0.0
    lens = math.pi * (4 + 1) * (2 - 1) ** 2 / 12
    assert res["overlap_volume"] == pytest.approx(lens, rel=0.02)
    assert any("boolean INTERSECT" in n for n in res["notes"])
    info, _ = clean.call("scene_info")
    assert sorted(o["name"] for o in info["objects"]) == ["A", "B"]
    assert res["self_intersections"] is None  # not asked


def test_refusals_name_the_field(clean) -> None:
    sphere(clean, "A", (0, 0, 0), s=3)
    with pytest.raises(BridgeError) as err:
        clean.call("inspect_object", {"name": "Nope"})
    assert err.value.field == "name"
    with pytest.raises(BridgeError) as err:
        clean.call("inspect_object", {"name": "A", "max_pairs": 10})
    assert err.value.field == "max_pairs"
    with pytest.raises(BridgeError) as err:
        clean.call("inspect_object", {"name": "A", "checks": ["volume"]})
    assert err.value.field.startswith("checks")


def test_inspect_over_mcp(clean) -> None:
    sphere(clean, "A", (0, 0, 0), s=3)
    sphere(clean, "B", (0.5, 0, 0), s=3)
    (res,) = call_tools(clean, [("inspect_object", {"name": "A", "other": "B"})])
    assert not res.is_error
    text = res.content[0].text
    assert text.startswith("A: overlaps B (surfaces meet)")
    assert res.structured_content["overlapping"] is True
