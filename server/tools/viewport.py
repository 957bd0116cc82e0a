"""viewport_screenshot: what the person at an interactive Blender sees in the 3D Viewport."""

from __future__ import annotations

import io

from PIL import Image

from blender_bridge.contracts.render import ViewportScreenshotArgs, ViewportScreenshotResult

from ..images import fit, png_path_in, to_png
from .base import Output, ToolEnv, tool

GROUP = "render"


@tool(
    "viewport_screenshot",
    ViewportScreenshotArgs,
    ViewportScreenshotResult,
    read_only=True,
    idempotent=True,
    timeout=60.0,
    gui_only=True,
)
def viewport_screenshot(env: ToolEnv, args: ViewportScreenshotArgs) -> Output:
    """Screenshot the 3D Viewport of an attached interactive Blender.

    Shows the scene exactly as the user sees it (their view angle, shading, selection,
    overlays). view_only crops to the view region: it drops the editor's header bar (toolbar
    and sidebar stay where they overlap the view, as they do by default). Only works with the
    Blender Procedural extension running in Blender's interface; the embedded headless
    Blender has no viewport and answers 'unsupported': use render_preview there.
    """
    save = None
    if args.save_path is not None:
        save = png_path_in(env.settings.out_dir, args.save_path)
    res, att = env.call("viewport_screenshot")
    im = Image.open(io.BytesIO(att["image"])).convert("RGB")
    if args.view_only:
        box = res["view_region"]
        x, y = int(box["x"]), int(box["y"])
        crop = (x, y, x + int(box["width"]), y + int(box["height"]))
        # The region lies inside the area; clamp anyway in case of rounding at HiDPI scales.
        crop = (max(crop[0], 0), max(crop[1], 0), min(crop[2], im.width), min(crop[3], im.height))
        if crop[2] > crop[0] and crop[3] > crop[1]:
            im = im.crop(crop)
    scale = args.max_size / max(im.width, im.height)
    if scale < 1:
        im = im.resize(
            (max(round(im.width * scale), 1), max(round(im.height * scale), 1)),
            Image.Resampling.LANCZOS,
        )
    png = fit(to_png(im))
    w, h = Image.open(io.BytesIO(png)).size
    if save is not None:
        save.parent.mkdir(parents=True, exist_ok=True)
        save.write_bytes(png)
    out = ViewportScreenshotResult(
        width=w,
        height=h,
        captured_width=res["width"],
        captured_height=res["height"],
        perspective=res["perspective"],
        shading=res["shading"],
        view_location=res["view_location"],
        view_distance=res["view_distance"],
        image_bytes=len(png),
        saved_path=str(save) if save else None,
    )
    return Output(
        out, f"3D Viewport screenshot, {w}x{h} px ({out.shading}, {out.perspective})", [png]
    )
