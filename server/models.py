"""Pydantic models shared by the tools: argument building blocks and result records."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, Field

from blender_bridge.contracts.base import FiniteFloat, ObjectName, Point2, Point3, PositiveFloat
from blender_bridge.contracts.results import MeshStats, ObjectResult

__all__ = [
    "FiniteFloat", "MeshStats", "ObjectName", "ObjectResult", "Point2", "Point3",
    "PositiveFloat", "summarize",
]  # fmt: skip

# Preview options shared by every tool that renders.
RenderEngine = Annotated[
    Literal["workbench", "cycles"],
    Field(description="Workbench (fast, ~0.2 s) or Cycles CPU (realistic, slower)."),
]
CyclesSamples = Annotated[int, Field(ge=1, le=256, description="Cycles samples per pixel.")]
PngSavePath = Annotated[
    str | None, Field(description="Also write the PNG here, relative to the output directory.")
]


class ToolErrorInfo(BaseModel):
    type: str
    message: str
    field: str | None = None


def summarize(obj: ObjectResult) -> str:
    """One line an agent can read at a glance."""
    s = obj.stats
    if s is None:
        return f"{obj.name} ({obj.type})"
    closed = (
        "watertight"
        if s.watertight
        else (f"open: {s.boundary_edges} boundary edges" if s.boundary_edges else "not manifold")
    )
    vol = f", volume {s.volume:.6g} m^3" if s.volume is not None else ""
    dims = " x ".join(f"{d:.4g}" for d in s.dimensions)
    return (
        f"{obj.name}: {s.vertices:,} vertices, {s.faces:,} faces, {closed}{vol}, "
        f"area {s.area:.6g} m^2, size {dims} m, {s.parts} part(s)"
    )
