"""The extension's operators: start/stop the bridge, copy the MCP settings, renew the token.

Each is a button in the sidebar panel (`panel.py`); the work itself is in `lifecycle.py` and
`state.py`, so scripts and tests can do the same without an operator.
"""

from __future__ import annotations

import bpy

from .lifecycle import mcp_settings, start_bridge, stop_bridge
from .state import addon, load_token


class PROCEDURAL_OT_bridge_start(bpy.types.Operator):
    """Start the MCP bridge: listen for the Blender Procedural MCP server"""

    bl_idname = "procedural.bridge_start"
    bl_label = "Start Bridge"

    def execute(self, context: bpy.types.Context) -> set[str]:
        try:
            host = start_bridge()
        except OSError:
            self.report({"ERROR"}, addon.error)
            return {"CANCELLED"}
        self.report({"INFO"}, f"MCP bridge listening on {host.host}:{host.port}")
        return {"FINISHED"}


class PROCEDURAL_OT_bridge_stop(bpy.types.Operator):
    """Stop the MCP bridge and disconnect its clients"""

    bl_idname = "procedural.bridge_stop"
    bl_label = "Stop Bridge"

    def execute(self, context: bpy.types.Context) -> set[str]:
        stop_bridge()
        return {"FINISHED"}


class PROCEDURAL_OT_copy_token(bpy.types.Operator):
    """Copy the bridge token (BP_BRIDGE_TOKEN for the MCP server) to the clipboard"""

    bl_idname = "procedural.copy_token"
    bl_label = "Copy Token"

    def execute(self, context: bpy.types.Context) -> set[str]:
        context.window_manager.clipboard = load_token()
        self.report({"INFO"}, "bridge token copied")
        return {"FINISHED"}


class PROCEDURAL_OT_copy_settings(bpy.types.Operator):
    """Copy BP_BRIDGE_HOST, BP_BRIDGE_PORT and BP_BRIDGE_TOKEN for the MCP server"""

    bl_idname = "procedural.copy_settings"
    bl_label = "Copy MCP Settings"

    def execute(self, context: bpy.types.Context) -> set[str]:
        context.window_manager.clipboard = mcp_settings()
        self.report({"INFO"}, "MCP server settings copied")
        return {"FINISHED"}


class PROCEDURAL_OT_new_token(bpy.types.Operator):
    """Make a new bridge token; clients using the old one are disconnected"""

    bl_idname = "procedural.new_token"
    bl_label = "New Token"

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        return context.window_manager.invoke_confirm(self, event)

    def execute(self, context: bpy.types.Context) -> set[str]:
        was_running = addon.host is not None
        stop_bridge()
        load_token(renew=True)
        if was_running:
            try:
                start_bridge()
            except OSError:
                self.report({"ERROR"}, addon.error)
                return {"CANCELLED"}
        self.report({"INFO"}, "new bridge token made: give it to the MCP server")
        return {"FINISHED"}


OPERATORS: tuple[type[bpy.types.Operator], ...] = (
    PROCEDURAL_OT_bridge_start,
    PROCEDURAL_OT_bridge_stop,
    PROCEDURAL_OT_copy_token,
    PROCEDURAL_OT_copy_settings,
    PROCEDURAL_OT_new_token,
)
