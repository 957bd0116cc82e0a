"""The View3D > Sidebar > Procedural panel: start/stop the bridge, what to give the MCP server.

While the bridge runs it shows the address, the clients and requests so far and the last
call's outcome (redrawn by the host at most every `timer_host.REDRAW_INTERVAL`); stopped, the
address it would listen on and why the last start failed. Always: the token's first
characters with copy and renew buttons, and a button copying the MCP server's settings.
"""

from __future__ import annotations

import bpy

from .operators import (
    PROCEDURAL_OT_bridge_start,
    PROCEDURAL_OT_bridge_stop,
    PROCEDURAL_OT_copy_settings,
    PROCEDURAL_OT_copy_token,
    PROCEDURAL_OT_new_token,
)
from .state import addon, load_token, prefs


class PROCEDURAL_PT_bridge(bpy.types.Panel):
    """View3D > Sidebar > Procedural: start/stop the bridge, what to give the MCP server."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Procedural"
    bl_label = "MCP Bridge"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        host = addon.host
        if host is not None and host.running:
            layout.operator(PROCEDURAL_OT_bridge_stop.bl_idname, icon="PAUSE")
            col = layout.column(align=True)
            col.label(text=f"{host.host}:{host.port}", icon="LINKED")
            col.label(text=f"{host.clients} client(s), {host.requests} request(s)")
            if host.last_op:
                col.label(
                    text=f"Last: {host.last_op}", icon="CHECKMARK" if host.last_ok else "ERROR"
                )
        else:
            layout.operator(PROCEDURAL_OT_bridge_start.bl_idname, icon="PLAY")
            pref = prefs()
            layout.label(text=f"{pref.host}:{pref.port or 'any port'}", icon="UNLINKED")
            if addon.error:
                layout.label(text=addon.error, icon="ERROR")
        box = layout.box()
        box.label(text="For the MCP server:")
        row = box.row(align=True)
        token = load_token()
        row.label(text=f"Token: {token[:6]}…")
        row.operator(PROCEDURAL_OT_copy_token.bl_idname, text="", icon="COPYDOWN")
        row.operator(PROCEDURAL_OT_new_token.bl_idname, text="", icon="FILE_REFRESH")
        box.operator(PROCEDURAL_OT_copy_settings.bl_idname, icon="COPYDOWN")
