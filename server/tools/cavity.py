"""Cavities: add_ellipsoid, add_cavity, assign_cavity_material, cutaway_preview.

add_cavity carves a closed cutter (an ellipsoid by default) out of a mesh with a boolean
DIFFERENCE and proves what happened: the solver actually used (MANIFOLD, with EXACT as the
automatic fallback when an input is not a closed manifold or MANIFOLD changed nothing), the
volume removed against the cutter's own volume, whether the cavity is enclosed or broke through
the outer surface, and which faces line it (face attribute ``bp_cavity``, carrying the cavity
material). The target is replaced atomically: a failed call changes nothing.
"""

from __future__ import annotations

import io
from typing import Annotated, Any, Literal

from PIL import Image
from pydantic import BaseModel, Field, model_validator

from ..images import compose_sheet, fit, png_path_in
from ..models import (
    CyclesSamples,
    ObjectName,
    ObjectResult,
    PngSavePath,
    Point3,
    PositiveFloat,
    RenderEngine,
    summarize,
)
from .base import FieldError, Output, ToolEnv, tool

GROUP = "surfaces"

Solver = Literal["MANIFOLD", "EXACT", "FLOAT"]
SemiAxes = tuple[PositiveFloat, PositiveFloat, PositiveFloat]
Unit = Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)]
Color = Annotated[list[Unit], Field(min_length=3, max_length=4)]
MaterialName = Annotated[str, Field(min_length=1, max_length=63)]

SOLVER_HELP = (
    "Boolean solver: MANIFOLD (fast; needs closed manifold inputs, so EXACT is used "
    "automatically when an input is not one or MANIFOLD changed nothing), EXACT (robust, "
    "slower), FLOAT (fastest, least robust; does not carry materials, the cavity attribute "
    "still does)."
)


# ----------------------------------------------------------------------------- add_ellipsoid


class AddEllipsoidArgs(BaseModel):
    center: Point3 = Field((0.0, 0.0, 0.0), description="Centre [x, y, z] (m), world space.")
    semi_axes: SemiAxes = Field(
        description="Semi-axes along the (rotated) local X, Y, Z (m), each > 0.",
        examples=[[0.02, 0.016, 0.031]],
    )
    rotation_deg: Point3 | None = Field(
        None, description="Euler XYZ rotation in degrees about the centre (X applied first)."
    )
    subdivisions: int = Field(
        3,
        ge=0,
        le=6,
        description="Icosphere subdivisions: 10*4^s + 2 vertices (3: 642, 4: 2,562).",
    )
    material: MaterialName | None = Field(None, description="Material name (created if new).")
    color: Color | None = Field(None, description="Material viewport colour [r, g, b(, a)] 0..1.")
    smooth: bool = Field(True, description="Smooth shading.")
    name: ObjectName = "Ellipsoid"


@tool("add_ellipsoid", AddEllipsoidArgs, ObjectResult, title="Add ellipsoid (closed mesh)")
def add_ellipsoid(env: ToolEnv, args: AddEllipsoidArgs) -> Output:
    """Add a closed, outward-oriented ellipsoid mesh (subdivided icosahedron on the ellipsoid).

    Use it as a part, or as a custom cutter for add_cavity (cutter=its name). Every vertex lies
    on the ellipsoid, so its volume is slightly below 4/3 pi a b c (-0.86 % at subdivisions 3).
    """
    res, _ = env.call("add_ellipsoid", args.model_dump())
    obj = ObjectResult.model_validate(res)
    return Output(obj, summarize(obj))


# ----------------------------------------------------------------------------- add_cavity


class CutterInfo(BaseModel):
    name: str
    vertices: int
    faces: int
    volume: float | None = Field(description="the cutter's enclosed volume (m^3)")


