"""The MCP server: every declared tool registered on the SDK's MCPServer, over one bridge."""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from mcp.server.auth.provider import OAuthAuthorizationServerProvider, TokenVerifier
from mcp.server.auth.settings import AuthSettings
from mcp.server.mcpserver import MCPServer

from recipes import __version__

from . import tools
from .bridge import Bridge
from .config import Settings
from .guidance import register_guidance
from .tools.base import TOOLS, make_function
from .tools.code import CODE_TOOL

INSTRUCTIONS = """\
Procedural modeling in a real Blender. Units are metres. Typical loop: build a shape
(build_vessel, ...), read the statistics in the result (watertight, volume, boundary edges),
look at render_preview, fix with edit_object (re-runs the recorded call with a few arguments
changed), then export_scene. Errors name the field and the limit; a failed call leaves the scene
unchanged. Which technique fits a request: suggest_technique, pages at technique://index."""


def load_tools() -> None:
    """Import every module in server/tools so each declares its tools."""
    for info in pkgutil.iter_modules(tools.__path__):
        importlib.import_module(f"{tools.__name__}.{info.name}")


def create_server(
    settings: Settings | None = None,
    bridge: Bridge | None = None,
    *,
    auth: AuthSettings | None = None,
    auth_server_provider: OAuthAuthorizationServerProvider[Any, Any, Any] | None = None,
    token_verifier: TokenVerifier | None = None,
) -> MCPServer:
    """The MCP server with every tool; `auth` and one of the other two protect HTTP transports."""
    settings = settings or Settings()
    settings.out_dir.mkdir(parents=True, exist_ok=True)
    owns_bridge = bridge is None
    bridge = bridge or Bridge(settings)

    @asynccontextmanager
    async def lifespan(_: MCPServer) -> AsyncIterator[None]:
        try:
            yield None
        finally:
            if owns_bridge:  # a bridge handed in (tests, embedding) belongs to the caller
                bridge.stop()

    server = MCPServer(
        name="blender-procedural",
        version=__version__,
        instructions=INSTRUCTIONS,
        lifespan=lifespan,
        auth=auth,
        auth_server_provider=auth_server_provider,
        token_verifier=token_verifier,
    )
    load_tools()
    for spec in TOOLS.values():
        if spec.name == CODE_TOOL and not settings.allow_code:
            continue  # the escape hatch exists only when enabled (BP_ALLOW_CODE=1, --allow-code)
        server.add_tool(
            make_function(spec, bridge, settings),
            name=spec.name,
            title=spec.annotations.title,
            description=spec.description,
            annotations=spec.annotations,
            structured_output=True,
        )
    register_guidance(server)
    server.bridge = bridge  # type: ignore[attr-defined]  (for the CLI and tests)
    return server
