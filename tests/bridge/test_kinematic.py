"""Kinematic tools over the real headless bridge, checked against independent answers:
helix points on their radius and height, constant-angle propagation against the screw motion
worked out here from the rotation matrix, waypoint fillets on a circle of radius
d / (2 sin(a / 2N)) ~ d N / a, the heart shell a closed manifold, vertebral bodies along the
tangent of their circle, build_vessel sweeping a stored curve; and every tool refusing bad
input with the field named and the scene unchanged."""

from __future__ import annotations

import math

import numpy as np
import pytest

from server.bridge_client import BridgeError

pytestmark = pytest.mark.blender


def curve(bridge, name: str) -> tuple[dict, np.ndarray]:
    res, att = bridge.call("curve_points", {"name": name})
    return res, att["points"]


def circumradius(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    ab, bc, ca = np.linalg.norm(b - a), np.linalg.norm(c - b), np.linalg.norm(a - c)
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a))
    return float(ab * bc * ca / (4.0 * area))


# -- build_helix -----------------------------------------------------------------------------


def test_helix_strand_points_lie_on_the_given_radius_and_height(clean) -> None:
    rise, twist, r, phase, n = 0.05, 30.0, 0.4, 10.0, 50
    base = np.array([1.0, 2.0, 3.0])
    res, _ = clean.call(
        "build_helix",
        {
            "preset": "custom",
            "rise": rise,
            "twist_deg": twist,
            "radius": r,
            "phase_deg": phase,
            "steps": n,
            "strands": 3,
            "sweep": False,
            "base": base.tolist(),
            "name": "H",
        },
    )
    assert res["objects"] == [] and [p["name"] for p in res["paths"]] == [
        "H_strand_1",
        "H_strand_2",
        "H_strand_3",
    ]
    i = np.arange(n)
    for j, path in enumerate(res["paths"]):
        info, pts = curve(clean, path["name"])
        q = pts - base
        assert np.abs(np.hypot(q[:, 0], q[:, 1]) - r).max() < 1e-6
        assert np.abs(q[:, 2] - i * rise).max() < 1e-6
        ang = np.radians(phase + 120.0 * j + twist * i)
        assert np.abs(q[:, 0] - r * np.cos(ang)).max() < 1e-6
        assert np.abs(q[:, 1] - r * np.sin(ang)).max() < 1e-6
        # A helix has constant curvature r / (r^2 + c^2), c = rise per radian; the points'
        # Menger curvature approaches it as the step shrinks (30 deg steps: within 3%).
        s = info["stats"]
        c = rise / math.radians(twist)
        assert s["curvature_max"] == pytest.approx(r / (r * r + c * c), rel=0.03)
        assert s["curvature_min"] == pytest.approx(s["curvature_max"], rel=1e-5)
        assert s["length"] == pytest.approx(
            (n - 1) * math.hypot(2 * r * math.sin(math.radians(twist) / 2), rise), rel=1e-6
        )


