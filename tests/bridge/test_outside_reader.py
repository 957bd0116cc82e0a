"""Every "watertight" claim checked by an outside reader: export to STL, load with trimesh.

An STL holds triangles and positions only, so trimesh (like every STL reader) merges vertices
by position; what it finds (watertight, winding consistent, connected pieces) must agree with
the statistics the tool reported. The coronary tree on build_heart's heart is the case that
disagreed (measured before: a pair of distinct vertices at one point, 2 edges with 4 faces,
trimesh 3 pieces where the product said 2, yet "watertight": true); its vessels must also lie
outside the heart wall.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

trimesh = pytest.importorskip("trimesh")

pytestmark = pytest.mark.blender


def read_back(bridge, name: str) -> object:
    res, _ = bridge.call(
        "export_scene", {"format": "stl", "path": f"reader/{name}.stl", "objects": [name]}
    )
    return trimesh.load(Path(res["path"]), force="mesh")


def agree(bridge, res: dict) -> object:
    """The tool's claims against trimesh's reading of the exported STL."""
    s = res["stats"]
    m = read_back(bridge, res["name"])
    assert m.is_watertight == s["watertight"], (s, m.is_watertight)
    if s["watertight"]:
        assert m.is_winding_consistent
        assert len(m.split(only_watertight=False)) == s["parts"] == s["closed_shells"]
        assert len(m.vertices) == s["vertices"] and s["coincident_vertices"] == 0
        assert m.volume == pytest.approx(s["volume"], rel=1e-4)
    return m


def test_the_default_coronary_tree_on_the_default_heart_reads_back_watertight(clean) -> None:
    clean.call("build_heart", {"name": "Heart"})
    res, _ = clean.call("build_coronary_tree", {"heart": "Heart"})
    s = res["stats"]
    assert s["watertight"] and s["parts"] == 2 and s["degenerate_faces"] == 0
    m = agree(clean, res)
    assert m.is_watertight and m.is_winding_consistent and len(m.split()) == s["parts"]
    # No vessel inside the heart wall with the default offset: measured by the tool...
    pen = res["coronary"]["penetration"]
    assert pen["max_depth_mm"] <= 0 and pen["vertices_inside"] == 0
    # ...and here, independently: the 400 tree vertices nearest the heart's vertices against
    # its outer surface (the exported heart's piece of largest volume), by trimesh's closest
    # points and that face's outward normal.
    heart = read_back(clean, "Heart")
    outer = max(heart.split(only_watertight=False), key=lambda p: abs(p.volume))
    near = np.argsort(cKDTree(outer.vertices).query(m.vertices)[0])[:400]
    q, _, tri = trimesh.proximity.closest_point_naive(outer, m.vertices[near])
    sd = np.einsum("ij,ij->i", m.vertices[near] - q, outer.face_normals[tri])
    assert sd.min() > 0


def test_a_vessel_tube_reads_back_as_claimed(clean) -> None:
    t = np.linspace(0, 4 * np.pi, 80)
    spine = np.c_[0.3 * np.cos(t), 0.3 * np.sin(t), 0.05 * t]
    res, _ = clean.call("build_vessel", {"spine": spine.tolist(), "radius": 0.05, "name": "Tube"})
    assert res["stats"]["watertight"]
    agree(clean, res)


def test_build_hearts_heart_reads_back_as_claimed(clean) -> None:
    res, _ = clean.call("build_heart", {"name": "Heart"})
    assert res["stats"]["watertight"] and res["stats"]["closed_shells"] == 5
    agree(clean, res)


def test_a_swept_small_tree_reads_back_as_claimed(clean) -> None:
    clean.call(
        "scatter_points",
        {"mode": "sphere", "count": 80, "radii": [1, 1, 1.5], "seed": 1, "name": "Att"},
    )
    root = {"position": [0.0, 0.0, -1.6], "direction": [0.0, 0.0, 1.0]}
    grow = {"step": 0.1, "influence_radius": 0.6, "kill_distance": 0.2}
    clean.call(
        "space_colonization", {"attractors_object": "Att", "roots": [root], **grow, "name": "Tree"}
    )
    res, _ = clean.call(
        "sweep_graph", {"graph_object": "Tree", "root_radius": 0.06, "segments": 8, "name": "T"}
    )
    assert res["stats"]["watertight"] and res["sweep"]["joined"]
    agree(clean, res)
