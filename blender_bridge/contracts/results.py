"""Result records every geometry operation shares: mesh statistics and the object made."""

from __future__ import annotations

from pydantic import Field

from .base import Record


class MeshStats(Record):
    """What a geometry tool made, measured on the evaluated mesh in world space (metres)."""

    vertices: int
    edges: int
    faces: int
    triangles: int
    bbox_min: list[float] = Field(description="bounding box minimum corner (m)")
    bbox_max: list[float] = Field(description="bounding box maximum corner (m)")
    dimensions: list[float] = Field(description="bounding box size (m)")
    area: float = Field(description="surface area (m^2)")
    volume: float | None = Field(
        description="enclosed volume (m^3); null unless every edge has two faces, consistently"
    )
    boundary_edges: int = Field(description="edges with one face (holes, open ends)")
    non_manifold_edges: int = Field(description="edges with three or more faces")
    non_manifold_vertices: int = Field(description="vertices whose faces form several fans")
    inconsistent_edges: int = Field(description="edges whose two faces disagree on orientation")
    wire_edges: int = Field(description="edges with no face")
    loose_vertices: int
    degenerate_faces: int = Field(description="faces of (near) zero area")
    coincident_vertices: int = Field(
        0, description="vertices a merge by position removes (same float32 x, y, z)"
    )
    parts: int = Field(description="connected pieces")
    closed_shells: int = Field(description="connected pieces that are closed surfaces")
    is_manifold: bool = Field(description="no non-manifold edge or vertex, no coincident vertex")
    watertight: bool = Field(
        description="manifold, closed, no zero-area face: on topology and positions, as a file "
        "reader sees it; computed, not assumed"
    )


class ObjectResult(Record):
    """An object a tool created or changed."""

    name: str = Field(description="the object's actual name (Blender may add .001)")
    type: str
    stats: MeshStats | None = None
    materials: list[str | None] = Field(default_factory=list)
