"""The extension's preferences: address, port, output folder, vertex cap, start with Blender.

The class is made per registration because its bl_idname must be the extension's module name,
known only when Blender calls register(); its defaults are `state.Defaults`, which the bridge
also uses when no preferences are registered.
"""

from __future__ import annotations

from typing import Any

import bpy

from .state import Defaults


def preferences_class(package: str) -> type[bpy.types.AddonPreferences]:
    """Add-on preferences for this extension (bl_idname must be the extension's module)."""

    def draw(self: Any, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "host")
        layout.prop(self, "port")
        layout.prop(self, "out_dir")
        layout.prop(self, "max_vertices")
        layout.prop(self, "start_with_blender")
        layout.label(text="Changes apply the next time the bridge starts.", icon="INFO")

    d = Defaults()
    return type(
        "PROCEDURAL_AP_preferences",
        (bpy.types.AddonPreferences,),
        {
            "bl_idname": package,
            "draw": draw,
            "__annotations__": {
                "host": bpy.props.StringProperty(
                    name="Address",
                    description="Address to listen on. Keep 127.0.0.1 unless the MCP server "
                    "runs elsewhere: the token is the only protection and nothing is encrypted",
                    default=d.host,
                ),
                "port": bpy.props.IntProperty(
                    name="Port",
                    description="TCP port to listen on (0: any free port, shown in the panel)",
                    default=d.port,
                    min=0,
                    max=65535,
                ),
                "out_dir": bpy.props.StringProperty(
                    name="Output Folder",
                    description="Where exports are written (paths are confined to it). Empty: "
                    "a folder in this extension's user directory. Use the MCP server's "
                    "BP_OUT_DIR to keep them in one place",
                    default=d.out_dir,
                    subtype="DIR_PATH",
                ),
                "max_vertices": bpy.props.IntProperty(
                    name="Vertex Cap",
                    description="Largest mesh one tool call may create",
                    default=d.max_vertices,
                    min=1000,
                ),
                "start_with_blender": bpy.props.BoolProperty(
                    name="Start with Blender",
                    description="Start the bridge when Blender starts (and keep it running "
                    "across opened files)",
                    default=d.start_with_blender,
                ),
            },
        },
    )
