"""The MCP server: every declared tool registered on the SDK's MCPServer, over one bridge."""

from __future__ import annotations

import gc
import importlib
import pkgutil
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from mcp.server.auth.provider import OAuthAuthorizationServerProvider, TokenVerifier
from mcp.server.auth.settings import AuthSettings
from mcp.server.mcpserver import MCPServer
from mcp.types import ToolAnnotations

from recipes import __version__

from . import schema, tools
from .bridge import Bridge
from .config import Settings
from .guidance import register_guidance
from .tool_docs import register_tool_docs
from .tools.base import TOOLS, ToolSpec, listed_schema, make_function
from .tools.code import CODE_TOOL

INSTRUCTIONS = """\
Procedural modeling in a real Blender. Units are metres. Typical loop: build a shape
(build_vessel, ...), read the statistics in the result (watertight, volume, boundary edges),
look at render_preview, fix with edit_object (re-runs the recorded call with a few arguments
changed), then export_scene. Errors name the field and the limit; a failed call leaves the scene
unchanged. Which technique fits a request: suggest_technique, pages at technique://index.
A tool's full manual (method, caveats, result fields): the resource tool://NAME. Every tool
takes timeout_s (listed where a call can run long): the call's time limit in seconds (default
the tool's own, capped by the server's BP_CALL_TIMEOUT); when it passes, the bridge is
restarted with the scene restored. Unknown arguments are refused, naming them. A few expert
knobs (a call's own vertex cap, boolean solvers, tessellation levels, tolerances) are left
out of the listing; tool://NAME lists every argument, and calls accept them."""


def load_tools() -> None:
    """Import every module in server/tools so each declares its tools."""
    for info in pkgutil.iter_modules(tools.__path__):
        importlib.import_module(f"{tools.__name__}.{info.name}")


def selected_tools(settings: Settings) -> list[ToolSpec]:
    """The tools this server lists: every group, or those named by --tools / BP_TOOLS.
    execute_blender_code only when enabled (BP_ALLOW_CODE=1, --allow-code); tools only an
    interactive Blender answers (viewport_screenshot) only when attached to a bridge, since
    the headless Blender the server starts has no viewport."""
    load_tools()
    known = {spec.group for spec in TOOLS.values()}
    wanted = settings.tool_groups
    if wanted is not None and (unknown := set(wanted) - known - {"all"}):
        raise ValueError(
            f"unknown tool group(s) {', '.join(sorted(unknown))}; groups: {', '.join(sorted(known))}"
        )
    return [
        spec
        for spec in TOOLS.values()
        if (spec.name != CODE_TOOL or settings.allow_code)
        and (settings.attach or not spec.gui_only)
        and (wanted is None or "all" in wanted or spec.group in wanted)
    ]


def listed_description(doc: str) -> str:
    """The first paragraph of a tool's docstring; the rest is in its tool://NAME resource."""
    return doc.split("\n\n", 1)[0].replace("\n", " ").strip()


def listed_annotations(spec: ToolSpec) -> ToolAnnotations:
    """The MCP hints that differ from the spec's defaults (readOnly and idempotent default to
    false; destructive and openWorld default to true, so they are said)."""
    a = spec.annotations
    return ToolAnnotations(
        read_only_hint=a.read_only_hint or None,
        idempotent_hint=a.idempotent_hint or None,
        # Meaningful only for a tool that changes things (MCP: "if readOnlyHint is false").
        destructive_hint=None if a.read_only_hint else a.destructive_hint,
        open_world_hint=False,
    )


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
        if owns_bridge and settings.prestart and not settings.attach:
            bridge.warm_up()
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
    specs = selected_tools(settings)
    for spec in specs:
        server.add_tool(
            make_function(spec, bridge, settings),
            name=spec.name,
            description=listed_description(spec.description),
            annotations=listed_annotations(spec),
            structured_output=True,
        )
        # The listing carries the lean schemas (server/schema.py), not the SDK's generated ones.
        registered = server._tool_manager.get_tool(spec.name)
        assert registered is not None
        registered.parameters = listed_schema(spec.args, spec.timeout)
        registered.__dict__["output_schema"] = schema.output_schema(spec.result)
    register_guidance(server)
    register_tool_docs(server, specs)
    server.bridge = bridge  # type: ignore[attr-defined]  # for the CLI and tests
    return server


def freeze_startup_objects() -> None:
    """Set every object alive now out of the garbage collector's walks (gc.freeze): the
    modules, models and schemas loaded at start (~140k objects) live as long as the process,
    and a full collection that walks them takes 60-75 ms, which otherwise lands on one of
    the first tool calls (docs/facts.md). Call it once the server is built, before serving."""
    gc.freeze()
