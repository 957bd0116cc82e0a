"""build_coronary_tree against a real headless Blender: one watertight mesh on a heart.

On the ellipsoid stand-in and (when the build_heart operation is there) on build_heart's
heart: the result is a single closed manifold object, Murray's law holds at every fork (the
left main included, whose radius follows from Dodge's LAD and LCX), the vessels lie on the
epicardium (none inside the heart wall), and bad input changes nothing.
"""

from __future__ import annotations

import numpy as np
import pytest

from server.bridge_client import BridgeError

pytestmark = pytest.mark.blender

SMALL = {"attractor_count": 300, "segments": 8, "attractor_seed": 3}


def check_tree(res: dict) -> dict:
    s, c = res["stats"], res["coronary"]
    w = c["sweep"]
    # One watertight mesh: closed, manifold, positive volume, a real union of the parts.
    assert s["watertight"] and s["boundary_edges"] == 0 and s["non_manifold_edges"] == 0
    assert s["non_manifold_vertices"] == 0 and s["inconsistent_edges"] == 0
    assert s["volume"] > 0 and s["volume"] < w["parts_volume_sum"]
    assert w["joined"] and s["parts"] == s["closed_shells"] <= w["components"] == 2
    # Murray's law (n = 3) at every fork; the left main from LAD and LCX, near Dodge's 4.5 mm.
    assert w["murray_residual_max"] < 1e-12 and w["bifurcations"] > 10
    lad, lcx, rca = (a["proximal_radius_m"] for a in c["arteries"])
    assert c["lm_radius_m"] == pytest.approx((lad**3 + lcx**3) ** (1 / 3), rel=1e-12)
    assert abs(2 * c["lm_radius_m"] - 0.0045) < 0.0005  # Dodge 1992: LM 4.5 +/- 0.5 mm
    assert sorted(w["root_radii"]) == pytest.approx(sorted([c["lm_radius_m"], rca]))
    assert w["leaf_radius_min"] > 0.0002 and w["radius_max"] == pytest.approx(c["lm_radius_m"])
    # On the epicardium: every node its radius plus the 0.1 mm gap outside the surface (a
    # constant 1.5 mm, as before, put the wider vessels' walls up to 0.8 mm into the heart),
    # and no vertex of the tree inside the heart, measured on the mesh.
    d = c["surface_distance_mm"]
    assert d["min"] > (w["leaf_radius_min"] + 0.0001) * 1e3 - 0.05
    assert d["max"] < (w["radius_max"] + 0.0001) * 1e3 + 0.05
    pen = c["penetration"]
    assert pen["vertices_inside"] == 0 and pen["fraction_inside"] == 0.0
    assert pen["max_depth_mm"] < 0 and pen["vertices"] == s["vertices"]
    assert [a["name"] for a in c["arteries"]] == ["LAD", "LCX", "RCA"]
    assert all(a["branches"] >= 2 and a["length_m"] > 0.05 for a in c["arteries"])
    assert any("Dodge" in src and "1992" in src for src in c["sources"])
    assert any("Murray" in src and "1926" in src for src in c["sources"])
    return c


def test_coronary_tree_on_the_stand_in_is_one_watertight_mesh(clean) -> None:
    res, _ = clean.call("build_coronary_tree", {**SMALL, "keep_graph": True})
    c = check_tree(res)
    assert c["stand_in"] and "stand-in" in c["heart"] and "HeartStandIn" in c["heart"]
    names = {o["name"] for o in clean.call("scene_info")[0]["objects"]}
    assert names == {"HeartStandIn", "CoronaryTree", "CoronaryTree_Graph"}
    assert c["heart_frame"]["height_m"] == pytest.approx(0.13, rel=1e-4)
    # The trunks start near the aortic root: high on the front of the heart.
    for key in ("lm_ostium", "rca_ostium"):
        p = np.array(c["heart_frame"][key])
        assert p[2] > 0.09 and p[1] > 0.015
    assert c["heart_frame"]["lm_length_m"] == pytest.approx(0.010, abs=0.003)
    # A rebuild grows on the same stand-in: the recipe names it.
    info, _ = clean.call("object_info", {"name": "CoronaryTree"})
    assert info["recipe"]["tool"] == "build_coronary_tree"
    assert info["recipe"]["args"]["heart"] == "HeartStandIn"
    stand_in, _ = clean.call("object_info", {"name": "HeartStandIn"})
    assert stand_in["recipe"]["tool"] == "add_ellipsoid" and stand_in["stats"]["watertight"]


def test_coronary_tree_on_build_hearts_heart(clean) -> None:
    ops = clean.call("ping")[0]["operations"]
    if "build_heart" not in ops:
        pytest.skip("build_heart is not there yet")
    clean.call("build_heart", {"name": "Heart", "subdivision_levels": 1})
    res, _ = clean.call("build_coronary_tree", {**SMALL, "heart": "Heart"})
    c = check_tree(res)
    assert not c["stand_in"] and "'Heart'" in c["heart"]
    names = {o["name"] for o in clean.call("scene_info")[0]["objects"]}
    assert names == {"Heart", "CoronaryTree"}


@pytest.mark.parametrize(
    ("args", "etype", "field"),
    [
        ({"heart": "Nope"}, "not_found", "heart"),
        ({"kill_distance": 0.02, "influence_radius": 0.01}, "invalid_input", "kill_distance"),
        ({"step": 0}, "invalid_input", "step"),
        ({"heart": "Tiny"}, "invalid_input", "heart"),
        ({"heart": "Cloud"}, "invalid_input", "heart"),
        ({"lad_radius": -0.001}, "invalid_input", "lad_radius"),
    ],
)
def test_bad_coronary_input_is_refused_and_changes_nothing(clean, args, etype, field) -> None:
    clean.call("add_ellipsoid", {"semi_axes": [0.005, 0.005, 0.01], "name": "Tiny"})
    clean.call("scatter_points", {"count": 10, "name": "Cloud"})
    before, _ = clean.call("scene_info")
    memory, _ = clean.call("memory_stats")
    with pytest.raises(BridgeError) as exc:
        clean.call("build_coronary_tree", {**SMALL, **args})
    assert (exc.value.etype, exc.value.field) == (etype, field), exc.value.message
    assert clean.call("scene_info")[0]["objects"] == before["objects"]
    assert clean.call("memory_stats")[0]["datablocks"] == memory["datablocks"]