def test_dna_helix_one_object_with_a_slot_per_part_or_separate_objects(clean) -> None:
    res, _ = clean.call("build_helix", {"preset": "b_dna", "steps": 20, "name": "DNA"})
    (obj,) = res["objects"]
    assert obj["materials"] == ["Helix_Strand_1", "Helix_Strand_2", "Helix_Rungs"]
    s = obj["stats"]
    assert s["watertight"] and s["parts"] == 2 + 20 and s["closed_shells"] == 22
    p = res["parameters"]
    assert (p["rise"], p["twist_deg"], p["radius"], p["strands"]) == (0.34, 36.0, 1.0, 2)
    assert p["pitch"] == pytest.approx(3.4) and "Watson & Crick" in p["source"]
    # The strand tubes (radius 0.08) hug the 1.0 helix radius.
    _, att = clean.call("mesh_arrays", {"name": "DNA"})
    mats = att["material_indices"]
    strand_faces = np.flatnonzero(mats < 2)
    starts, sizes = att["face_starts"][strand_faces], att["face_sizes"][strand_faces]
    vid = np.unique(np.concatenate([att["corner_verts"][a : a + k] for a, k in zip(starts, sizes)]))
    rho = np.hypot(att["vertices"][vid, 0], att["vertices"][vid, 1])
    assert rho.min() > 1.0 - 0.08 - 1e-5 and rho.max() < 1.0 + 0.08 + 1e-5

    res, _ = clean.call(
        "build_helix",
        {
            "preset": "b_dna",
            "steps": 20,
            "name": "Sep",
            "separate_objects": True,
            "centerlines": True,
        },
    )
    names = [o["name"] for o in res["objects"]]
    assert names == ["Sep_strand_1", "Sep_strand_2", "Sep_rungs"]
    assert all(o["stats"]["watertight"] for o in res["objects"])
    assert [p["name"] for p in res["paths"]] == ["Sep_strand_1_path", "Sep_strand_2_path"]
    # Centre lines with rungs only: rungs (radius 0.6 x 0.08) join the curves pair by pair.
    res, _ = clean.call(
        "build_helix",
        {"preset": "b_dna", "steps": 10, "sweep": False, "radius": 0.05, "name": "Ladder"},
    )
    (rungs,) = res["objects"]
    assert rungs["name"] == "Ladder" and rungs["materials"] == ["Helix_Rungs"]
    assert rungs["stats"]["parts"] == 10 and rungs["stats"]["watertight"]
    # 9 rises of 0.34, plus the top and bottom rungs' octagons (inscribed in r = 0.048).
    extra = rungs["stats"]["dimensions"][2] - 9 * 0.34
    assert 2 * 0.048 * math.cos(math.pi / 8) - 1e-6 <= extra <= 2 * 0.048 + 1e-6


# -- grow_path -------------------------------------------------------------------------------


def _screw(alpha: float, beta: float, d: float) -> tuple[float, float, float, np.ndarray]:
    """(turn angle, radius, rise per step, axis) of x -> R x + d e_z, R = Rx(alpha) Ry(beta),
    worked out from the matrix: the angle from its trace, the axis as its eigenvector of
    eigenvalue 1 (oriented along the rotation), the rise as t . u."""
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    R = rx @ ry
    theta = math.acos((np.trace(R) - 1) / 2)
    w, v = np.linalg.eig(R)
    u = np.real(v[:, np.argmin(np.abs(w - 1))])
    u /= np.linalg.norm(u)
    skew = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    u *= np.sign(u @ skew)  # the rotation is by +theta about u
    t = np.array([0.0, 0.0, d])
    h = float(t @ u)
    return theta, float(np.linalg.norm(t - h * u) / (2 * math.sin(theta / 2))), h, u


def test_constant_angle_propagation_traces_the_closed_form_helix(clean) -> None:
    alpha, beta, d, n = 7.0, 11.0, 0.02, 400
    res, _ = clean.call(
        "grow_path",
        {"alpha_deg": alpha, "beta_deg": beta, "step_length": d, "steps": n, "name": "Screw"},
    )
    theta, radius, rise, u = _screw(math.radians(alpha), math.radians(beta), d)
    cf = res["closed_form"]
    assert cf["radius"] == pytest.approx(radius, rel=1e-9)
    assert cf["rise_per_step"] == pytest.approx(rise, rel=1e-9)
    assert cf["angle_per_step_deg"] == pytest.approx(math.degrees(theta), rel=1e-9)
    assert cf["pitch"] == pytest.approx(abs(rise) * 2 * math.pi / theta, rel=1e-9)
    assert np.allclose(cf["axis"], u, atol=1e-9)  # start frame = world here
    # Every point read back from Blender is `radius` from the axis and advances `rise` along
    # it per step: the prefix-scan chain is the screw motion.
    _, pts = curve(clean, res["path"]["name"])
    assert len(pts) == n + 1
    rel = pts - np.array(cf["axis_point"])
    along = rel @ u
    radial = np.linalg.norm(rel - along[:, None] * u, axis=1)
    assert np.abs(radial - radius).max() < 2e-6  # float32 curve points
    assert np.abs(np.diff(along) - rise).max() < 1e-6
    # One full turn later the point is one pitch further along the axis.
    per_turn = 2 * math.pi / theta
    k = int(per_turn)
    assert along[k] - along[0] == pytest.approx(k * rise, abs=1e-6)
    f = res["frames"]
    assert f["count"] == n + 1 and f["max_orthonormality_error"] < 1e-12


