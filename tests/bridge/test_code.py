"""execute_code / execute_blender_code against a real headless Blender: off by default, stdout
captured, `result` returned (JSON or repr), a failing snippet leaves nothing it created."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import anyio
import pytest

from server.bridge_client import BridgeError
from tests.conftest import require_blender

pytestmark = pytest.mark.blender

HELIX = [[float(i % 2) * 0.1, 0.0, 0.05 * i] for i in range(12)]


@pytest.fixture(scope="session")
def code_bridge(tmp_path_factory: pytest.TempPathFactory) -> Iterator[object]:
    """A second headless Blender, started the way `serve --allow-code` starts one."""
    require_blender()
    from server.bridge import Bridge
    from server.config import Settings

    out = tmp_path_factory.mktemp("bp_code_out")
    b = Bridge(
        Settings(
            out_dir=out, bridge_host=None, bridge_port=None, bridge_token=None, allow_code=True
        )
    )
    b.start()
    yield b
    b.stop()


@pytest.fixture
def code_clean(code_bridge: object) -> object:
    code_bridge.call("clear_scene")  # type: ignore[attr-defined]
    return code_bridge


def run(bridge: object, code: str) -> dict:
    res, _ = bridge.call("execute_code", {"code": code})  # type: ignore[attr-defined]
    return res


def test_code_is_refused_by_a_default_bridge_with_how_to_enable(clean) -> None:
    with pytest.raises(BridgeError) as exc:
        clean.call("execute_code", {"code": "result = 1"})
    assert exc.value.etype == "disabled" and exc.value.field == "code"
    assert "BP_ALLOW_CODE=1" in exc.value.message and "--allow-code" in exc.value.message


def test_stdout_is_captured_and_result_returned(code_clean) -> None:
    res = run(
        code_clean,
        "import bpy\nprint('hello'); print('world')\n"
        "result = {'n': len(bpy.context.scene.objects), 'v': bpy.app.version_string}",
    )
    assert res["stdout"] == "hello\nworld\n"
    assert res["result"]["n"] == 0 and res["result"]["v"].startswith("5.")
    assert res["result_is_repr"] is False and res["created"] == [] and res["removed"] == []


def test_a_non_json_result_comes_back_as_its_repr(code_clean) -> None:
    res = run(code_clean, "from mathutils import Vector\nresult = Vector((1, 2, 3))")
    assert res["result_is_repr"] is True
    assert res["result"].startswith("Vector((1.0, 2.0, 3.0)")
    nan = run(code_clean, "result = float('nan')")
    assert nan["result_is_repr"] is True and nan["result"] == "nan"


def test_created_objects_are_reported_and_stay(code_clean) -> None:
    res = run(
        code_clean,
        "import bpy\nme = bpy.data.meshes.new('M')\nob = bpy.data.objects.new('FromCode', me)\n"
        "bpy.context.scene.collection.objects.link(ob)\nresult = ob.name",
    )
    assert res["created"] == ["FromCode"] and res["result"] == "FromCode"
    info, _ = code_clean.call("object_info", {"name": "FromCode"})
    assert info["recipe"] is None  # code-made objects carry no recipe


def test_a_failing_snippet_removes_every_datablock_it_created(code_clean) -> None:
    code_clean.call("build_vessel", {"spine": HELIX, "name": "Keep"})
    count = "import bpy\nresult = [len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.materials)]"
    before = run(code_clean, count)["result"]
    with pytest.raises(BridgeError) as exc:
        run(
            code_clean,
            "import bpy\nprint('made it this far')\n"
            "me = bpy.data.meshes.new('Tmp')\nob = bpy.data.objects.new('Tmp', me)\n"
            "bpy.context.scene.collection.objects.link(ob)\nbpy.data.materials.new('TmpMat')\n"
            "def f():\n    raise ValueError('boom')\nf()\n",
        )
    e = exc.value
    assert e.etype == "code_error" and e.field == "code"
    assert "ValueError: boom" in e.message and "line 9" in e.message and "line 8, in f" in e.message
    assert "made it this far" in e.message
    assert run(code_clean, count)["result"] == before
    names = [o["name"] for o in code_clean.call("scene_info")[0]["objects"]]
    assert names == ["Keep"]


def test_syntax_errors_and_sys_exit_are_errors_not_crashes(code_clean) -> None:
    with pytest.raises(BridgeError) as exc:
        run(code_clean, "def (:\n")
    assert exc.value.etype == "invalid_input" and "line 1" in exc.value.message
    with pytest.raises(BridgeError) as exc:
        run(code_clean, "import sys\nsys.exit(3)")
    assert exc.value.etype == "code_error" and "SystemExit" in exc.value.message
    assert run(code_clean, "result = 'still here'")["result"] == "still here"


def test_an_oversized_result_is_refused(code_clean) -> None:
    with pytest.raises(BridgeError) as exc:
        run(code_clean, "result = 'x' * 400000")
    assert exc.value.etype == "limit_exceeded" and exc.value.field == "result"


# --- through MCP ---------------------------------------------------------------------------


class SharedBridge:
    """A session bridge lent to an MCP server: the server's lifespan must not stop it."""

    def __init__(self, bridge: object) -> None:
        self._bridge = bridge

    def __getattr__(self, name: str) -> object:
        return getattr(self._bridge, name)

    def stop(self) -> None:
        pass


