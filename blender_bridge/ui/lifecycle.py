"""Starting and stopping the bridge from the interface, and keeping it across opened files.

`start_bridge` builds a `TimerHost` from the preferences (each successful mutating call one
undo step, the panel redrawn when clients or counters change) and registers its timer;
`stop_bridge` closes it. `on_load_post` and `autostart_timer` are what register() hooks into
Blender: the first keeps a running bridge's timer alive after a file is opened, and both start
the bridge when "Start with Blender" asks for it.
"""

from __future__ import annotations

import logging
from typing import Any

import bpy

from .. import dispatch
from ..timer_host import TimerHost, push_undo_step
from .state import addon, load_token, output_dir, prefs

log = logging.getLogger(__name__)


def start_bridge() -> TimerHost:
    """Start listening with the current preferences (a running bridge is returned as is).

    Raises OSError when the address cannot be bound (port in use); the panel shows it.
    """
    if addon.host is not None and addon.host.running:
        return addon.host
    from recipes import __version__

    pref = prefs()
    dispatch.load_operations()
    settings = dispatch.Settings(
        out_dir=output_dir(), max_vertices=int(pref.max_vertices), version=__version__
    )
    try:
        host = TimerHost(
            load_token(),
            settings,
            pref.host,
            int(pref.port),
            after_mutation=push_undo_step,
            on_change=tag_redraw,
        )
    except OSError as exc:
        addon.error = f"cannot listen on {pref.host}:{pref.port}: {exc.strerror or exc}"
        tag_redraw()
        raise
    host.start()
    addon.host, addon.error = host, ""
    log.info("bridge listening on %s:%d", host.host, host.port)
    tag_redraw()
    return host


def stop_bridge() -> None:
    if addon.host is not None:
        addon.host.close()
        addon.host = None
        log.info("bridge stopped")
    tag_redraw()


def current_host() -> TimerHost | None:
    return addon.host


def mcp_settings() -> str:
    """The environment the MCP server needs to attach to this bridge, one line."""
    host = addon.host
    addr = host.host if host else prefs().host
    port = host.port if host else prefs().port
    return f"BP_BRIDGE_HOST={addr} BP_BRIDGE_PORT={port} BP_BRIDGE_TOKEN={load_token()}"


def tag_redraw() -> None:
    """Redraw the 3D Viewports' sidebars, where the panel lives (state changed in a timer).

    Only the sidebar region: redrawing the whole viewport after every request would cost a
    full scene draw each time.
    """
    wm = bpy.context.window_manager
    if wm is None:
        return
    for window in wm.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                for region in area.regions:
                    if region.type == "UI":
                        region.tag_redraw()


def autostart() -> None:
    """Start the bridge if the preference asks for it (a timer: once Blender is ready)."""
    if prefs().start_with_blender and (addon.host is None or not addon.host.running):
        try:
            start_bridge()
        except OSError as exc:
            log.warning("bridge did not start with Blender: %s", exc)


@bpy.app.handlers.persistent
def on_load_post(*_args: Any) -> None:
    """After a file is opened: keep a running bridge's timer alive, or start it if asked."""
    host = addon.host
    if host is not None and host.running:
        host.start()  # no-op while the persistent timer is registered
    else:
        autostart()


def autostart_timer() -> None:
    autostart()
    return None  # one shot
