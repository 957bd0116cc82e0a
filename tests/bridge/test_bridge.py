"""The bridge against a real headless Blender (bpy wheel): meshes, statistics, atomicity, auth."""

from __future__ import annotations

import io
import socket
import struct

import numpy as np
import pytest

from blender_bridge import protocol
from recipes.frames import rotation_minimizing_frames
from recipes.sweep import sweep
from server.bridge_client import BridgeClient, BridgeError

pytestmark = pytest.mark.blender

HELIX = [[float(np.cos(t)), float(np.sin(t)), 0.2 * t] for t in np.linspace(0, 6, 60)]


@pytest.mark.parametrize("builder", ["numpy", "geometry_nodes"])
@pytest.mark.parametrize(
    "extra",
    [
        {},
        {"caps": False},
        {"radii": list(np.linspace(0.2, 0.05, 60))},
        {"section": [[1, 0], [0, 0.5], [-1, 0], [0, -0.5]]},
    ],
)
def test_built_mesh_matches_core_arrays(clean, builder, extra) -> None:
    args = {"spine": HELIX, "radius": 0.1, "segments": 12, "name": "H", "builder": builder, **extra}
    res, _ = clean.call("build_vessel", args)
    _, att = clean.call("mesh_arrays", {"name": res["name"]})
    core = sweep(
        rotation_minimizing_frames(np.array(HELIX)),
        segments=12,
        section=extra.get("section"),
        radius=extra.get("radii", 0.1),
        caps=extra.get("caps", True),
    )
    # The core's arrays are the reference: the numpy builder writes them as they are; Blender's
    # C++ (Geometry Nodes) lays out the same topology and the same positions to float32 rounding.
    if builder == "numpy":
        assert np.array_equal(att["vertices"], core.vertices)
    else:
        assert np.abs(att["vertices"] - core.vertices).max() < 1e-6
    assert np.array_equal(att["corner_verts"], core.corner_verts)
    assert np.array_equal(att["face_starts"], core.face_starts)
    assert np.array_equal(att["face_sizes"], core.face_sizes)


def test_closed_spine_builders_agree(clean) -> None:
    u = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    ring = np.stack([np.cos(u), np.sin(u), 0.3 * np.sin(3 * u)], axis=1).tolist()
    out = {}
    for builder in ("numpy", "geometry_nodes"):
        res, _ = clean.call(
            "build_vessel", {"spine": ring, "closed": True, "builder": builder, "name": builder}
        )
        assert res["stats"]["watertight"]
        out[builder] = clean.call("mesh_arrays", {"name": res["name"]})[1]
    assert np.abs(out["numpy"]["vertices"] - out["geometry_nodes"]["vertices"]).max() < 1e-6
    assert np.array_equal(out["numpy"]["corner_verts"], out["geometry_nodes"]["corner_verts"])


def test_capped_cylinder_volume_and_area_match_closed_form(clean) -> None:
    k, r, h = 64, 0.5, 2.0
    spine = [[0, 0, z] for z in np.linspace(0, h, 9)]
    res, _ = clean.call("build_vessel", {"spine": spine, "radius": r, "segments": k})
    s = res["stats"]
    area_poly = 0.5 * k * r * r * np.sin(2 * np.pi / k)
    side = k * 2 * r * np.sin(np.pi / k) * h
    assert s["watertight"] and s["boundary_edges"] == 0 and s["non_manifold_edges"] == 0
    assert s["volume"] == pytest.approx(area_poly * h, rel=1e-6)
    assert s["area"] == pytest.approx(2 * area_poly + side, rel=1e-6)
    # ... and within the tessellation error of the true cylinder.
    assert s["volume"] == pytest.approx(np.pi * r * r * h, rel=2e-3)


def test_recipe_is_recorded_on_the_object(clean) -> None:
    clean.call("build_vessel", {"spine": HELIX, "radius": 0.05, "name": "Rec"})
    info, _ = clean.call("object_info", {"name": "Rec"})
    assert info["recipe"]["tool"] == "build_vessel"
    assert info["recipe"]["args"]["radius"] == 0.05 and info["recipe"]["version"]


@pytest.mark.parametrize(
    ("args", "etype", "field"),
    [
        ({"spine": [[0, 0, 0]]}, "invalid_input", "spine"),
        ({"spine": [[0, 0, 0], [0, 0, 0]]}, "invalid_input", "spine[1]"),
        ({"spine": [[0, 0, 0], [1, 0, 0]], "radius": -1}, "invalid_input", "radius"),
        ({"spine": [[0, 0, 0], [1, 0, 0]], "segments": 600}, "invalid_input", "segments"),
        (
            {"spine": [[0, 0, 0], [1, 0, 0]], "section": [[0, 0], [1, 1], [1, 0], [0, 1]]},
            "invalid_input",
            "section",
        ),
        ({"spine": [[0, 0, z] for z in range(20000)], "segments": 512}, "limit_exceeded", "result"),
    ],
)
def test_failed_build_leaves_the_scene_unchanged(clean, args, etype, field) -> None:
    clean.call("build_vessel", {"spine": HELIX, "name": "Keep"})
    before, _ = clean.call("scene_info")
    with pytest.raises(BridgeError) as exc:
        clean.call("build_vessel", args)
    assert (exc.value.etype, exc.value.field) == (etype, field)
    after, _ = clean.call("scene_info")
    assert after["objects"] == before["objects"]


