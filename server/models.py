"""Pydantic models shared by the tools: argument building blocks and result records."""

from __future__ import annotations

from pydantic import BaseModel

from blender_bridge.contracts.base import FiniteFloat, ObjectName, Point2, Point3, PositiveFloat

# Preview options shared by every tool that renders (declared with render_preview's contract).
from blender_bridge.contracts.render import CyclesSamples, PngSavePath, RenderEngine
from blender_bridge.contracts.results import MeshStats, ObjectResult

__all__ = [
    "CyclesSamples", "FiniteFloat", "MeshStats", "ObjectName", "ObjectResult", "PngSavePath",
    "Point2", "Point3", "PositiveFloat", "RenderEngine", "summarize",
]  # fmt: skip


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
