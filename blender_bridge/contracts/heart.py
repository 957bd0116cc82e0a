"""build_heart: the catalogue's four-chamber heart as one checked, manifold object (metres).

Defaults: recipes.heart (shell after the catalogue's HEART_FRAMES converted to metres,
chambers within ASE/EACVI 2015 ranges, Lang et al.; overall size after Gray's Anatomy).
"""

from __future__ import annotations

from pydantic import Field

from recipes.heart import HEART_CHAMBERS, HEART_HEIGHT

from .base import Contract, Point3, Record
from .cavity import MAX_CUTTER_SUBDIVISIONS, Color, Name, SemiAxes, Solver
from .results import ObjectResult

#: The chambers in carving order, as the fields name them (lv_center, lv_semi_axes ...).
CHAMBER_ORDER = ("LV", "RV", "LA", "RA")
_C = HEART_CHAMBERS


class BuildHeartArgs(Contract):
    height: float = Field(HEART_HEIGHT, ge=0.02, le=1.0, description="apex to base, m")
    segments: int = Field(64, ge=16, le=256, description="per loft ring")
    subdivision_levels: int = Field(2, ge=0, le=3, description="Catmull-Clark, before booleans")
    solver: Solver = Field("MANIFOLD", description="boolean")
    cutter_subdivisions: int = Field(
        3, ge=1, le=MAX_CUTTER_SUBDIVISIONS, description="10*4^s+2 vertices"
    )
    lv_center: Point3 = Field(_C["LV"].center, description="m")
    lv_semi_axes: SemiAxes = Field(_C["LV"].semi_axes, description="m")
    rv_center: Point3 = Field(_C["RV"].center, description="m")
    rv_semi_axes: SemiAxes = Field(_C["RV"].semi_axes, description="m")
    la_center: Point3 = Field(_C["LA"].center, description="m")
    la_semi_axes: SemiAxes = Field(_C["LA"].semi_axes, description="m")
    ra_center: Point3 = Field(_C["RA"].center, description="m")
    ra_semi_axes: SemiAxes = Field(_C["RA"].semi_axes, description="m")
    strict: bool = Field(True, description="false: warn instead of refuse")
    myocardium_color: Color | None = Field(None, description="RGB(A)")
    endocardium_color: Color | None = Field(None, description="RGB(A)")
    smooth: bool = Field(True, description="shading")
    max_vertices: int | None = Field(None, ge=1, description="result cap")
    name: Name = Field("Heart", description="object")

    def chambers(self) -> dict[str, dict[str, tuple[float, float, float]]]:
        """name -> {center, semi_axes}, as recipes.heart.HeartSpec.with_overrides takes them."""
        return {
            ch: {
                "center": getattr(self, f"{ch.lower()}_center"),
                "semi_axes": getattr(self, f"{ch.lower()}_semi_axes"),
            }
            for ch in CHAMBER_ORDER
        }


class ChamberReport(Record):
    name: str
    cavity_id: int = Field(description="id in the face attribute bp_cavity")
    center_m: list[float]
    semi_axes_m: list[float]
    volume_ml: float = Field(description="analytic ellipsoid volume (ml)")
    carved_volume_ml: float = Field(description="volume the boolean removed (ml), measured")
    cutter_volume_ml: float = Field(description="the tessellated cutter's volume (ml)")
    verdict: str
    enclosed: bool
    inside: bool = Field(description="the whole chamber lies inside the outer surface")
    min_wall_mm: float = Field(description="thinnest wall to the outer surface (mm)")
    min_wall_required_mm: float = Field(description="plausible minimum (ASE/Gray's, mm)")
    wall_ok: bool
    thinnest_at_m: list[float]
    wall_faces: int
    solver_used: str


class HeartReport(Record):
    units: str
    height_m: float
    subdivision_levels: int
    solver: str
    closed_shells: int = Field(description="closed shells: outer surface + enclosed cavities")
    parts: int
    inner_cavities: int
    expected_shells: int
    one_manifold_object: bool = Field(description="watertight, closed_shells == parts == 5")
    shell_volume_ml: float = Field(description="volume inside the outer surface (ml)")
    myocardium_volume_ml: float = Field(description="shell minus the chambers (ml)")
    chambers: dict[str, ChamberReport]
    septa_mm: dict[str, float] = Field(description="smallest gap between two chambers (mm)")
    materials: dict[str, int] = Field(description="faces per material")
    material_colors: dict[str, list[float]]
    cavity_walls_on_endocardium: bool
    warnings: list[str]
    sources: list[str]


class HeartResult(ObjectResult):
    heart: HeartReport
