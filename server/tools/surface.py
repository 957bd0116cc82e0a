"""Surfaces: subdivide (Catmull-Clark, applied), shade_smooth, differential_growth."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field, model_validator

from ..models import MeshStats, ObjectName, ObjectResult, summarize
from .base import FieldError, Output, ToolEnv, tool

GROUP = "surfaces"

# ----------------------------------------------------------------------------- subdivide


class SubdivideArgs(BaseModel):
    target: ObjectName = Field(description="The mesh to subdivide (in place).")
    levels: int = Field(
        1, ge=1, le=4, description="Catmull-Clark levels: each multiplies the faces by ~4."
    )
    max_vertices: int | None = Field(
        None,
        ge=1,
        description="Refuse (before computing) when the result would have more vertices; "
        "default and ceiling: the server's BP_MAX_VERTICES.",
    )


class SubdivideResult(ObjectResult):
    levels: int
    predicted_vertices: int = Field(description="exact count predicted before computing")
    before: MeshStats
    subdivide_ms: float


@tool("subdivide", SubdivideArgs, SubdivideResult, destructive=True, timeout=300.0)
def subdivide(env: ToolEnv, args: SubdivideArgs) -> Output:
    """Catmull-Clark subdivision (Blender's Subdivision Surface, limit surface) applied to the
    mesh itself. The vertex count is predicted exactly first (V + E + F per level) and a result
    over the cap is refused before anything is computed. Subdivide before a boolean, never
    after (the catalogue's rule). Atomic: a failure leaves the mesh as it was.
    """
    res, _ = env.call("subdivide", args.model_dump())
    out = SubdivideResult.model_validate(res)
    return Output(
        out,
        f"subdivided {out.levels} level(s): {out.before.vertices:,} -> "
        f"{out.stats.vertices if out.stats else 0:,} vertices. {summarize(out)}",
    )


# ----------------------------------------------------------------------------- shade_smooth


class ShadeSmoothArgs(BaseModel):
    target: ObjectName
    smooth: bool = Field(True, description="Smooth (true) or flat (false) shading.")
    sharp_angle_deg: float | None = Field(
        None,
        ge=0,
        le=180,
        description="With smooth: keep edges sharper than this angle (degrees) sharp.",
    )

    @model_validator(mode="after")
    def _check(self) -> ShadeSmoothArgs:
        if self.sharp_angle_deg is not None and not self.smooth:
            raise FieldError("sharp_angle_deg", "only applies with smooth=true")
        return self


class ShadeSmoothResult(ObjectResult):
    smooth: bool
    smooth_faces: int
    sharp_angle_deg: float | None = None


@tool("shade_smooth", ShadeSmoothArgs, ShadeSmoothResult, idempotent=True)
def shade_smooth(env: ToolEnv, args: ShadeSmoothArgs) -> Output:
    """Set smooth or flat shading on the mesh data (Mesh.shade_smooth / shade_flat, not the
    operator: the catalogue's rule 4). Geometry is unchanged."""
    res, _ = env.call("shade_smooth", args.model_dump())
    out = ShadeSmoothResult.model_validate(res)
    kind = "smooth" if out.smooth else "flat"
    return Output(out, f"{out.name}: {kind} shading, {out.smooth_faces:,} smooth faces")


# ----------------------------------------------------------------------------- growth


class GrowthStats(BaseModel):
    mode: str
    iterations: int = Field(description="iterations done")
    stop_reason: str = Field(
        description="'completed', 'max_vertices' (cap reached) or 'max_seconds' (time budget)"
    )
    vertices_initial: int
    vertices: int
    splits: int
    min_edge: float = Field(description="shortest edge after growth (m)")
    max_edge: float = Field(description="longest edge after growth (m)")
    over_split: int = Field(description="edges left longer than split_length (0 unless capped)")
    split_length: float
    min_length: float
    repulsion_radius: float
    rest_length: float
    area_initial: float | None = Field(None, description="surface area before (m^2)")
    area: float | None = None
    area_growth: float | None = Field(None, description="area after / before")
    length_initial: float | None = Field(None, description="curve length before (m)")
    length: float | None = None
    length_growth: float | None = Field(None, description="length after / before")
    finite: bool = Field(description="every position is a finite number (no NaN)")
    seconds: float
    max_seconds: float


class GrowthResult(ObjectResult):
    growth: GrowthStats


class DifferentialGrowthArgs(BaseModel):
    target: ObjectName | None = Field(
        None,
        description="Mesh to grow: a triangle/quad surface (mode 'surface', must be an oriented "
        "manifold) or, for mode 'curve', a closed curve object (one cyclic spline), a closed wire "
        "loop or a surface's single boundary loop.",
    )
    preset: Literal["disc", "circle"] | None = Field(
        None, description="Instead of a target: a jittered disc (surface) or circle (curve)."
    )
    preset_radius: float = Field(
        0.1, gt=0, le=100, description="Preset radius (m), in the XY plane at the origin."
    )
    preset_resolution: int = Field(
        12,
        ge=3,
        le=20000,
        description="Disc: rings (6 i points on ring i, <= 200); circle: points.",
    )
    mode: Literal["surface", "curve"] = Field(
        "surface", description="Grow a surface (triangle mesh) or a closed curve."
    )
    iterations: int = Field(50, ge=0, le=10000, description="Growth iterations to run at most.")
    growth_rate: float = Field(
        0.02, ge=0, le=1, description="Rest-length growth per iteration (catalogue 0.01-0.05)."
    )
    rest_length: float | None = Field(
        None, gt=0, description="Initial rest length of every edge (m); default: mean edge."
    )
    split_length: float | None = Field(
        None, gt=0, description="Edges longer than this split (m); default 1.5 x rest length."
    )
    repulsion_radius: float | None = Field(
        None,
        gt=0,
        description="Non-neighbours closer than this repel (m); default: split_length "
        "(surface), 2 x split_length (curve, must be >= split_length: no crossings).",
    )
    attraction: float = Field(0.5, ge=0, le=10, description="Spring gain.")
    repulsion: float = Field(0.5, ge=0, le=10, description="Repulsion gain.")
    smoothing: float = Field(0.1, ge=0, le=1, description="Surface bending resistance.")
    noise: float = Field(0.0, ge=0, le=10, description="Seeded smooth noise force (x rest length).")
    noise_scale: float | None = Field(None, gt=0, description="Noise wavelength (m).")
    boundary_stiffness: float = Field(
        0.0, ge=0, le=1, description="Surface: 0 boundary free, 1 boundary pinned."
    )
    weights_group: str | None = Field(
        None,
        min_length=1,
        max_length=63,
        description="Vertex group of the target whose weights (0..1) scale growth per vertex "
        "(vertices outside the group do not move).",
    )
    seed: int = Field(0, ge=0, description="Fixes the noise and the presets' jitter.")
    max_vertices: int | None = Field(
        None, ge=3, description="Growth stops at this many vertices (default 200,000)."
    )
    max_seconds: float = Field(
        60.0, gt=0, le=3600, description="Time budget: growth stops (reporting iterations done)."
    )
    tube_radius: float | None = Field(
        None,
        gt=0,
        description="Curve mode: output a closed tube of this radius (m) instead of "
        "a wire loop, so it renders.",
    )
    replace_target: bool = Field(
        False,
        description="Swap the grown mesh into the target (default: a new object; the target "
        "stays as it was).",
    )
    smooth: bool = Field(True, description="Smooth shading of the result.")
    name: ObjectName = "Growth"

    @model_validator(mode="after")
    def _check(self) -> DifferentialGrowthArgs:
        if (self.target is None) == (self.preset is None):
            raise FieldError("target", "give exactly one of target or preset")
        if self.preset is not None:
            want = "surface" if self.preset == "disc" else "curve"
            if self.mode != want:
                raise FieldError("preset", f"{self.preset!r} is a {want} preset; use mode={want!r}")
            if self.preset == "disc" and self.preset_resolution > 200:
                raise FieldError("preset_resolution", "a disc has at most 200 rings")
            if self.weights_group is not None:
                raise FieldError("weights_group", "needs a target with vertex groups")
            if self.replace_target:
                raise FieldError("replace_target", "needs a target")
        if self.tube_radius is not None and self.mode != "curve":
            raise FieldError("tube_radius", "only applies to mode='curve'")
        if self.mode == "curve" and self.boundary_stiffness:
            raise FieldError("boundary_stiffness", "only applies to mode='surface'")
        return self


@tool("differential_growth", DifferentialGrowthArgs, GrowthResult, timeout=3700.0)
def differential_growth(env: ToolEnv, args: DifferentialGrowthArgs) -> Output:
    """Differential growth of a surface or a closed curve (corrugated leaves, brain-like folds,
    coral edges): springs toward growing rest lengths, repulsion between non-neighbours, long
    edges split, so length/area grows while edge lengths stay bounded (recipes.growth).

    Writes a NEW object in world space (unless replace_target). Sends a progress notification
    per iteration (a few a second) when the client asks for them; cancelling the call stops the
    growth at the next iteration and changes nothing. Long runs stop at max_seconds (capped by
    the server's call timeout) and keep what has grown, reporting the iterations done. The result reports
    vertices, edge length min/max, area (surface) or length (curve) growth and a NaN check.
    """
    budget = max(1.0, (env.timeout or 300.0) - 20.0)
    payload = args.model_dump()
    payload["max_seconds"] = min(args.max_seconds, budget)
    # The bridge reports every iteration (iteration of iterations) while it grows.
    res, _ = env.call("differential_growth", payload)
    out = GrowthResult.model_validate(res)
    g = out.growth
    env.progress(g.iterations, args.iterations, g.stop_reason)
    if g.area_growth is not None:
        grew = f"area x{g.area_growth:.3f}"
    else:
        grew = f"length x{(g.length_growth or 0):.3f}"
    return Output(
        out,
        f"{out.name}: {g.iterations} iterations ({g.stop_reason}), {g.vertices_initial:,} -> "
        f"{g.vertices:,} vertices, {grew}, edges {g.min_edge:.4g}..{g.max_edge:.4g} m, "
        f"{g.seconds:.2f} s",
    )
