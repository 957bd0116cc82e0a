"""build_heart: the catalogue's four-chamber heart as one checked, manifold object (metres).

Also `demo_calls()`: the tool calls of the demo's heart scene (build + cut-away preview).
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, Field

from ..models import ObjectName, ObjectResult, Point3, summarize
from .base import Output, ToolEnv, tool
from .cavity import Color, SemiAxes

GROUP = "surfaces"

UNITS = "metres: 1 Blender unit = 1 m; z from the apex (z = 0) to the base, left heart on +x"


def _center(ch: str, default: tuple[float, float, float]) -> Any:
    return Field(
        None,
        description=f"{ch} cavity centre [x, y, z] (m); default {list(default)}.",
    )


def _axes(ch: str, default: tuple[float, float, float]) -> Any:
    return Field(None, description=f"{ch} cavity semi-axes (m), each > 0; default {list(default)}.")


class BuildHeartArgs(BaseModel):
    """Defaults: recipes.heart (shell after the catalogue's HEART_FRAMES converted to metres,
    chambers within ASE/EACVI 2015 ranges, Lang et al.; overall size after Gray's Anatomy)."""

    height: float = Field(
        0.13,
        ge=0.02,
        le=1.0,
        description="Shell height apex to base (m; Gray's: ~12 cm). The profile's radii are "
        "absolute metres, so only the height stretches; chambers keep their positions.",
    )
    segments: int = Field(64, ge=16, le=256, description="Points around each loft ring.")
    subdivision_levels: int = Field(
        2,
        ge=0,
        le=3,
        description="Catmull-Clark levels applied to the shell BEFORE the booleans (catalogue "
        "rule; 2 gives ~20k vertices).",
    )
    solver: Literal["MANIFOLD", "EXACT", "FLOAT"] = Field(
        "MANIFOLD", description="Boolean solver for the chambers (EXACT fallback is automatic)."
    )
    cutter_subdivisions: int = Field(
        3, ge=1, le=5, description="Chamber ellipsoid resolution: 10*4^s + 2 vertices (3: 642)."
    )
    lv_center: Point3 | None = _center("Left ventricle (LV)", (0.011, -0.001, 0.048))
    lv_semi_axes: SemiAxes | None = _axes("LV", (0.020, 0.016, 0.031))
    rv_center: Point3 | None = _center("Right ventricle (RV)", (-0.022, 0.008, 0.050))
    rv_semi_axes: SemiAxes | None = _axes("RV", (0.009, 0.011, 0.028))
    la_center: Point3 | None = _center("Left atrium (LA)", (0.013, -0.008, 0.097))
    la_semi_axes: SemiAxes | None = _axes("LA", (0.014, 0.012, 0.014))
    ra_center: Point3 | None = _center("Right atrium (RA)", (-0.017, -0.006, 0.097))
    ra_semi_axes: SemiAxes | None = _axes("RA", (0.013, 0.013, 0.016))
    strict: bool = Field(
        True,
        description="Refuse chambers that break through the outer wall or meet each other, and "
        "any result other than one watertight object with 4 enclosed cavities (false: build "
        "anyway and report warnings).",
    )
    myocardium_color: Color | None = Field(None, description="Outer wall colour, 0..1 RGB(A).")
    endocardium_color: Color | None = Field(None, description="Cavity wall colour, 0..1 RGB(A).")
    smooth: bool = Field(True, description="Smooth shading.")
    max_vertices: int | None = Field(
        None, ge=1, description="Refuse before building when the heart would be larger."
    )
    name: ObjectName = "Heart"


class ChamberReport(BaseModel):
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


class HeartReport(BaseModel):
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


@tool("build_heart", BuildHeartArgs, HeartResult, title="Build four-chamber heart", timeout=300.0)
def build_heart(env: ToolEnv, args: BuildHeartArgs) -> Output:
    """Build the catalogue's heart in one call: one manifold object, four enclosed chambers.

    Units: metres (1 BU = 1 m), apex at z = 0, base at z = height, left heart on +x.
    Order (catalogue rule): lofted shell (recipes.heart.HEART_SHELL_PROFILE, closed, capped)
    -> Catmull-Clark subdivision applied -> chamber placement checked -> four boolean
    cavities (LV, RV, LA, RA) -> two materials: myocardium (outside) and endocardium (cavity
    walls). Reports per chamber the volume (ml, analytic and carved), the thinnest wall (mm)
    against the plausible minimum, and the septa between chambers; closed_shells should be 5
    (outer surface + 4 cavities). Sources: Lang et al., ASE/EACVI chamber quantification,
    J Am Soc Echocardiogr 2015; Gray's Anatomy (42nd ed.). Look inside with cutaway_preview.
    """
    env.progress(0, 6, "shell")
    res, _ = env.call("build_heart", args.model_dump())
    out = HeartResult.model_validate(res)
    env.progress(6, 6, "done")
    h = out.heart
    ch = ", ".join(
        f"{k} {c.volume_ml:.1f} ml (wall {c.min_wall_mm:.1f} mm)" for k, c in h.chambers.items()
    )
    warn = f" Warnings: {'; '.join(h.warnings)}" if h.warnings else ""
    return Output(
        out,
        f"{summarize(out)}; {h.closed_shells} closed shells = outer surface + "
        f"{h.inner_cavities} cavities; chambers: {ch}; myocardium {h.myocardium_volume_ml:.0f} "
        f"ml.{warn}",
    )


def demo_calls() -> list[tuple[str, dict[str, Any]]]:
    """The demo's heart scene as MCP tool calls, in order: build the heart, then look inside
    (a frontal section through the chambers and a three-quarter view), then an outside view."""
    return [
        ("clear_scene", {}),
        ("build_heart", {"name": "Heart", "subdivision_levels": 2}),
        (
            "cutaway_preview",
            {
                "objects": ["Heart"],
                "axis": "y",
                "view": "both",
                "size": 512,
                "save_path": "heart_cutaway.png",
            },
        ),
        ("render_preview", {"objects": ["Heart"], "view": "three_quarter", "size": 512}),
    ]