def test_planar_propagation_is_a_circle_of_radius_d_over_two_sin_half_angle(clean) -> None:
    beta, d = 9.0, 0.05
    res, _ = clean.call(
        "grow_path", {"beta_deg": beta, "step_length": d, "steps": 30, "start": [1, 0, 0]}
    )
    radius = d / (2 * math.sin(math.radians(beta) / 2))
    s = res["path"]["stats"]
    # Points on a circle: the Menger curvature is exactly 1 / radius everywhere.
    assert s["curvature_min"] == pytest.approx(1 / radius, rel=1e-5)
    assert s["curvature_max"] == pytest.approx(1 / radius, rel=1e-5)
    assert res["closed_form"]["radius"] == pytest.approx(radius, rel=1e-12)
    assert res["closed_form"]["rise_per_step"] == pytest.approx(0.0, abs=1e-15)
    assert res["closed_form"]["pitch"] == pytest.approx(0.0, abs=1e-12)
    _, pts = curve(clean, res["path"]["name"])
    assert np.ptp(pts[:, 1]) < 1e-7  # about local Y: the plane y = 0


def test_waypoint_fillet_lies_on_a_circle_of_radius_d_n_over_a(clean) -> None:
    d, nf = 0.01, 12
    res, _ = clean.call(
        "grow_path",
        {
            "mode": "waypoints",
            "step_length": d,
            "fillet_steps": nf,
            "waypoints": [
                {"distance": 0.2, "direction": [1, 0, 0]},
                {"distance": 0.2, "direction": [0, 0, 1]},
            ],
            "end_distance": 0.1,
            "name": "Pipe",
            "sweep_radius": 0.004,
        },
    )
    a = math.pi / 2
    exact = d / (2 * math.sin(a / (2 * nf)))
    for turn in res["turns"]:
        assert turn["angle_deg"] == pytest.approx(90.0)
        assert turn["bend_radius"] == pytest.approx(exact, rel=1e-12)
        assert turn["bend_radius_approx"] == pytest.approx(d * nf / a, rel=1e-12)
    # Read the path back: points 20..32 (end of the straight run and the 12 fillet steps)
    # lie on one circle, of the exact radius and within 0.1% of d N / a.
    _, pts = curve(clean, "Pipe")
    arc = pts[20:33]
    r = circumradius(arc[0], arc[6], arc[12])
    assert r == pytest.approx(exact, rel=1e-4)
    assert r == pytest.approx(d * nf / a, rel=2e-3)
    centre_dist = [circumradius(arc[0], arc[k], arc[12]) for k in range(1, 12)]
    assert np.allclose(centre_dist, r, rtol=1e-4)
    assert res["path"]["stats"]["curvature_max"] == pytest.approx(1 / exact, rel=1e-4)
    assert res["path"]["stats"]["points"] == 1 + 20 + 12 + 20 + 12 + 10
    tube = res["tube"]
    assert tube["name"] == "Pipe_Tube" and tube["stats"]["watertight"]


def test_tropism_path_and_tube_with_combined_influences(clean) -> None:
    res, _ = clean.call(
        "grow_path",
        {
            "mode": "tropism",
            "steps": 500,
            "step_length": 0.01,
            "W": 0.3,
            "influences": [
                {"type": "noise", "frequency": 3.0, "seed": 42, "weight": 1.0},
                {"type": "gravity", "direction": [0, 0, -1], "weight": 0.4},
                {"type": "repulsion", "center": [0, 0, 0.5], "radius": 0.1, "falloff": 0.2},
                {"type": "light", "position": [1, 0, 1], "weight": 0.2},
                {"type": "attractor", "position": [0, 1, 0], "weight": 0.2},
            ],
            "sweep_radius": 0.01,
            "segments": 8,
            "name": "Vine",
        },
    )
    s = res["path"]["stats"]
    assert s["points"] == 501 and s["length"] == pytest.approx(5.0, rel=1e-9)
    assert res["tube"]["stats"]["watertight"]
    assert res["tube"]["stats"]["vertices"] == 501 * 8 + 0
    # The tube is what build_vessel makes of the stored curve (spine_object), same builder.
    v, _ = clean.call(
        "build_vessel", {"spine_object": "Vine", "radius": 0.01, "segments": 8, "name": "V2"}
    )
    a = clean.call("mesh_arrays", {"name": "Vine_Tube"})[1]
    b = clean.call("mesh_arrays", {"name": v["name"]})[1]
    assert np.abs(a["vertices"] - b["vertices"]).max() < 1e-5
    assert np.array_equal(a["corner_verts"], b["corner_verts"])


