"""The extension's interface to the timer host: what Blender registers, and the state it shares.

The bridge inside the Blender a person is using is `blender_bridge.timer_host.TimerHost`; this
package is how that person runs it: add-on preferences (address, port, output folder, start
with Blender), a View3D sidebar panel "Procedural" that starts and stops the bridge and shows
what to give the MCP server (host, port, token, with copy buttons), and `register(package)` /
`unregister()`, called by the extension's own `__init__.py` (blender_bridge/extension/).

- `state.py`: the add-on's shared state, its preferences as the bridge reads them, the token
  and the output folder;
- `lifecycle.py`: starting and stopping the bridge, the redraw after a change, the start with
  Blender and the handler that keeps the bridge across opened files;
- `operators.py`, `panel.py`, `preferences.py`: the Blender classes register() adds.
"""

from __future__ import annotations

import bpy

from .lifecycle import autostart_timer, on_load_post, stop_bridge
from .operators import OPERATORS
from .panel import PROCEDURAL_PT_bridge
from .preferences import preferences_class
from .state import addon

_CLASSES: tuple[type, ...] = (*OPERATORS, PROCEDURAL_PT_bridge)


def register(package: str) -> None:
    """Register preferences, operators and the panel for the extension called package."""
    addon.package = package
    addon.classes = [preferences_class(package), *_CLASSES]
    for cls in addon.classes:
        bpy.utils.register_class(cls)
    if on_load_post not in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.append(on_load_post)
    # Preferences are readable once register() returns and Blender is up: decide then.
    bpy.app.timers.register(autostart_timer, first_interval=0.5, persistent=True)


def unregister() -> None:
    """Stop the bridge and remove everything register() added."""
    stop_bridge()
    if bpy.app.timers.is_registered(autostart_timer):
        bpy.app.timers.unregister(autostart_timer)
    if on_load_post in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(on_load_post)
    for cls in reversed(addon.classes):
        bpy.utils.unregister_class(cls)
    addon.classes = []
    addon.package = addon.token = ""
