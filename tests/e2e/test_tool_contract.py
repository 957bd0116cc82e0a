"""What every tool promises at the MCP edge, checked without Blender (no tool reaches it)."""

from __future__ import annotations

from pathlib import Path

import anyio
from mcp import Client

from server.app import create_server
from server.config import Settings


def _call(tmp_path: Path, name: str, args: dict) -> object:
    async def go() -> object:
        async with Client(create_server(Settings(out_dir=tmp_path))) as c:
            return await c.call_tool(name, args)

    return anyio.run(go)


def test_a_misspelt_argument_is_refused_not_silently_dropped(tmp_path: Path) -> None:
    res = _call(tmp_path, "export_scene", {"fromat": "glb"})
    assert res.is_error
    assert res.structured_content["error"] == {
        "type": "invalid_input",
        "message": "unknown argument(s) fromat; this tool takes: format, path, objects",
        "field": "fromat",
    }


def test_every_tool_has_schemas_annotations_and_a_description(tmp_path: Path) -> None:
    async def go() -> list:
        async with Client(create_server(Settings(out_dir=tmp_path))) as c:
            return (await c.list_tools()).tools

    tools = anyio.run(go)
    assert len(tools) >= 25
    for t in tools:
        assert t.description and t.output_schema and t.annotations is not None, t.name
        assert "ctx" not in t.input_schema.get("properties", {}), t.name
        defs = t.input_schema.get("$defs", {})
        for fname, prop in t.input_schema.get("properties", {}).items():
            # The listing is lean: a field describes itself only where its name, type and
            # limits do not; a number always says its unit (description or a _deg/_s name),
            # unless it is a fraction in [0, 1].
            if "$ref" in prop:
                prop = {**defs[prop["$ref"].rsplit("/", 1)[-1]], **prop}
            assert any(k in prop for k in ("type", "enum", "anyOf")), (t.name, fname)
            if prop.get("type") == "number" and not fname.endswith(("_deg", "_s")):
                fraction = prop.get("minimum") == 0 and prop.get("maximum") == 1
                assert "description" in prop or fraction, (t.name, fname)


def test_preview_save_paths_outside_the_output_directory_are_refused(tmp_path: Path) -> None:
    for bad in ("../escape.png", "/tmp/abs.png", "a/../../x.png"):
        res = _call(tmp_path, "render_preview", {"save_path": bad})
        assert res.is_error and res.structured_content["error"]["field"] == "save_path", bad