class CavityReport(BaseModel):
    cavity_id: int = Field(description="this cavity's id in the face attribute bp_cavity")
    solver_requested: str
    solver_used: str
    fallback_reason: str | None = Field(description="why another solver than asked was used")
    verdict: str = Field(
        description="'carved' (enclosed, removed ~ the cutter's volume), 'partial' (less: "
        "overlaps an earlier cavity), 'opened the shell' (breaks through the outer surface, or "
        "the result is no longer closed), 'unexpected', or 'invalid input' (target not closed: "
        "the volume cannot be checked)"
    )
    message: str
    volume_before: float | None = Field(description="target volume before (m^3)")
    volume_after: float | None = Field(description="target volume after (m^3)")
    volume_drop: float | None = Field(description="volume removed (m^3)")
    expected_drop: float = Field(description="the cutter's own volume (m^3): a full carve")
    relative_error: float | None = Field(description="(drop - expected) / expected")
    closed_shells_before: int
    closed_shells_after: int
    enclosed: bool = Field(description="the cavity is closed off from the outside")
    opens_outside: bool | None = Field(description="the cavity broke through the outer surface")
    merged_with: list[int] = Field(description="earlier cavity ids this one joined")
    new_shell: bool = Field(description="a new closed shell (the cavity wall) appeared")
    boundary_edges_added: int
    cavity_faces: int = Field(description="faces made from the cutter (the cavity wall)")
    material: str | None
    material_faces: int = Field(description="cavity faces that carry the material")
    material_via: str | None = Field(description="how the material got onto the cavity faces")
    cutter: CutterInfo
    cutter_removed: str | None = Field(None, description="the cutter object that was deleted")
    boolean_ms: float


class AddCavityResult(ObjectResult):
    cavity: CavityReport
    subdivided_first: int = 0


class AddCavityArgs(BaseModel):
    target: ObjectName = Field(description="The mesh to carve (a closed solid for the checks).")
    center: Point3 | None = Field(
        None, description="Ellipsoid cutter centre [x, y, z] (m), world space."
    )
    semi_axes: SemiAxes | None = Field(
        None,
        description="Ellipsoid cutter semi-axes (m), each > 0.",
        examples=[[0.02, 0.016, 0.031]],
    )
    rotation_deg: Point3 | None = Field(
        None, description="Ellipsoid cutter rotation, Euler XYZ degrees about its centre."
    )
    cutter_subdivisions: int = Field(
        3, ge=0, le=5, description="Ellipsoid cutter resolution: 10*4^s + 2 vertices (3: 642)."
    )
    cutter: ObjectName | None = Field(
        None,
        description="Instead of an ellipsoid: the name of any closed mesh object to carve with "
        "(it is deleted afterwards).",
    )
    solver: Solver = Field("MANIFOLD", description=SOLVER_HELP)
    subdivide_first: int = Field(
        0,
        ge=0,
        le=3,
        description="Catmull-Clark levels applied to the target BEFORE the boolean (catalogue "
        "rule: subdivide before, never after, a boolean).",
    )
    material: MaterialName | None = Field(
        None,
        description="Material for the cavity walls (e.g. 'endocardium'; created if new). "
        "Default: none (the walls stay recorded in bp_cavity for assign_cavity_material).",
    )
    color: Color | None = Field(None, description="Colour of a new cavity material, 0..1.")
    rel_tol: float = Field(
        0.02,
        gt=0,
        le=1,
        description="Accepted relative error of the removed volume for the verdict 'carved'.",
    )
    require_enclosed: bool = Field(
        False,
        description="Fail (and change nothing) unless the cavity ends up enclosed (not open to "
        "the outside).",
    )
    max_vertices: int | None = Field(None, ge=1, description="Vertex cap for the result.")

    @model_validator(mode="after")
    def _check(self) -> AddCavityArgs:
        shape = self.center is not None or self.semi_axes is not None
        if self.cutter is not None and (shape or self.rotation_deg is not None):
            raise FieldError("cutter", "give either cutter (an object) or center + semi_axes")
        if self.cutter is None:
            if self.center is None:
                raise FieldError("center", "needed (or give cutter, a closed object)")
            if self.semi_axes is None:
                raise FieldError("semi_axes", "needed: three semi-axes (m) > 0")
        if self.color is not None and self.material is None:
            raise FieldError("color", "needs material (the cavity material's name)")
        if self.cutter is not None and self.cutter == self.target:
            raise FieldError("cutter", "must be another object than the target")
        return self