def test_build_vessel_reads_a_curve_object_and_refuses_what_is_not_one(clean) -> None:
    clean.call("grow_path", {"beta_deg": 5, "steps": 40, "step_length": 0.02, "name": "Arc"})
    _, pts = curve(clean, "Arc")
    by_name, _ = clean.call("build_vessel", {"spine_object": "Arc", "radius": 0.01, "name": "A"})
    by_pts, _ = clean.call("build_vessel", {"spine": pts.tolist(), "radius": 0.01, "name": "B"})
    a = clean.call("mesh_arrays", {"name": by_name["name"]})[1]
    b = clean.call("mesh_arrays", {"name": by_pts["name"]})[1]
    assert np.abs(a["vertices"] - b["vertices"]).max() < 1e-7
    before = clean.call("scene_info")[0]
    for args, etype, field in [
        ({"spine_object": "A"}, "invalid_input", "spine_object"),  # a mesh
        ({"spine_object": "Nope"}, "not_found", "spine_object"),
        ({"spine_object": "Arc", "spine": pts.tolist()}, "invalid_input", "spine"),
        ({}, "invalid_input", "spine"),
        ({"spine_object": "Arc", "radii": [0.1, 0.2]}, "invalid_input", "radii"),
    ]:
        with pytest.raises(BridgeError) as exc:
            clean.call("build_vessel", args)
        assert (exc.value.etype, exc.value.field) == (etype, field)
    assert clean.call("scene_info")[0]["objects"] == before["objects"]


# -- build_shell -----------------------------------------------------------------------------


def test_heart_shell_is_a_closed_manifold_of_the_catalogue_size(clean) -> None:
    res, _ = clean.call("build_shell", {})
    s = res["stats"]
    assert s["watertight"] and s["boundary_edges"] == 0 and s["non_manifold_edges"] == 0
    assert s["parts"] == 1 and s["closed_shells"] == 1 and s["volume"] > 0
    assert s["inconsistent_edges"] == 0 and s["degenerate_faces"] == 0
    # 13 cm at unit 0.1 (1 BU = 10 cm): 1.3 BU tall; widest ring 2 (4.3 + bump) cm -> ~0.9 BU.
    assert s["dimensions"][2] == pytest.approx(1.3, rel=1e-6)
    assert 0.8 < s["dimensions"][0] < 1.0 and res["rings"] == 3 + 2 * 8
    assert "HEART_FRAMES" in res["source"]
    # Two elliptic rings, no caps: an open tube with two boundary loops of `segments` edges.
    rows = [{"z_norm": 0, "rx": 1, "ry": 2}, {"z_norm": 1, "rx": 1, "ry": 2}]
    res, _ = clean.call(
        "build_shell",
        {
            "profiles": rows,
            "total_height": 1,
            "unit": 1,
            "segments": 24,
            "rings_between": 0,
            "cap_apex": False,
            "cap_base": False,
            "name": "Tube",
        },
    )
    assert res["stats"]["boundary_edges"] == 48 and not res["stats"]["watertight"]


def test_edit_object_rebuilds_a_shell_with_more_segments(clean) -> None:
    clean.call("build_shell", {"segments": 16, "name": "Heart"})
    info, _ = clean.call("object_info", {"name": "Heart"})
    args = dict(info["recipe"]["args"]) | {"segments": 48}
    res, _ = clean.call("edit_object", {"name": "Heart", "args": args, "changed": ["segments"]})
    assert res["after"]["stats"]["vertices"] > 2.5 * res["before"]["stats"]["vertices"]
    assert res["after"]["stats"]["watertight"]


