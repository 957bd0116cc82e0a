"""viewport_screenshot on the headless bridge: a clear refusal that points to render_preview.

The capture itself needs Blender's interface (a window to read); see docs/gui.md for what was
and was not checked there.
"""

from __future__ import annotations

from pathlib import Path

import anyio
import pytest

from server.bridge_client import BridgeError

pytestmark = pytest.mark.blender


def test_headless_bridge_refuses_viewport_screenshot_and_names_the_alternative(clean) -> None:
    with pytest.raises(BridgeError) as exc:
        clean.call("viewport_screenshot")
    assert exc.value.etype == "unsupported"
    assert "headless" in exc.value.message and "render_preview" in exc.value.message
    assert clean.call("ping")[0]["pong"]  # and the bridge carries on


def test_mcp_tool_reports_the_refusal_as_an_error_result(bridge, out_dir: Path) -> None:
    from mcp import Client

    from server.app import create_server
    from server.config import Settings

    # The server's own headless Blender has no viewport: the tool is not even listed.
    owned = create_server(
        Settings(out_dir=out_dir, bridge_host=None, bridge_port=None, bridge_token=None),
        bridge=bridge,
    )
    # Attached to a bridge (which may be a GUI Blender), it is listed; a headless one refuses.
    attached = create_server(
        Settings(out_dir=out_dir, bridge_host="127.0.0.1", bridge_port=1, bridge_token="x"),
        bridge=bridge,
    )

    async def flow() -> None:
        async with Client(owned) as c:
            assert "viewport_screenshot" not in {t.name for t in (await c.list_tools()).tools}
        async with Client(attached) as c:
            tools = {t.name: t for t in (await c.list_tools()).tools}
            spec = tools["viewport_screenshot"]
            assert spec.annotations.read_only_hint is True and spec.output_schema
            assert spec.input_schema["properties"]["max_size"]["maximum"] == 4096
            r = await c.call_tool("viewport_screenshot", {})
            assert r.is_error
            assert r.structured_content["error"]["type"] == "unsupported"
            assert "render_preview" in r.content[0].text

    anyio.run(flow)