def cavity_summary(obj: ObjectResult, cav: CavityReport) -> str:
    fb = f" (fallback: {cav.fallback_reason})" if cav.fallback_reason else ""
    drop = f"{cav.volume_drop:.6g}" if cav.volume_drop is not None else "n/a"
    return (
        f"cavity {cav.cavity_id}: {cav.verdict} - {cav.message}; solver {cav.solver_used}{fb}; "
        f"removed {drop} of {cav.expected_drop:.6g} m^3; {cav.cavity_faces} wall faces"
        + (f" on {cav.material} ({cav.material_via})" if cav.material else "")
        + f". {summarize(obj)}, {obj.stats.closed_shells if obj.stats else 0} closed shell(s)"
    )


@tool("add_cavity", AddCavityArgs, AddCavityResult, destructive=True, timeout=300.0)
def add_cavity(env: ToolEnv, args: AddCavityArgs) -> Output:
    """Carve a cavity (boolean DIFFERENCE) out of a mesh: an ellipsoid, or any closed cutter.

    MANIFOLD by default, EXACT as automatic fallback (reported). The result is verified, never
    trusted: volume removed vs the cutter's volume, still watertight, and where the new faces
    lie: enclosed (a new inner shell), merged with an earlier cavity, or open to the outside
    (verdict 'opened the shell': the cutter crossed the outer surface). A cutter that carves
    nothing is an error. The cavity walls carry `material` and the face attribute bp_cavity.
    Cavities may overlap. Atomic: on any failure the target is unchanged.
    """
    res, _ = env.call("add_cavity", args.model_dump())
    out = AddCavityResult.model_validate(res)
    return Output(out, cavity_summary(out, out.cavity))


# ----------------------------------------------------------------------------- materials


class AssignCavityMaterialArgs(BaseModel):
    target: ObjectName
    material: MaterialName = Field("endocardium", description="Material for the cavity walls.")
    rule: Literal["cutter", "normal", "height"] = Field(
        "cutter",
        description="'cutter': the faces add_cavity made from its cutters (exact, default); "
        "'normal': faces whose normal points toward `center` (dot > threshold; catalogue "
        "heuristic, fails where the outer surface curves in); 'height': faces whose centre "
        "is below threshold_z.",
    )
    cavities: list[Annotated[int, Field(ge=1)]] | None = Field(
        None, min_length=1, description="Rule 'cutter': only these cavity ids (default: all)."
    )
    center: Point3 | None = Field(
        None, description="Rule 'normal': the point (m) walls face (default: bounding-box centre)."
    )
    threshold: float = Field(
        0.3, ge=-1, le=1, description="Rule 'normal': minimum cosine between normal and centre."
    )
    threshold_z: float | None = Field(
        None, allow_inf_nan=False, description="Rule 'height': world Z (m) below which faces match."
    )
    color: Color | None = Field(
        None, description="Viewport colour [r, g, b(, a)] 0..1 (default: the material's own)."
    )
    base_material: MaterialName | None = Field(
        None,
        description="Material for the other faces when the mesh has no material yet "
        "(e.g. 'myocardium').",
    )

    @model_validator(mode="after")
    def _check(self) -> AssignCavityMaterialArgs:
        if self.rule == "height" and self.threshold_z is None:
            raise FieldError("threshold_z", "needed with rule='height'")
        if self.rule != "cutter" and self.cavities is not None:
            raise FieldError("cavities", "only applies to rule='cutter'")
        return self


class AssignMaterialResult(ObjectResult):
    rule: str
    material: str
    material_created: bool
    color: list[float] | None
    slot: int
    assigned_faces: int
    faces_per_material: dict[str, int]


