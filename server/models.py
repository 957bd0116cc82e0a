"""Pydantic models shared by the tools: argument building blocks and result records."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, Field

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Point3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]
Point2 = tuple[FiniteFloat, FiniteFloat]
# Preview options shared by every tool that renders.
RenderEngine = Annotated[
    Literal["workbench", "cycles"],
    Field(description="Workbench (fast, ~0.2 s) or Cycles CPU (realistic, slower)."),
]
CyclesSamples = Annotated[int, Field(ge=1, le=256, description="Cycles samples per pixel.")]
PngSavePath = Annotated[
    str | None, Field(description="Also write the PNG here, relative to the output directory.")
]
ObjectName = Annotated[str, Field(min_length=1, max_length=63, description="Blender object name")]


class MeshStats(BaseModel):
    """What a geometry tool made, measured on the evaluated mesh in world space (metres)."""

    vertices: int
    edges: int
    faces: int
    triangles: int
    bbox_min: list[float] = Field(description="bounding box minimum corner (m)")
    bbox_max: list[float] = Field(description="bounding box maximum corner (m)")
    dimensions: list[float] = Field(description="bounding box size (m)")
    area: float = Field(description="surface area (m^2)")
    volume: float | None = Field(description="enclosed volume (m^3); null unless watertight")
    boundary_edges: int = Field(description="edges with one face (holes, open ends)")
    non_manifold_edges: int = Field(description="edges with three or more faces")
    non_manifold_vertices: int = Field(description="vertices whose faces form several fans")
    inconsistent_edges: int = Field(description="edges whose two faces disagree on orientation")
    wire_edges: int = Field(description="edges with no face")
    loose_vertices: int
    degenerate_faces: int = Field(description="faces of (near) zero area")
    parts: int = Field(description="connected pieces")
    closed_shells: int = Field(description="connected pieces that are closed surfaces")
    is_manifold: bool
    watertight: bool = Field(description="manifold and closed: computed, not assumed")


class ObjectResult(BaseModel):
    """An object a tool created or changed."""

    name: str = Field(description="the object's actual name (Blender may add .001)")
    type: str
    stats: MeshStats | None = None
    materials: list[str | None] = Field(default_factory=list)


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
