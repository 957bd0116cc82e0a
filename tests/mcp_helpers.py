"""MCP calls through the SDK's in-memory client, against a given (real) bridge."""

from __future__ import annotations

from typing import Any

import anyio
from mcp import Client

from server.app import create_server
from server.config import Settings


def call_tools(bridge: Any, calls: list[tuple[str, dict]]) -> list:
    """Run (tool, arguments) calls in order on a fresh server over `bridge`; their results."""

    async def go() -> list:
        srv = create_server(Settings(out_dir=bridge.settings.out_dir), bridge=bridge)
        async with Client(srv) as c:
            return [await c.call_tool(name, args) for name, args in calls]

    return anyio.run(go)


def listed_tools(bridge: Any) -> dict:
    """The server's tools by name."""

    async def go() -> dict:
        srv = create_server(Settings(out_dir=bridge.settings.out_dir), bridge=bridge)
        async with Client(srv) as c:
            return {t.name: t for t in (await c.list_tools()).tools}

    return anyio.run(go)