def test_delete_with_an_unknown_name_deletes_nothing(clean) -> None:
    clean.call("build_vessel", {"spine": HELIX, "name": "A"})
    with pytest.raises(BridgeError) as exc:
        clean.call("delete_objects", {"names": ["A", "Nope"]})
    assert exc.value.etype == "not_found" and exc.value.field == "names[1]"
    assert [o["name"] for o in clean.call("scene_info")[0]["objects"]] == ["A"]
    clean.call("delete_objects", {"names": ["A"]})
    assert clean.call("scene_info")[0]["count"] == 0


def test_render_returns_a_non_blank_png_of_the_requested_size(clean) -> None:
    from PIL import Image

    clean.call("build_vessel", {"spine": HELIX, "radius": 0.1})
    _res, att = clean.call("render_views", {"views": ["front", "top"], "size": 128})
    for v in ("front", "top"):
        im = np.asarray(Image.open(io.BytesIO(att[f"view_{v}"])).convert("L"), dtype=float)
        assert im.shape == (128, 128)
        assert im.std() > 5  # an object on a background, not a flat image
    # Rendering left nothing behind.
    assert [o["name"] for o in clean.call("scene_info")[0]["objects"]] == ["Vessel"]


def test_export_stays_inside_the_output_directory(clean, out_dir) -> None:
    clean.call("build_vessel", {"spine": HELIX})
    for fmt in ("glb", "obj", "stl", "ply", "blend"):
        res, _ = clean.call("export_scene", {"format": fmt, "path": f"sub/x.{fmt}"})
        assert res["bytes"] > 0 and (out_dir / "sub" / f"x.{fmt}").exists()
    for bad in ("../escape.glb", "/tmp/abs.glb", "sub/../../x.glb"):
        with pytest.raises(BridgeError) as exc:
            clean.call("export_scene", {"format": "glb", "path": bad})
        assert exc.value.field == "path"
    (out_dir / "link").symlink_to("/tmp", target_is_directory=True)
    with pytest.raises(BridgeError):
        clean.call("export_scene", {"format": "glb", "path": "link/x.glb"})


@pytest.mark.parametrize(
    ("args", "etype", "field"),
    [
        ({"format": "blend", "objects": ["E"]}, "invalid_input", "objects"),
        ({"format": "stl", "path": "x.glb"}, "invalid_input", "path"),
        ({"format": "glb", "path": "a\x00b.glb"}, "invalid_input", "path"),
        ({"format": "fbx"}, "invalid_input", "format"),
        ({"format": "glb", "frmat": "obj"}, "invalid_input", "frmat"),
        ({"format": "glb", "objects": ["E", "Nope"]}, "not_found", "objects[1]"),
    ],
)
def test_export_arguments_are_refused_naming_the_field(clean, out_dir, args, etype, field) -> None:
    clean.call("build_vessel", {"spine": HELIX, "name": "E"})
    with pytest.raises(BridgeError) as exc:
        clean.call("export_scene", args)
    assert (exc.value.etype, exc.value.field) == (etype, field)
    res, _ = clean.call("export_scene", {"format": "stl", "path": "noext"})
    assert res["relative_path"] == "noext.stl" and res["objects"] == ["E"] and res["count"] == 1


def _port_token(bridge) -> tuple[int, str]:
    return bridge.process.port, bridge.process.token


def test_bad_token_is_refused_and_bridge_keeps_serving(bridge) -> None:
    port, token = _port_token(bridge)
    with pytest.raises(BridgeError) as exc:
        BridgeClient("127.0.0.1", port, "wrong-token").call("ping")
    assert exc.value.etype == "unauthorized"
    # No operation runs before the handshake.
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        protocol.send(s, {"id": 1, "op": "clear_scene", "args": {}})
        reply = protocol.recv(s)
        assert reply.header["ok"] is False and reply.header["error"]["type"] == "unauthorized"
    assert BridgeClient("127.0.0.1", port, token).call("ping")[0]["pong"]


@pytest.mark.parametrize(
    "payload",
    [
        b"GET / HTTP/1.1\r\n\r\n",
        protocol.PREFIX.pack(protocol.MAGIC, 1 << 30, 0),
        protocol.PREFIX.pack(protocol.MAGIC, 5, 1 << 50) + b"hello",
        protocol.PREFIX.pack(protocol.MAGIC, 4, 0) + b"\xff\xff\xff\xff",
        b"\x00" * 3,
        struct.pack("!4sIQ", b"BPR1", 20, 0) + b'{"op": "hello"',
    ],
)
def test_malformed_frames_never_crash_the_bridge(bridge, payload) -> None:
    port, token = _port_token(bridge)
    with socket.create_connection(("127.0.0.1", port), timeout=15) as s:
        try:
            s.sendall(payload)
            s.shutdown(socket.SHUT_WR)
            s.recv(4096)  # an error frame or a close, never a hang
        except OSError:
            pass  # the bridge closed first: also an answer
    assert BridgeClient("127.0.0.1", port, token).call("ping")[0]["pong"]