# -- build_vertebral_column ------------------------------------------------------------------


def _body_axis(bridge, name: str, segments: int) -> np.ndarray:
    v = bridge.call("mesh_arrays", {"name": name})[1]["vertices"].astype(np.float64)
    axis = v[segments:].mean(axis=0) - v[:segments].mean(axis=0)  # top ring - bottom ring
    return axis / np.linalg.norm(axis)


def test_lumbar_column_bodies_follow_the_lordotic_curve(clean) -> None:
    res, _ = clean.call("build_vertebral_column", {"preset": "lumbar"})
    names = [o["name"] for o in res["objects"]]
    assert names == ["Spine_L5", "Spine_L4", "Spine_L3", "Spine_L2", "Spine_L1"]
    assert all(o["stats"]["watertight"] for o in res["objects"])
    assert res["total_angle_deg"] == pytest.approx(35.0)
    c = np.array([b["center"] for b in res["bodies"]])
    assert np.allclose(np.linalg.norm(np.diff(c, axis=0), axis=1), 0.033, rtol=1e-9)
    chord = c[-1] - c[0]
    assert np.allclose(chord / np.linalg.norm(chord), [0, 0, 1], atol=1e-12)  # upright
    for b, name in zip(res["bodies"], names):
        measured = _body_axis(clean, name, 24)
        assert np.abs(measured - np.array(b["axis"])).max() < 1e-5
    # Interior axes are within half the difference of neighbouring bends of the chord through
    # their neighbours (they bisect their own two chords): at most (14 - 10) / 4 = 1 deg.
    tilts = [b["axis_to_chord_deg"] for b in res["bodies"][1:-1]]
    assert max(tilts) <= 1.0 + 1e-9
    # Lordosis bulges anteriorly (+X): the middle body sits in front of the end chord.
    assert c[2, 0] > max(c[0, 0], c[-1, 0])


