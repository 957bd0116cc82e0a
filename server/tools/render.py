"""render_preview: a picture of the scene for the agent's render-inspect-fix loop."""

from __future__ import annotations

import io
from typing import Literal

from PIL import Image
from pydantic import BaseModel, Field

from ..images import compose_sheet, fit, png_path_in
from ..models import CyclesSamples, ObjectName, PngSavePath, RenderEngine
from .base import Output, ToolEnv, tool

GROUP = "render"

SHEET = ["front", "side", "top", "three_quarter"]


class RenderPreviewArgs(BaseModel):
    objects: list[ObjectName] | None = Field(
        None, description="Objects to show (default: all geometry)."
    )
    view: Literal["three_quarter", "front", "side", "top", "sheet"] = Field(
        "three_quarter",
        description="One view, or 'sheet' for a 2x2 of front, side, top, three-quarter.",
    )
    size: int = Field(512, ge=64, le=1024, description="Output image width and height (px).")
    engine: RenderEngine = "workbench"
    samples: CyclesSamples = 16
    save_path: PngSavePath = None


class Camera(BaseModel):
    view: str
    location: list[float]
    target: list[float]
    up: list[float]
    type: str
    ortho_scale: float | None = None
    fov_deg: float | None = None


class RenderResult(BaseModel):
    views: list[str]
    cameras: list[Camera]
    width: int
    height: int
    engine: str
    objects: list[str]
    image_bytes: int
    saved_path: str | None = None


@tool(
    "render_preview",
    RenderPreviewArgs,
    RenderResult,
    read_only=True,
    idempotent=True,
    timeout=300.0,
)
def render_preview(env: ToolEnv, args: RenderPreviewArgs) -> Output:
    """Render the scene (or some objects) with an automatically framed camera and neutral light.

    Returns the PNG as image content (kept well under MCP's 1 MB message limit) plus the
    cameras used. Workbench by default; Cycles on request. The scene is not modified.
    Progress notifications per view and, with Cycles, per sample; cancelling the call stops the
    render within about a second.
    """
    views = SHEET if args.view == "sheet" else [args.view]
    per_view = args.size // 2 if args.view == "sheet" else args.size
    save = None
    if args.save_path is not None:
        save = png_path_in(env.settings.out_dir, args.save_path)
    res, att = env.call(
        "render_views",
        {
            "objects": args.objects,
            "views": views,
            "size": max(per_view, 64),
            "engine": args.engine,
            "samples": args.samples,
        },
    )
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
        image_bytes=len(png),
        saved_path=str(save) if save else None,
    )
    return Output(
        out,
        f"{args.view} preview of {len(out.objects)} object(s), {w}x{h} px ({args.engine})",
        [png],
    )
