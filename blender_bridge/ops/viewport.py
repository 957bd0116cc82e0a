"""viewport_screenshot: the 3D Viewport as the person at the screen sees it (GUI Blender only).

Blender's own "Save Screenshot (Editor)" operator captures one area of a window; it runs here
with a context override naming the largest 3D Viewport, writes a temporary PNG, and the bytes
travel back as an attachment (like render_views). A headless Blender has no window to
capture (the operator's poll refuses in background mode), so there the operation answers with
an error value that points to render_views / render_preview instead.
"""

from __future__ import annotations

from typing import Any

import bpy

from recipes.errors import ToolError

from .. import protocol
from ..contracts.scene import NoArgs
from ..dispatch import Request, operation
from ..tempfiles import written_bytes


def _largest_view3d() -> tuple[Any, Any, Any] | None:
    """(window, area, main region) of the largest 3D Viewport in any window, or None."""
    best = None
    best_size = -1
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            if area.type != "VIEW_3D":
                continue
            region = next((r for r in area.regions if r.type == "WINDOW"), None)
            if region is not None and area.width * area.height > best_size:
                best, best_size = (window, area, region), area.width * area.height
    return best


def _view_info(area: Any, region: Any) -> dict[str, Any]:
    """What the capture shows: sizes (px), where the view region lies, how the view looks."""
    space = area.spaces.active
    r3d = space.region_3d
    # Image rows run top-down, Blender's window coordinates bottom-up.
    top = (area.y + area.height) - (region.y + region.height)
    return {
        "width": area.width,
        "height": area.height,
        "view_region": {
            "x": region.x - area.x,
            "y": top,
            "width": region.width,
            "height": region.height,
        },
        "perspective": r3d.view_perspective,  # PERSP, ORTHO or CAMERA
        "view_location": list(r3d.view_location),
        "view_distance": float(r3d.view_distance),
        "shading": space.shading.type,  # WIREFRAME, SOLID, MATERIAL, RENDERED
    }


@operation("viewport_screenshot", args=NoArgs)
def viewport_screenshot(req: Request) -> dict[str, Any]:
    """Capture the largest 3D Viewport (header and side bars included) as a PNG attachment."""
    if bpy.app.background:
        raise ToolError(
            None,
            "viewport_screenshot needs Blender's interface, and this bridge is headless (no "
            "window to capture); use render_preview for a picture of the scene",
            protocol.UNSUPPORTED,
        )
    found = _largest_view3d()
    if found is None:
        raise ToolError(None, "no 3D Viewport is open in any Blender window", protocol.UNSUPPORTED)
    window, area, region = found

    def write(path: str) -> set[str]:
        with bpy.context.temp_override(
            window=window, screen=window.screen, area=area, region=region
        ):
            return bpy.ops.screen.screenshot_area(filepath=path)

    data, status = written_bytes(write, ".png", "bp_viewport_")
    if "FINISHED" not in status or not data.startswith(b"\x89PNG"):
        raise ToolError(None, f"the screenshot failed ({sorted(status)})", protocol.BLENDER_ERROR)
    req.out_attachments["image"] = data
    return _view_info(area, region)