def test_constant_bend_column_lies_on_a_circle_with_tangent_axes(clean) -> None:
    a, s, n = 12.0, 0.03, 8
    res, _ = clean.call(
        "build_vertebral_column",
        {
            "preset": "custom",
            "count": n,
            "spacing": s,
            "angles_deg": a,
            "radius": 0.01,
            "heights": 0.02,
            "centerline": True,
            "separate_objects": False,
            "segments": 16,
            "name": "Arc",
        },
    )
    radius = s / (2 * math.sin(math.radians(a) / 2))
    st = res["path"]["stats"]
    assert res["path"]["name"] == "Arc_centerline"
    assert st["curvature_min"] == pytest.approx(1 / radius, rel=1e-6)
    assert st["curvature_max"] == pytest.approx(1 / radius, rel=1e-6)
    c = np.array([b["center"] for b in res["bodies"]])
    axes = np.array([b["axis"] for b in res["bodies"]])
    # The circle's centre from three centres; every axis is perpendicular to its radius.
    p0, p1, p2 = c[0], c[n // 2], c[-1]
    n_ = np.cross(p1 - p0, p2 - p0)
    n_ /= np.linalg.norm(n_)
    mid = lambda p, q: (p + q) / 2  # noqa: E731
    d1, d2 = np.cross(n_, p1 - p0), np.cross(n_, p2 - p1)
    m = np.linalg.lstsq(np.stack([d1, -d2], 1), mid(p1, p2) - mid(p0, p1), rcond=None)[0]
    centre = mid(p0, p1) + m[0] * d1
    assert np.allclose(np.linalg.norm(c - centre, axis=1), radius, rtol=1e-9)
    assert np.abs(np.einsum("ij,ij->i", axes, c - centre)).max() < 1e-9
    assert all(b["axis_to_chord_deg"] < 1e-6 for b in res["bodies"][1:-1])
    (obj,) = res["objects"]
    assert obj["stats"]["parts"] == n and obj["stats"]["watertight"]


# -- run_preset ------------------------------------------------------------------------------


def test_presets_build_in_one_call(clean) -> None:
    res, _ = clean.call("run_preset", {"name": "coronary_lad"})
    (tube,) = res["objects"]
    assert tube["name"] == "Coronary_LAD" and tube["stats"]["watertight"]
    assert (
        res["paths"][0]["name"] == "Coronary_LAD_path" and res["paths"][0]["stats"]["points"] == 40
    )
    # The spine spans z 0.09 -> 0.03, radius 3 mm at the top and 1.2 mm at the tip: the
    # tube's box reaches beyond the spine's ends by at most those radii.
    lo, hi = tube["stats"]["bbox_min"][2], tube["stats"]["bbox_max"][2]
    assert 0.09 < hi <= 0.093 + 1e-6 and 0.03 - 0.0012 - 1e-6 <= lo < 0.03
    res, _ = clean.call("run_preset", {"name": "dna_three_lines"})
    assert len(res["objects"]) == 2 and len(res["paths"]) == 2
    assert all(p["stats"]["points"] == 20 for p in res["paths"])
    res, _ = clean.call("run_preset", {"name": "lumbar_spine"})
    assert [b["name"] for b in res["bodies"]] == ["L5", "L4", "L3", "L2", "L1"]
    assert res["paths"][0]["name"] == "Lumbar_centerline"
    kinds = {o["type"] for o in clean.call("scene_info")[0]["objects"]}
    assert kinds == {"MESH", "CURVE"}


# -- bad input: the field named, nothing created or removed -------------------------------------


TROPISM = {"mode": "tropism", "steps": 10, "influences": [{"type": "gravity"}]}
WAYS = {"mode": "waypoints", "waypoints": [{"distance": 0.1, "direction": [1, 0, 0]}]}


@pytest.mark.parametrize(
    ("op", "args", "etype", "field"),
    [
        ("grow_path", {"steps": -1}, "invalid_input", "steps"),
        ("grow_path", {"step_length": "nan"}, "invalid_input", "step_length"),
        ("grow_path", {"mode": "spiral"}, "invalid_input", "mode"),
        ("grow_path", {"direction": [0, 0, 0]}, "invalid_input", "direction"),
        (
            "grow_path",
            {"alpha_deg": [1.0, 2.0], "steps": 3},
            "invalid_input",
            "alpha_deg",
        ),
        ("grow_path", {**TROPISM, "W": 1.5}, "invalid_input", "W"),
        ("grow_path", {**TROPISM, "W": "nan"}, "invalid_input", "W"),
        (
            "grow_path",
            {**TROPISM, "influences": [{"type": "wind"}]},
            "invalid_input",
            "influences.0.type",
        ),
        (
            "grow_path",
            {**TROPISM, "influences": [{"type": "noise", "frequency": -1}]},
            "invalid_input",
            "influences.0.frequency",
        ),
        ("grow_path", {"mode": "waypoints", "waypoints": []}, "invalid_input", "waypoints"),
        ("grow_path", {**WAYS, "fillet_steps": 0}, "invalid_input", "fillet_steps"),
        (
            "grow_path",
            {
                "mode": "waypoints",
                "waypoints": [{"distance": 1, "direction": [1, 0, 0], "fillet_steps": 0}],
            },
            "invalid_input",
            "waypoints.0.fillet_steps",
        ),
        (
            "grow_path",
            {"mode": "waypoints", "waypoints": [{"distance": -1, "direction": [1, 0, 0]}]},
            "invalid_input",
            "waypoints.0.distance",
        ),
        (
            "grow_path",
            {"steps": 999_999, "sweep_radius": 0.1, "segments": 512},
            "limit_exceeded",
            "result",
        ),
        ("grow_path", {"sweep_radius": -0.1}, "invalid_input", "sweep_radius"),
        ("build_shell", {"segments": 2}, "invalid_input", "segments"),
        (
            "build_shell",
            {"profiles": [{"z_norm": 0.5, "rx": 1, "ry": 1}, {"z_norm": 0.2, "rx": 1, "ry": 1}]},
            "invalid_input",
            "profiles[1].z_norm",
        ),
        (
            "build_shell",
            {"profiles": [{"z_norm": 0, "rx": 1, "ry": 1}, {"z_norm": 1, "rx": -1, "ry": 1}]},
            "invalid_input",
            "profiles.1.rx",
        ),
        ("build_shell", {"unit": 0}, "invalid_input", "unit"),
        ("build_helix", {"steps": 1}, "invalid_input", "steps"),
        ("build_helix", {"strand_radius": 2.0}, "invalid_input", "strand_radius"),
        ("build_helix", {"strands": 4}, "invalid_input", "strands"),
        ("build_helix", {"strands": 3, "rungs": True}, "invalid_input", "rungs"),
        ("build_helix", {"preset": "custom", "rise": 0.1}, "invalid_input", "twist_deg"),
        ("build_helix", {"preset": "alpha"}, "invalid_input", "preset"),
        ("build_vertebral_column", {"count": 0}, "invalid_input", "count"),
        ("build_vertebral_column", {"angles_deg": [1, 2]}, "invalid_input", "angles_deg"),
        ("build_vertebral_column", {"spacing": -1}, "invalid_input", "spacing"),
        ("run_preset", {"name": "nope"}, "invalid_input", "name"),
        ("curve_points", {"name": "Keep"}, "invalid_input", "name"),
        ("curve_points", {"name": "Nope"}, "not_found", "name"),
    ],
)
def test_bad_input_is_refused_naming_the_field_and_the_scene_is_unchanged(
    clean, op, args, etype, field
) -> None:
    clean.call("build_shell", {"name": "Keep"})
    clean.call("grow_path", {"name": "KeepPath"})
    before, _ = clean.call("scene_info")
    memory = clean.call("memory_stats")[0]["datablocks"]
    with pytest.raises(BridgeError) as exc:
        clean.call(op, args)
    assert (exc.value.etype, exc.value.field) == (etype, field), exc.value.message
    after, _ = clean.call("scene_info")
    assert after["objects"] == before["objects"]
    assert clean.call("memory_stats")[0]["datablocks"] == memory


# -- the contract, for a direct client (no MCP server) -------------------------------------------


@pytest.mark.parametrize(
    ("args", "field", "words"),
    [
        ({**TROPISM, "influences": [{"type": "noise", "frequncy": 5}]}, "influences.0.frequncy", "unknown"),
        ({**WAYS, "waypoints": [{"distance": 0.1, "direction": [1, 0, 0], "fillets": 2}]}, "waypoints.0.fillets", "unknown"),
        ({**TROPISM, "influences": [{"type": "gravity", "position": [0, 0, 1]}]}, "influences.0", "position"),
        ({**TROPISM, "influences": [{"type": "light"}]}, "influences.0", "position"),
        ({"stepz": 10}, "stepz", "unknown"),
    ],
)  # fmt: skip
def test_a_direct_call_with_an_unknown_or_foreign_nested_key_is_refused_naming_it(
    clean, args, field, words
) -> None:
    before = clean.call("scene_info")[0]["objects"]
    with pytest.raises(BridgeError) as exc:
        clean.call("grow_path", args)
    assert (exc.value.etype, exc.value.field) == ("invalid_input", field), exc.value.message
    assert words in exc.value.message
    assert clean.call("scene_info")[0]["objects"] == before


def test_a_string_false_for_a_bool_is_false_not_silently_true(clean) -> None:
    res, _ = clean.call(
        "grow_path", {"steps": 10, "sweep_radius": 0.01, "segments": 8, "caps": "false"}
    )
    assert res["tube"]["stats"]["boundary_edges"] == 2 * 8  # open ends: not capped
    res, _ = clean.call("build_helix", {"steps": 10, "sweep": "false", "name": "Curves"})
    assert res["objects"][0]["materials"] == ["Helix_Rungs"]  # rungs only, no strand tubes
    with pytest.raises(BridgeError) as exc:
        clean.call("build_shell", {"cap_apex": "maybe"})
    assert (exc.value.etype, exc.value.field) == ("invalid_input", "cap_apex")


def test_the_recipe_holds_the_complete_validated_arguments(clean) -> None:
    clean.call("grow_path", {"beta_deg": 5, "steps": 20, "name": "R"})
    args = clean.call("object_info", {"name": "R"})[0]["recipe"]["args"]
    assert args["mode"] == "propagate" and args["beta_deg"] == 5 and args["step_length"] == 0.01
    assert args["caps"] is True and args["influences"] == []
