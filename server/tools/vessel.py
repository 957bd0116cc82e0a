"""build_vessel: a tube along a 3D curve (vessels, cables, handles) with taper and sections."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field, model_validator

from ..models import ObjectName, ObjectResult, Point2, Point3, PositiveFloat, summarize
from .base import FieldError, Output, ToolEnv, tool


class BuildVesselArgs(BaseModel):
    spine: list[Point3] | None = Field(
        None,
        min_length=2,
        max_length=1_000_000,
        description="Centre-line points [x, y, z] in metres, in order; consecutive points must "
        "differ. Give this or spine_object.",
        examples=[[[0, 0, 0], [0, 0.5, 0.5], [0, 0, 1]]],
    )
    spine_object: ObjectName | None = Field(
        None,
        description="Instead of spine: the name of a curve object in the scene (e.g. made by "
        "grow_path) whose points, in world space, are the centre line (POLY/NURBS points, "
        "Bezier knots). Set closed=true yourself for a cyclic curve.",
    )
    radius: float = Field(
        0.1,
        gt=0,
        le=1e4,
        allow_inf_nan=False,
        description="Tube radius (m) when radii is not given.",
    )
    radii: list[PositiveFloat] | None = Field(
        None, description="Per-point radius (m), one per spine point: a taper. Overrides radius."
    )
    segments: int = Field(16, ge=3, le=512, description="Points around a circular section.")
    section: list[Point2] | None = Field(
        None,
        min_length=3,
        max_length=512,
        description="Custom closed section polygon [x, y] in the frame's normal/binormal plane (m, "
        "scaled by radius; use radius=1 for absolute sizes). Must be simple (no self-crossing).",
    )
    closed: bool = Field(False, description="The spine is a loop: the last ring joins the first.")
    caps: bool | None = Field(
        None, description="Close the open ends (default: true unless closed)."
    )
    smooth: bool = Field(True, description="Smooth shading.")
    tangent_mode: Literal["spline", "chord"] = Field(
        "spline",
        description="'spline' for smooth curves; 'chord' for polylines with sharp corners.",
    )
    builder: Literal["geometry_nodes", "numpy"] = Field(
        "geometry_nodes",
        description="How Blender receives the mesh: Blender's C++ lays out the tube from our frames "
        "(fast), or the core's numpy arrays are written directly. Same mesh either way.",
    )
    name: ObjectName = "Vessel"

    @model_validator(mode="after")
    def _check(self) -> BuildVesselArgs:
        if (self.spine is None) == (self.spine_object is None):
            raise FieldError(
                "spine",
                "give exactly one of spine (a list of points) or spine_object (a curve's name)",
            )
        if self.spine is not None and self.radii is not None and len(self.radii) != len(self.spine):
            raise FieldError(
                "radii",
                f"needs one value per spine point ({len(self.spine)}), got {len(self.radii)}",
            )
        if self.closed and self.caps:
            raise FieldError(
                "caps", "a closed spine has no ends to cap; use caps=false with closed=true"
            )
        if self.closed and self.spine is not None and len(self.spine) < 3:
            raise FieldError("spine", "a closed spine needs at least 3 points")
        return self


@tool("build_vessel", BuildVesselArgs, ObjectResult, title="Build vessel (tube along a curve)")
def build_vessel(env: ToolEnv, args: BuildVesselArgs) -> Output:
    """Sweep a circle (or a custom section) along a 3D spine with rotation-minimizing frames.

    The spine is a list of points, or (spine_object) a curve already in the scene, e.g. the
    path grow_path stored.

    Parallel-transport frames (double reflection, Wang et al. 2008) never flip on straight
    runs or twist on helices. Taper with `radii`; close loops with `closed`. Returns the
    object's name and its measured mesh statistics (watertight when capped or closed).
    """
    result, _ = env.call("build_vessel", args.model_dump())
    obj = ObjectResult.model_validate(result)
    return Output(obj, summarize(obj))