@tool("assign_cavity_material", AssignCavityMaterialArgs, AssignMaterialResult, idempotent=True)
def assign_cavity_material(env: ToolEnv, args: AssignCavityMaterialArgs) -> Output:
    """Give cavity walls their own material (a viewport colour shows in render_preview).

    Default rule 'cutter' uses the faces add_cavity recorded (exact); 'normal' and 'height'
    are the catalogue's heuristics for meshes carved elsewhere. A rule that matches no face
    is an error.
    """
    res, _ = env.call("assign_cavity_material", args.model_dump())
    out = AssignMaterialResult.model_validate(res)
    per = ", ".join(f"{k}: {v}" for k, v in out.faces_per_material.items())
    return Output(
        out,
        f"{out.assigned_faces} faces of {out.name} now use {out.material} (slot {out.slot}, "
        f"rule {out.rule}); faces per material: {per}",
    )


# ----------------------------------------------------------------------------- cut-away


class CutawayArgs(BaseModel):
    objects: list[ObjectName] | None = Field(
        None, min_length=1, description="Mesh objects to cut (default: every mesh)."
    )
    axis: Literal["x", "y", "z"] = Field(
        "y",
        description="Normal of the cutting plane. The half toward the camera is removed: "
        "y cuts away -y (seen from the front), x cuts away +x (from the side), z cuts away "
        "+z (from the top).",
    )
    offset: float | None = Field(
        None, allow_inf_nan=False, description="Plane position along axis (m); default: centre."
    )
    view: Literal["section", "three_quarter", "both"] = Field(
        "both", description="The view facing the cut, a three-quarter view, or both side by side."
    )
    size: int = Field(512, ge=64, le=1024, description="Image height (and width per view), px.")
    engine: RenderEngine = "workbench"
    samples: CyclesSamples = 16
    save_path: PngSavePath = None


class CutInfo(BaseModel):
    name: str
    solver: str
    faces: int


class CutawayResult(BaseModel):
    objects: list[str]
    axis: str
    offset: float = Field(description="plane position along the axis (m)")
    removed_side: str = Field(description="'+' or '-': which half was cut away")
    views: list[str]
    cut: list[CutInfo]
    width: int
    height: int
    image_bytes: int
    saved_path: str | None = None


@tool("cutaway_preview", CutawayArgs, CutawayResult, read_only=True, idempotent=True, timeout=300.0)
def cutaway_preview(env: ToolEnv, args: CutawayArgs) -> Output:
    """Render objects cut open by an axis plane so inner cavities show (e.g. a heart's chambers).

    The cut is made on temporary copies (boolean with a half-space box, section faces filled
    and flat); the scene is not changed. Returns the PNG as image content.
    """
    save = png_path_in(env.settings.out_dir, args.save_path) if args.save_path else None
    args_d: dict[str, Any] = args.model_dump(exclude={"save_path"})
    res, att = env.call("cutaway_preview", args_d)
    views = res["views"]
    pngs = [att[f"view_{v}"] for v in views]
    png = (
        compose_sheet(pngs, [f"{v} view, cut along {args.axis}" for v in views], args.size)
        if len(pngs) > 1
        else pngs[0]
    )
    png = fit(png)
    w, h = Image.open(io.BytesIO(png)).size
    if save is not None:
        save.parent.mkdir(parents=True, exist_ok=True)
        save.write_bytes(png)
    out = CutawayResult(
        objects=res["objects"],
        axis=res["axis"],
        offset=res["offset"],
        removed_side=res["removed_side"],
        views=views,
        cut=res["cut"],
        width=w,
        height=h,
        image_bytes=len(png),
        saved_path=str(save) if save else None,
    )
    return Output(
        out,
        f"cut-away of {', '.join(out.objects)} at {out.axis} = {out.offset:.4g} m "
        f"({out.removed_side} half removed), {w}x{h} px",
        [png],
    )
