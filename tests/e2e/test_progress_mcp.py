"""MCP progress notifications and cancellation, through the SDK's client, on a real bridge.

A client that passes a progress callback gets notifications while differential growth, space
colonization and a Cycles render run; a client that abandons a call (the SDK then sends
notifications/cancelled) gets the operation stopped: the next call is answered at once and the
scene holds nothing from the cancelled call.
"""

from __future__ import annotations

import time
from typing import Any

import anyio
import pytest
from mcp import Client, ClientSession, stdio_client

from server.app import create_server
from server.config import Settings

pytestmark = pytest.mark.blender


def _collector() -> tuple[list[tuple[float, float | None, str | None]], Any]:
    seen: list[tuple[float, float | None, str | None]] = []

    async def on_progress(progress: float, total: float | None, message: str | None) -> None:
        seen.append((progress, total, message))

    return seen, on_progress


def test_long_tools_send_progress_notifications(clean) -> None:
    async def go() -> None:
        srv = create_server(Settings(out_dir=clean.settings.out_dir), bridge=clean)
        async with Client(srv) as c:
            seen, cb = _collector()
            r = await c.call_tool(
                "differential_growth", {"preset": "disc", "iterations": 150}, progress_callback=cb
            )
            assert not r.is_error
            values = [p for p, _, _ in seen]
            assert len(values) >= 2 and values == sorted(set(values)), "strictly increasing"
            assert seen[-1][0] == 150 and {t for _, t, _ in seen} == {150}

            seen, cb = _collector()
            r = await c.call_tool(
                "render_preview",
                {"engine": "cycles", "samples": 8, "size": 128, "view": "sheet"},
                progress_callback=cb,
            )
            assert not r.is_error
            values = [p for p, _, _ in seen]
            assert values == sorted(set(values)) and values[-1] == 4
            assert any("sample" in (m or "") for _, _, m in seen)

            seen, cb = _collector()
            r = await c.call_tool(
                "space_colonization",
                {"attractor_count": 3000, "roots": [[0, 0, -0.6]], "step": 0.02},
                progress_callback=cb,
            )
            assert not r.is_error and seen and "nodes" in (seen[-1][2] or "")

    anyio.run(go)


def test_an_abandoned_call_is_cancelled_in_the_bridge(tmp_path) -> None:
    """Over stdio (the real JSON-RPC path: the SDK sends notifications/cancelled when the
    caller gives up): growth stops at its next iteration; a Cycles render, which Blender cannot
    stop midway, gets the headless Blender replaced with the scene restored."""
    from tests.e2e.test_mcp_stdio import server_params

    async def abandon(s: ClientSession, tool: str, args: dict[str, Any], after: float) -> None:
        r = None
        with anyio.move_on_after(after) as scope:
            r = await s.call_tool(tool, args)
        assert scope.cancelled_caught, f"{tool} finished before it could be cancelled: {r}"

    async def scene(s: ClientSession) -> tuple[list[str], int, float]:
        t0 = time.monotonic()
        info = (await s.call_tool("scene_info", {})).structured_content
        names = [o["name"] for o in info["objects"]]
        return names, info["bridge_restarts"], time.monotonic() - t0

    async def go() -> None:
        async with (
            stdio_client(server_params(tmp_path)) as (read, write),
            ClientSession(read, write) as s,
        ):
            await s.initialize()
            r = await s.call_tool("build_vessel", {"spine": [[0, 0, 0], [0, 0, 1]], "name": "Kept"})
            assert not r.is_error
            seen, cb = _collector()
            r = await s.call_tool(
                "differential_growth", {"preset": "disc", "iterations": 100, "name": "Grown"},
                progress_callback=cb,
            )  # fmt: skip
            assert not r.is_error and seen[-1][0] == 100

            growth = {"preset": "disc", "iterations": 10_000, "max_seconds": 600}
            await abandon(s, "differential_growth", growth, 1.5)
            names, restarts, took = await scene(s)
            assert took < 5.0, "the growth went on after the cancel"
            assert names == ["Kept", "Grown"] and restarts == 0

            render = {"engine": "cycles", "samples": 256, "size": 1024}
            await abandon(s, "render_preview", render, 1.5)
            names, restarts, took = await scene(s)
            assert names == ["Kept", "Grown"] and restarts == 1, "restored from the journal"
            assert took < 60.0

    anyio.run(go)
