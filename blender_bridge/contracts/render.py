"""Pictures: render_preview (and the bridge's render_views), viewport_screenshot.

The preview options (engine, samples, save path) are shared by every tool that renders.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from .base import Contract, ObjectName, Record
from .scene import MAX_LISTED

RenderEngine = Annotated[
    Literal["workbench", "cycles"],
    Field(description="Cycles: realistic, slower."),
]
CyclesSamples = Annotated[int, Field(ge=1, le=256, description="Per pixel (Cycles).")]
PngSavePath = Annotated[str | None, Field(description="Also save the PNG here (output dir).")]

#: The camera views a render can take.
View = Literal["front", "side", "top", "three_quarter"]
#: What render_preview's 'sheet' shows, in order (a 2x2).
SHEET: list[View] = ["front", "side", "top", "three_quarter"]


class RenderPreviewArgs(Contract):
    objects: list[ObjectName] | None = Field(None, description="Default: all geometry.")
    view: Literal["three_quarter", "front", "side", "top", "sheet"] = Field(
        "three_quarter", description="sheet: a 2x2 of the four views."
    )
    size: int = Field(512, ge=64, le=1024, description="Image size (px).")
    engine: RenderEngine = "workbench"
    samples: CyclesSamples = 16
    save_path: PngSavePath = None


class RenderViewsArgs(Contract):
    """The bridge's render_views: one square PNG per view."""

    objects: list[ObjectName] | None = Field(None, description="default: all geometry")
    views: list[View] = Field(["three_quarter"], min_length=1, max_length=8)
    size: int = Field(512, ge=64, le=2048, description="image width and height (px)")
    engine: Literal["workbench", "cycles"] = "workbench"
    samples: int = Field(16, ge=1, le=4096, description="Cycles samples per pixel")


class Camera(Record):
    view: str
    location: list[float]
    target: list[float]
    up: list[float]
    type: str
    ortho_scale: float | None = None
    fov_deg: float | None = None


class RenderResult(Record):
    views: list[str]
    cameras: list[Camera]
    width: int
    height: int
    engine: str
    objects: list[str] = Field(description=f"the first {MAX_LISTED} objects shown")
    count: int = Field(0, description="objects shown")
    image_bytes: int
    saved_path: str | None = None


class ViewportScreenshotArgs(Contract):
    view_only: bool = Field(True, description="Crop to the view (no header).")
    max_size: int = Field(1024, ge=64, le=4096, description="Longest side (px).")
    save_path: PngSavePath = None


class ViewportScreenshotResult(Record):
    width: int = Field(description="returned image width (px)")
    height: int = Field(description="returned image height (px)")
    captured_width: int = Field(description="the viewport area's size on screen (px)")
    captured_height: int
    perspective: str = Field(description="PERSP, ORTHO or CAMERA (looking through the camera)")
    shading: str = Field(description="WIREFRAME, SOLID, MATERIAL or RENDERED")
    view_location: list[float] = Field(description="the point the view orbits around (m)")
    view_distance: float = Field(description="distance from the eye to view_location (m)")
    image_bytes: int
    saved_path: str | None = None
