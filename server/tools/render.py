"""render_preview: a picture of the scene for the agent's render-inspect-fix loop."""

from __future__ import annotations

import io

from PIL import Image

from blender_bridge.contracts.render import (
    SHEET,
    RenderPreviewArgs,
    RenderResult,
    RenderViewsArgs,
)

from ..images import compose_sheet, fit, png_path_in
from .base import Output, ToolEnv, tool

GROUP = "render"


@tool(
    "render_preview",
    RenderPreviewArgs,
    RenderResult,
    read_only=True,
    idempotent=True,
    timeout=300.0,
)
def render_preview(env: ToolEnv, args: RenderPreviewArgs) -> Output:
    """Render objects (default: all) to a PNG from an auto-framed camera.

    Views: three_quarter, front, side, top, or 'sheet' (a 2x2 of all four). Returns the PNG as
    image content (kept well under MCP's 1 MB message limit) plus the cameras used and the
    first 100 objects shown (`count`: all of them). Workbench (~0.2 s) by default; Cycles CPU
    on request. The scene is not modified. Progress notifications per view and, with Cycles,
    per sample; cancelling the call stops the render within about a second.
    """
    views = SHEET if args.view == "sheet" else [args.view]
    per_view = args.size // 2 if args.view == "sheet" else args.size
    save = None
    if args.save_path is not None:
        save = png_path_in(env.settings.out_dir, args.save_path)
    call = RenderViewsArgs(
        objects=args.objects,
        views=views,
        size=max(per_view, 64),
        engine=args.engine,
        samples=args.samples,
    )
    res, att = env.call("render_views", call)
    pngs = [att[f"view_{v}"] for v in views]
    png = compose_sheet(pngs, views, per_view) if len(views) > 1 else pngs[0]
    png = fit(png)
    w, h = Image.open(io.BytesIO(png)).size
    if save is not None:
        save.parent.mkdir(parents=True, exist_ok=True)
        save.write_bytes(png)
    out = RenderResult(
        views=views,
        cameras=res["cameras"],
        width=w,
        height=h,
        engine=args.engine,
        objects=res["objects"],
        count=res.get("count", len(res["objects"])),
        image_bytes=len(png),
        saved_path=str(save) if save else None,
    )
    return Output(
        out,
        f"{args.view} preview of {out.count} object(s), {w}x{h} px ({args.engine})",
        [png],
    )