def server_for(bridge: object, out_dir: Path, allow_code: bool):
    from server.app import create_server
    from server.config import Settings

    settings = Settings(
        out_dir=out_dir,
        bridge_host=None,
        bridge_port=None,
        bridge_token=None,
        allow_code=allow_code,
    )
    return create_server(settings, bridge=SharedBridge(bridge))  # type: ignore[arg-type]


def test_the_tool_exists_only_when_enabled_and_scene_info_says_so(
    clean, code_clean, tmp_path
) -> None:
    from mcp import Client

    async def flow() -> None:
        async with Client(server_for(clean, tmp_path, allow_code=False)) as c:
            names = {t.name for t in (await c.list_tools()).tools}
            assert "execute_blender_code" not in names
            info = await c.call_tool("scene_info", {})
            assert info.structured_content["code_execution"] is False
        async with Client(server_for(code_clean, tmp_path, allow_code=True)) as c:
            tools = {t.name: t for t in (await c.list_tools()).tools}
            tool = tools["execute_blender_code"]
            assert tool.annotations.destructive_hint is True
            assert not tool.annotations.read_only_hint  # false: omitted by the lean listing
            info = await c.call_tool("scene_info", {})
            assert info.structured_content["code_execution"] is True
            r = await c.call_tool(
                "execute_blender_code", {"code": "print('hi')\nresult = [1, 2.5, 'x']"}
            )
            assert not r.is_error, r.content
            assert r.structured_content["result"] == [1, 2.5, "x"]
            assert r.structured_content["stdout"] == "hi\n"
            bad = await c.call_tool("execute_blender_code", {"code": "1/0"})
            assert bad.is_error and "ZeroDivisionError" in bad.content[0].text
            assert bad.structured_content["error"]["field"] == "code"

    anyio.run(flow)


# --- results that grow with the scene stay small -----------------------------------------------

MANY = 250


def _result_bytes(res) -> int:
    text = sum(len(c.text.encode()) for c in res.content if c.type == "text")
    return text + len(json.dumps(res.structured_content).encode())


def test_a_scene_of_many_objects_gives_small_results_and_the_full_list_on_request(
    code_clean, tmp_path
) -> None:
    from mcp import Client

    made = run(
        code_clean,
        "import bpy\n"
        f"for i in range({MANY}):\n"
        "    ob = bpy.data.objects.new(f'Empty_with_a_rather_long_name_{i:04d}', None)\n"
        "    bpy.context.scene.collection.objects.link(ob)\n"
        "print('x' * 100_000)\n",
    )
    assert made["created_count"] == MANY and len(made["created"]) == 50
    assert len(made["stdout"]) <= 6_100 and made["stdout"].endswith("x\n")
    out_dir = code_clean.settings.out_dir

    async def flow() -> None:
        async with Client(server_for(code_clean, out_dir, allow_code=True)) as c:
            r = await c.call_tool("scene_info", {})
            assert not r.is_error, r.content
            info = r.structured_content
            assert info["count"] == MANY and info["truncated"] is True
            assert len(info["objects"]) == 100 and info["full_path"] is None
            assert _result_bytes(r) < 20_000 and "full_to" in r.content[0].text
            r = await c.call_tool("scene_info", {"full_to": "listing/scene.json"})
            assert not r.is_error, r.content
            path = Path(r.structured_content["full_path"])
            assert path == (out_dir / "listing" / "scene.json").resolve()
            every = json.loads(path.read_text())
            assert every["count"] == MANY and len(every["objects"]) == MANY
            listed = [o["name"] for o in r.structured_content["objects"]]
            assert [o["name"] for o in every["objects"][:100]] == listed
            for bad in ("../out.json", "/tmp/abs.json", "listing/scene.txt", "a\x00.json"):
                r = await c.call_tool("scene_info", {"full_to": bad})
                assert r.is_error and r.structured_content["error"]["field"] == "full_to", bad
            r = await c.call_tool("export_scene", {"format": "glb", "path": "many.glb"})
            assert not r.is_error, r.content
            assert r.structured_content["count"] == MANY
            assert len(r.structured_content["objects"]) == 100 and _result_bytes(r) < 20_000
            names = [o["name"] for o in every["objects"]]
            r = await c.call_tool("delete_objects", {"names": names})
            assert not r.is_error, r.content
            assert r.structured_content["count"] == MANY
            assert r.structured_content["deleted"] == names[:100] and _result_bytes(r) < 20_000
            r = await c.call_tool("execute_blender_code", {"code": "result = 'y' * 9000"})
            assert r.is_error and r.structured_content["error"]["type"] == "limit_exceeded"

    anyio.run(flow)
    assert code_clean.call("scene_info")[0]["count"] == 0


def test_reports_measured_in_place_equal_the_copied_read_back(code_clean) -> None:
    """object_report measures Blender's own arrays in place (meshes.mesh_view); mesh_arrays
    copies them out. On a moved object with a modifier (the evaluated, world-space path) and
    on a plain one, the two agree with each other and with mesh_stats run here on the
    copies."""
    from recipes.measure import mesh_stats
    from recipes.mesh import MeshArrays

    spine = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.2], [2.0, 0.5, 0.0], [3.0, 1.0, 0.4]]
    code_clean.call("build_vessel", {"spine": spine, "radius": 0.2, "name": "Plain"})
    code_clean.call("build_vessel", {"spine": spine, "radius": 0.2, "name": "Moved"})
    run(
        code_clean,
        "import bpy\no = bpy.data.objects['Moved']\no.location = (1.5, -2.0, 0.25)\n"
        "o.rotation_euler = (0.3, 0.0, 1.1)\no.modifiers.new('s', 'SUBSURF').levels = 1\n",
    )
    for name in ("Plain", "Moved"):
        info, _ = code_clean.call("object_info", {"name": name})
        copied, att = code_clean.call("mesh_arrays", {"name": name})
        mesh = MeshArrays(
            vertices=att["vertices"], corner_verts=att["corner_verts"],
            face_starts=att["face_starts"], face_sizes=att["face_sizes"], edges=att["edges"],
        )  # fmt: skip
        assert info["stats"] == copied["stats"] == mesh_stats(mesh)
    plain, _ = code_clean.call("object_info", {"name": "Plain"})
    moved, _ = code_clean.call("object_info", {"name": "Moved"})
    assert moved["stats"]["vertices"] > plain["stats"]["vertices"]  # the modifier's mesh
    assert moved["stats"]["bbox_min"] != plain["stats"]["bbox_min"]  # in world space


def test_the_headless_bridge_keeps_its_startup_objects_out_of_the_collector(code_clean) -> None:
    """The headless host freezes what it loaded before serving (gc.freeze: bpy's and our
    modules), so no full collection walks them during a call (docs/facts.md)."""
    res = run(code_clean, "import gc\nresult = gc.get_freeze_count()")
    assert res["result"] > 10_000
