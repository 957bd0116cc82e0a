"""Kinematic tools: lofted shells, helices, grown paths, vertebral columns, catalogue presets.

Each tool is one bridge operation of the same name (blender_bridge/ops/kinematic.py) and
returns measured statistics: meshes with the usual MeshStats (watertight, volume, ...), paths
with their length, number of points and Menger curvature min / max / mean (1/m). Paths are
stored in the scene as curve objects (one POLY spline), so a later build_vessel can sweep
them by name (spine_object).

Presets, two ways: `run_preset` builds one of the catalogue's recurring patterns in one call
(coronary_lad, dna_three_lines, lumbar_spine); and the tools carry presets of their own —
build_shell defaults to the catalogue's heart table, build_helix to B-DNA (or collagen),
build_vertebral_column to the lumbar column — whose values any explicit field overrides.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, Field, model_validator

from recipes.helix import HELIX_PRESETS
from recipes.loft import HEART_PROFILE, HEART_TOTAL_HEIGHT_CM
from recipes.vertebrae import LUMBAR_PRESET

from ..models import FiniteFloat, ObjectName, ObjectResult, Point3, PositiveFloat, summarize
from .base import FieldError, Output, ToolEnv, tool

GROUP = "kinematic"

#: Longest per-step table one call may carry (the bridge's request header is 1 MiB of JSON).
MAX_TABLE = 20_000
PROFILE_KEYS = ("z_norm", "rx", "ry", "offset_x", "bump_start_deg", "bump_end_deg", "bump_k")


# -- shared result records --------------------------------------------------------------------


class PathStats(BaseModel):
    """A polyline path's statistics (recipes.paths.path_stats), model units (m)."""

    points: int = Field(description="number of points")
    length: float = Field(description="sum of the segment lengths (m)")
    segment_min: float = Field(description="shortest segment (m)")
    segment_max: float = Field(description="longest segment (m)")
    curvature_min: float = Field(description="smallest Menger curvature at an inner point (1/m)")
    curvature_max: float = Field(description="largest Menger curvature at an inner point (1/m)")
    curvature_mean: float = Field(description="mean Menger curvature (1/m)")
    max_turn_deg: float = Field(description="largest angle between consecutive segments")
    bbox_min: list[float]
    bbox_max: list[float]
    dimensions: list[float]


class PathResult(BaseModel):
    """A path and where it is: the curve object holding it (null when not stored)."""

    name: str | None = Field(description="the curve object's name, or null when not stored")
    type: str = "CURVE"
    closed: bool = False
    stats: PathStats


class FrameRecord(BaseModel):
    position: list[float]
    tangent: list[float]
    normal: list[float]
    binormal: list[float]


class FramesSummary(BaseModel):
    """The frame chain along a grown path (one frame per point)."""

    count: int
    first: FrameRecord
    last: FrameRecord
    max_orthonormality_error: float = Field(
        description="largest |dot| between two axes of a frame, or |length - 1| of one"
    )


def _path_line(p: PathResult) -> str:
    s = p.stats
    where = p.name or "(not stored)"
    return (
        f"{where}: {s.points:,} points, length {s.length:.6g} m, curvature "
        f"{s.curvature_min:.4g}..{s.curvature_max:.4g} 1/m"
    )


# -- build_shell -------------------------------------------------------------------------------


class ProfileRow(BaseModel):
    """One ring of the loft: an ellipse at height z_norm * total_height (table units). Also
    accepted as the catalogue's row [z_norm, rx, ry, offset_x, bump_start_deg, bump_end_deg,
    bump_k] (3 to 7 numbers, the missing ones 0)."""

    @model_validator(mode="before")
    @classmethod
    def _from_row(cls, value: Any) -> Any:
        if isinstance(value, list | tuple) and 3 <= len(value) <= 7:
            return dict(zip(PROFILE_KEYS, value, strict=False))
        return value

    z_norm: float = Field(ge=0, le=1, allow_inf_nan=False, description="height fraction, 0..1")
    rx: PositiveFloat = Field(description="semi-axis along x (table units, e.g. cm)")
    ry: PositiveFloat = Field(description="semi-axis along y (table units)")
    offset_x: FiniteFloat = Field(0.0, description="ring centre's x offset (table units)")
    bump_start_deg: float = Field(0.0, ge=0, le=360, description="bump start angle (deg)")
    bump_end_deg: float = Field(0.0, ge=0, le=360, description="bump end angle (deg)")
    bump_k: float = Field(
        0.0,
        ge=0,
        le=1e6,
        allow_inf_nan=False,
        description="outward bump size bump_k * sin(pi t) over the angle range (table units)",
    )


def _heart_rows() -> list[ProfileRow]:
    return [ProfileRow.model_validate(list(row)) for row in HEART_PROFILE]


class BuildShellArgs(BaseModel):
    profiles: list[ProfileRow] = Field(
        default_factory=_heart_rows,
        min_length=2,
        max_length=1000,
        description="Rings bottom to top, z_norm strictly increasing. Default: the catalogue's "
        "heart (apex, widest section with the right-ventricle bump over 180-340 deg, base; cm).",
    )
    total_height: float = Field(
        HEART_TOTAL_HEIGHT_CM,
        gt=0,
        le=1e6,
        allow_inf_nan=False,
        description="Height of z_norm = 1 in table units (13 cm for the heart).",
    )
    unit: float = Field(
        0.1,
        gt=0,
        le=1e3,
        allow_inf_nan=False,
        description="Blender units per table unit. 0.1 (default) is the catalogue's anatomy scale, "
        "1 BU = 10 cm: the 13 cm heart is 1.3 BU tall. Use 0.01 for true metres from cm.",
    )
    segments: int = Field(32, ge=3, le=512, description="Vertices per ring.")
    rings_between: int = Field(
        8,
        ge=0,
        le=1000,
        description="Extra rings per table interval, monotone-cubic interpolated (0: the table "
        "rings only, as the catalogue).",
    )
    cap_apex: bool = Field(True, description="Close the first ring (a tiny ring becomes an apex).")
    cap_base: bool = Field(True, description="Close the last ring.")
    base: Point3 = Field((0.0, 0.0, 0.0), description="Where ring z_norm = 0 is centred (BU).")
    smooth: bool = Field(True, description="Smooth shading.")
    name: ObjectName = "Shell"

    @model_validator(mode="after")
    def _check(self) -> BuildShellArgs:
        for i in range(1, len(self.profiles)):
            if self.profiles[i].z_norm <= self.profiles[i - 1].z_norm:
                raise FieldError(
                    f"profiles[{i}].z_norm",
                    "rows must be sorted by strictly increasing z_norm "
                    f"({self.profiles[i - 1].z_norm:g} then {self.profiles[i].z_norm:g})",
                )
        for i, r in enumerate(self.profiles):
            if r.bump_k > 0 and r.bump_start_deg >= r.bump_end_deg:
                raise FieldError(
                    f"profiles[{i}].bump_start_deg", "a bump needs bump_start_deg < bump_end_deg"
                )
        return self


class ShellResult(ObjectResult):
    rings: int = Field(description="rings lofted (table rows plus interpolated ones)")
    height: float = Field(description="shell height in Blender units")
    source: str | None = Field(None, description="the profile table's source (default table)")


@tool("build_shell", BuildShellArgs, ShellResult, title="Build shell (loft through profiles)")
def build_shell(env: ToolEnv, args: BuildShellArgs) -> Output:
    """Loft a closed shell through a table of elliptic profiles (catalogue "LOFT DA PROFILI").

    Each row is an ellipse rx x ry at height z_norm * total_height, shifted by offset_x, with an
    optional outward bump over an angle range; rings_between adds smooth (no-overshoot) rings.
    With both caps it is a closed manifold (watertight, volume reported). The default table is
    the catalogue's heart in cm with unit 0.1 (1 BU = 10 cm).
    """
    res, _ = env.call("build_shell", args.model_dump())
    out = ShellResult.model_validate(res)
    return Output(out, summarize(out) + f"; {out.rings} rings")


# -- build_helix -------------------------------------------------------------------------------


#: Short citations of the helix presets (the full text is in recipes.helix and in the result).
HELIX_CITATIONS = {
    "b_dna": "Watson & Crick 1953; Arnott & Hukins 1972",
    "collagen": "Rich & Crick 1961; Bella et al. 1994",
}


def _preset_doc() -> str:
    return "; ".join(
        f"{k}: rise {p.rise} nm, twist {round(math.degrees(p.twist), 3):g} deg, radius "
        f"{p.radius} nm, {p.strands} strands ({HELIX_CITATIONS.get(k, p.name)})"
        for k, p in HELIX_PRESETS.items()
    )


class BuildHelixArgs(BaseModel):
    preset: Literal["b_dna", "collagen", "custom"] = Field(
        "b_dna",
        description="Source values, in nm (scale=1: 1 BU = 1 nm): " + _preset_doc() + ". "
        "'custom': give rise, twist_deg and radius. Explicit values override a preset's.",
    )
    steps: int = Field(20, ge=2, le=100_000, description="Points per strand (base pairs).")
    rise: FiniteFloat | None = Field(None, description="Height per step (BU before scale).")
    twist_deg: float | None = Field(
        None, ge=-360, le=360, allow_inf_nan=False, description="Turn per step (deg); sign = hand."
    )
    radius: PositiveFloat | None = Field(None, description="Helix radius (BU before scale).")
    phase_deg: FiniteFloat = Field(0.0, description="Start angle of strand 1 (deg).")
    strands: int | None = Field(
        None, ge=1, le=3, description="1, 2 (at 180 deg) or 3 (at 120 deg); default the preset's."
    )
    scale: float = Field(
        1.0, gt=0, le=1e6, allow_inf_nan=False, description="Multiplies every length."
    )
    base: Point3 = Field((0.0, 0.0, 0.0), description="Where the axis starts (BU, after scale).")
    sweep: bool = Field(True, description="Sweep the strands into tubes (else curves only).")
    strand_radius: float = Field(
        0.08, gt=0, le=1e6, allow_inf_nan=False, description="Tube radius (BU before scale)."
    )
    strand_segments: int = Field(8, ge=3, le=512, description="Sides of each strand tube.")
    rungs: bool | None = Field(
        None, description="Base-pair rungs between strands 1 and 2 (default: true for 2 strands)."
    )
    rung_radius: PositiveFloat | None = Field(None, description="Default 0.6 * strand_radius.")
    rung_segments: int = Field(8, ge=3, le=512, description="Sides of each rung cylinder.")
    separate_objects: bool = Field(
        False,
        description="One object per part (NAME_strand_1, ..., NAME_rungs) instead of one object "
        "with a material slot per part.",
    )
    centerlines: bool | None = Field(
        None, description="Also store each strand's centre line as a curve (default: not sweep)."
    )
    name: ObjectName = "Helix"

    @model_validator(mode="after")
    def _check(self) -> BuildHelixArgs:
        if self.preset == "custom":
            for key in ("rise", "twist_deg", "radius"):
                if getattr(self, key) is None:
                    raise FieldError(key, "is required with preset='custom'")
        p = HELIX_PRESETS.get(self.preset)
        rise = self.rise if self.rise is not None else (p.rise if p else 0.0)
        twist = self.twist_deg if self.twist_deg is not None else (1.0 if p else 0.0)
        if rise == 0 and twist == 0:
            raise FieldError("rise", "rise and twist_deg cannot both be 0")
        radius = self.radius if self.radius is not None else (p.radius if p else 1.0)
        if self.sweep and self.strand_radius >= radius:
            raise FieldError("strand_radius", f"must be < the helix radius ({radius:g})")
        strands = self.strands if self.strands is not None else (p.strands if p else 1)
        if self.rungs and strands != 2:
            raise FieldError("rungs", f"rungs pair two strands; strands is {strands}")
        return self


class HelixParameters(BaseModel):
    preset: str
    rise: float
    twist_deg: float
    radius: float
    strands: int
    pitch: float | None = Field(description="rise per full turn (BU before scale)")
    units_per_turn: float | None
    steps: int
    phase_deg: float
    scale: float
    source: str


class HelixResult(BaseModel):
    objects: list[ObjectResult] = Field(description="meshes: tubes and rungs")
    paths: list[PathResult] = Field(description="each strand's centre line")
    parameters: HelixParameters


@tool("build_helix", BuildHelixArgs, HelixResult, title="Build helix (DNA, collagen)")
def build_helix(env: ToolEnv, args: BuildHelixArgs) -> Output:
    """Helical strands (DNA, collagen, springs, ropes) about +Z, swept into tubes, with rungs.

    Point i of a strand is at angle phase + i * twist, height i * rise, on a circle of radius;
    strands are evenly spaced in phase. Presets state their published values (B-DNA:
    3.4 A per base pair, 36 deg, 10 per turn; collagen 10/3). Returns every object's mesh
    statistics and each strand's path statistics (curvature r / (r^2 + c^2), c = rise/twist).
    """
    res, _ = env.call("build_helix", args.model_dump())
    out = HelixResult.model_validate(res)
    p = out.parameters
    lines = [
        f"{p.preset} helix: {p.strands} strand(s) x {p.steps} points, rise {p.rise:g}, twist "
        f"{p.twist_deg:g} deg, radius {p.radius:g}, scale {p.scale:g}"
    ]
    lines += [summarize(o) for o in out.objects] + [_path_line(x) for x in out.paths]
    return Output(out, "\n".join(lines))


# -- grow_path ---------------------------------------------------------------------------------


class _Influence(BaseModel):
    weight: float = Field(1.0, ge=0, le=1e6, allow_inf_nan=False, description="w_i in the sum")


class GravityInfluence(_Influence):
    type: Literal["gravity"] = "gravity"
    direction: Point3 = Field((0.0, 0.0, -1.0), description="constant pull; (0,0,1) for shoots")


class LightInfluence(_Influence):
    type: Literal["light"] = "light"
    position: Point3 = Field(description="light position: grow toward it (phototropism)")


class AttractorInfluence(_Influence):
    type: Literal["attractor"] = "attractor"
    position: Point3 = Field(description="a point to reach for (a wall contact, a target)")


class RepulsionInfluence(_Influence):
    type: Literal["repulsion"] = "repulsion"
    center: Point3 = Field(description="obstacle centre: grow away from it")
    radius: float = Field(
        0.0, ge=0, le=1e6, allow_inf_nan=False, description="0: a point obstacle; > 0: a sphere"
    )
    falloff: PositiveFloat | None = Field(
        None, description="fade to zero over this distance beyond the radius (null: no fade)"
    )


class NoiseInfluence(_Influence):
    type: Literal["noise"] = "noise"
    frequency: float = Field(
        3.0, gt=0, le=1e6, allow_inf_nan=False, description="noise cells per metre (3: ~33 cm)"
    )
    seed: int | None = Field(None, ge=0, le=2**62, description="default: the call's seed")
    mode: Literal["offset", "curl"] = Field(
        "offset", description="'curl': divergence-free swirl (no sinks)"
    )
    subdivisions: int = Field(
        8,
        ge=0,
        le=16,
        description="The field is sampled on a lattice of 1/subdivisions of a noise cell and "
        "interpolated (fast; differs from exact noise by ~1% rms at 8); 0: exact noise.",
    )


Influence = Annotated[
    GravityInfluence | LightInfluence | AttractorInfluence | RepulsionInfluence | NoiseInfluence,
    Field(discriminator="type"),
]


class Waypoint(BaseModel):
    """Travel `distance`, then turn to `direction`; also accepted as the catalogue's
    [distance, direction] or [distance, direction, fillet_steps]."""

    @model_validator(mode="before")
    @classmethod
    def _from_pair(cls, value: Any) -> Any:
        if isinstance(value, list | tuple) and len(value) in (2, 3):
            return dict(zip(("distance", "direction", "fillet_steps"), value, strict=False))
        return value

    distance: float = Field(
        ge=0, le=1e6, allow_inf_nan=False, description="travel this far first (m)"
    )
    direction: Point3 = Field(description="then turn to this direction (non-zero)")
    fillet_steps: int | None = Field(
        None, ge=1, le=10_000, description="steps of this turn (default: the call's)"
    )

    @model_validator(mode="after")
    def _nonzero(self) -> Waypoint:
        if all(abs(c) < 1e-12 for c in self.direction):
            raise FieldError("direction", "must be a non-zero vector")
        return self


class GrowPathArgs(BaseModel):
    mode: Literal["propagate", "tropism", "waypoints"] | None = Field(
        None,
        description="'propagate': M(n+1) = M(n) T(step) Rx(alpha) Ry(beta), constant, per-step "
        "table or noise angles; 'tropism': D = normalize((1-W) L + W G) with influences; "
        "'waypoints': straight runs and filleted turns. Default: 'waypoints' when waypoints "
        "are given, 'tropism' when influences are, else 'propagate'.",
    )
    start: Point3 = Field((0.0, 0.0, 0.0), description="Start point (m).")
    direction: Point3 = Field((0.0, 0.0, 1.0), description="Initial direction (non-zero).")
    initial_normal: Point3 | None = Field(
        None, description="First frame's normal (propagate: the local X axis alpha turns about)."
    )
    steps: int = Field(
        100, ge=1, le=999_999, description="Steps (propagate, tropism); the path has steps + 1."
    )
    step_length: float = Field(
        0.01, gt=0, le=1e4, allow_inf_nan=False, description="Advance per step (m)."
    )
    alpha_deg: float = Field(
        0.0, ge=-180, le=180, allow_inf_nan=False, description="propagate: turn about local X."
    )
    beta_deg: float = Field(
        0.0, ge=-180, le=180, allow_inf_nan=False, description="propagate: turn about local Y."
    )
    alpha_table_deg: list[FiniteFloat] | None = Field(
        None,
        max_length=MAX_TABLE,
        description="propagate: one alpha per step (replaces alpha_deg).",
    )
    beta_table_deg: list[FiniteFloat] | None = Field(
        None, max_length=MAX_TABLE, description="propagate: one beta per step (replaces beta_deg)."
    )
    noise_amplitude_deg: float = Field(
        0.0,
        ge=0,
        le=180,
        allow_inf_nan=False,
        description="propagate: adds smooth 1D gradient noise of this amplitude to both angles.",
    )
    noise_frequency: float = Field(
        0.1, gt=0, le=1e3, allow_inf_nan=False, description="propagate: noise cells per step."
    )
    W: float = Field(
        0.3, ge=0, le=1, allow_inf_nan=False, description="tropism: weight of the influences."
    )
    influences: list[Influence] = Field(
        default_factory=list,
        max_length=64,
        description="tropism: combined as normalize(sum w_i g_i); empty: straight growth.",
        examples=[[{"type": "noise", "frequency": 3.0}, {"type": "gravity", "weight": 0.3}]],
    )
    seed: int = Field(0, ge=0, le=2**62, description="Noise seed (propagate noise, tropism).")
    waypoints: list[Waypoint] | None = Field(
        None,
        max_length=1000,
        description="waypoints: go distance, then turn to direction; in order.",
        examples=[
            [{"distance": 0.1, "direction": [1, 0, 0]}, {"distance": 0.1, "direction": [0, 0, 1]}]
        ],
    )
    fillet_steps: int = Field(
        8, ge=1, le=10_000, description="waypoints: steps per turn (1: a sharp corner)."
    )
    end_distance: float = Field(
        0.0, ge=0, le=1e6, allow_inf_nan=False, description="waypoints: run after the last turn."
    )
    sweep_radius: PositiveFloat | None = Field(
        None, description="Also build a capped tube of this radius (m) along the path."
    )
    segments: int = Field(12, ge=3, le=512, description="Tube sides.")
    caps: bool = Field(True, description="Cap the tube's ends.")
    name: ObjectName = "Path"

    @model_validator(mode="after")
    def _check(self) -> GrowPathArgs:
        if self.mode is None:
            self.mode = (
                "waypoints" if self.waypoints else "tropism" if self.influences else "propagate"
            )
        if all(abs(c) < 1e-12 for c in self.direction):
            raise FieldError("direction", "must be a non-zero vector")
        if self.mode == "waypoints" and not self.waypoints:
            raise FieldError("waypoints", "mode 'waypoints' needs at least one waypoint")
        if self.mode != "waypoints" and self.waypoints:
            raise FieldError(
                "waypoints", f"only used with mode='waypoints' (mode is {self.mode!r})"
            )
        if self.mode != "tropism" and self.influences:
            raise FieldError("influences", f"only used with mode='tropism' (mode is {self.mode!r})")
        for key in ("alpha_table_deg", "beta_table_deg"):
            table = getattr(self, key)
            if table is None:
                continue
            if self.mode != "propagate":
                raise FieldError(key, f"only used with mode='propagate' (mode is {self.mode!r})")
            if len(table) != self.steps:
                raise FieldError(key, f"needs one angle per step ({self.steps}), got {len(table)}")
        return self


class ClosedForm(BaseModel):
    """The helix that constant propagation angles trace (a screw motion, Chasles)."""

    radius: float = Field(description="helix radius (m); 0 for a straight line")
    pitch: float | None = Field(description="rise per full turn (m); null when it never turns")
    rise_per_step: float
    angle_per_step_deg: float
    axis: list[float]
    axis_point: list[float]


class Turn(BaseModel):
    angle_deg: float
    fillet_steps: int
    bend_radius: float | None = Field(description="exact: step / (2 sin(angle / (2 N))) (m)")
    bend_radius_approx: float | None = Field(description="step * N / angle (m)")


class GrowPathResult(BaseModel):
    mode: str
    path: PathResult
    frames: FramesSummary
    tube: ObjectResult | None = None
    closed_form: ClosedForm | None = Field(None, description="propagate with constant angles")
    turns: list[Turn] | None = Field(None, description="waypoints: each turn and its fillet")


@tool("grow_path", GrowPathArgs, GrowPathResult, title="Grow path (propagate, tropism, waypoints)")
def grow_path(env: ToolEnv, args: GrowPathArgs) -> Output:
    """Grow a 3D path step by step and store it as a curve object (optionally also a tube).

    One growth engine, three modes: 'propagate' chains frames (constant angles trace an exact
    helix, reported as closed_form), 'tropism' blends the current direction with gravity,
    light, attractors, obstacle repulsion and noise (W 0.2-0.4 for sinuous vessels), and
    'waypoints' runs straight then turns with fillets of radius ~ step * fillet_steps / angle.
    Returns the path's length, points and curvature, a frames summary, and the tube's mesh
    statistics when sweep_radius is given. Sweep the curve later with
    build_vessel(spine_object=<name>).
    """
    res, _ = env.call("grow_path", args.model_dump())
    out = GrowPathResult.model_validate(res)
    text = f"{out.mode}: " + _path_line(out.path)
    if out.closed_form is not None:
        c = out.closed_form
        pitch = f"{c.pitch:.6g} m" if c.pitch is not None else "none"
        text += f"; closed form: helix radius {c.radius:.6g} m, pitch {pitch}"
    if out.turns:
        text += "; turns: " + ", ".join(
            f"{t.angle_deg:.1f} deg r={t.bend_radius:.4g} m"
            if t.bend_radius is not None
            else f"{t.angle_deg:.1f} deg"
            for t in out.turns
        )
    if out.tube is not None:
        text += "\n" + summarize(out.tube)
    return Output(out, text)


# -- build_vertebral_column -------------------------------------------------------------------


class BuildVertebralColumnArgs(BaseModel):
    preset: Literal["lumbar", "custom"] = Field(
        "lumbar",
        description="'lumbar': L5..L1, 33 mm apart, segmental lordosis 14, 10, 7, 4 deg, heights "
        "~25 mm, radius 22 mm (catalogue lumbar_spine; Been & Kalichman 2014). Explicit fields "
        "override it. 'custom': count 5, spacing 0.033, straight, unless given.",
    )
    count: int | None = Field(None, ge=1, le=500, description="Number of vertebral bodies.")
    spacing: PositiveFloat | None = Field(None, description="Centre-to-centre distance (m).")
    angles_deg: float | list[FiniteFloat] | None = Field(
        None,
        description="Bend between body i and i+1 (deg), one value or count - 1: positive = "
        "lordosis (convex anteriorly, +X), negative = kyphosis.",
    )
    heights: PositiveFloat | list[PositiveFloat] | None = Field(
        None, description="Body heights (m), one or one per body."
    )
    radius: PositiveFloat | list[PositiveFloat] | None = Field(
        None, description="Body radii (m), one or one per body."
    )
    names: list[Annotated[str, Field(min_length=1, max_length=40)]] | None = Field(
        None, description="Body labels (default L5..L1 for the preset, else V1..Vn)."
    )
    segments: int = Field(24, ge=3, le=512, description="Sides of each body.")
    upright: bool = Field(True, description="Turn the column so first-to-last centre is +Z.")
    base: Point3 = Field((0.0, 0.0, 0.0), description="First body's centre (m).")
    separate_objects: bool = Field(
        True,
        description="One object per body (NAME_L5, ...; origin at its centre, its local Z "
        "along the column) instead of one mesh.",
    )
    centerline: bool = Field(False, description="Also store the centres as a curve object.")
    name: ObjectName = "Spine"

    @model_validator(mode="after")
    def _check(self) -> BuildVertebralColumnArgs:
        preset = LUMBAR_PRESET if self.preset == "lumbar" else {}
        n = self.count if self.count is not None else preset.get("count", 5)
        angles = self.angles_deg
        if isinstance(angles, list) and len(angles) != n - 1:
            raise FieldError(
                "angles_deg", f"needs one value or {n - 1} (one per gap), got {len(angles)}"
            )
        if angles is not None and any(abs(x) >= 180 for x in np.atleast_1d(angles)):
            raise FieldError("angles_deg", "each bend must be within (-180, 180) deg")
        for key in ("heights", "radius", "names"):
            v = getattr(self, key)
            if isinstance(v, list) and len(v) != n:
                raise FieldError(key, f"needs one value or {n} (one per body), got {len(v)}")
        if self.count is not None and self.preset == "lumbar" and self.count != 5:
            for key in ("angles_deg", "heights", "names"):
                if getattr(self, key) is None:
                    raise FieldError(
                        key, f"the lumbar preset has 5 bodies; with count={self.count} give {key}"
                    )
        return self


class VertebralBody(BaseModel):
    name: str
    object: str = Field(description="the object holding it")
    center: list[float]
    axis: list[float] = Field(description="the body's axis (local Z): the column's tangent")
    anterior: list[float] = Field(description="local X: the direction lordosis bulges toward")
    height: float
    radius: float
    axis_to_chord_deg: float | None = Field(
        description="angle between the axis and the chord through the neighbouring centres"
    )


class ColumnResult(BaseModel):
    objects: list[ObjectResult]
    bodies: list[VertebralBody]
    path: PathResult | None = Field(description="the centres as a path (curve when centerline)")
    total_angle_deg: float = Field(description="sum of the segment bends")
    source: str | None = None


@tool(
    "build_vertebral_column",
    BuildVertebralColumnArgs,
    ColumnResult,
    title="Build vertebral column (lordosis / kyphosis)",
)
def build_vertebral_column(env: ToolEnv, args: BuildVertebralColumnArgs) -> Output:
    """Vertebral bodies placed by propagated frames, each oriented along the local tangent.

    Body i+1 = body i . R(a_i / 2) . T(spacing) . R(a_i / 2) with R about the lateral axis,
    so every body's axis bisects its chords (on a constant bend the bodies lie on a circle of
    radius spacing / (2 sin(a / 2)), each axis tangent to it). Default: the lumbar preset.
    Returns each object's mesh statistics and every body's centre and axis.
    """
    res, _ = env.call("build_vertebral_column", args.model_dump())
    out = ColumnResult.model_validate(res)
    text = (
        f"{len(out.bodies)} vertebral bodies ({', '.join(b.name for b in out.bodies[:8])}"
        f"{' ...' if len(out.bodies) > 8 else ''}), total bend {out.total_angle_deg:g} deg"
    )
    if out.path is not None:
        text += "; centres: " + _path_line(out.path)
    return Output(out, text + "\n" + "\n".join(summarize(o) for o in out.objects[:8]))


# -- run_preset --------------------------------------------------------------------------------


class RunPresetArgs(BaseModel):
    name: Literal["coronary_lad", "dna_three_lines", "lumbar_spine"] = Field(
        description="'coronary_lad': S-shaped LAD tapering 3 -> 1.2 mm, as a curve plus a tube; "
        "'dna_three_lines': the catalogue's 20-point double helix, two curves and tubes; "
        "'lumbar_spine': L5..L1 with lordosis (build_vertebral_column's preset)."
    )


class PresetResult(BaseModel):
    preset: str
    objects: list[ObjectResult]
    paths: list[PathResult]
    units: str
    source: str
    bodies: list[VertebralBody] | None = None


@tool("run_preset", RunPresetArgs, PresetResult, title="Run a catalogue preset")
def run_preset(env: ToolEnv, args: RunPresetArgs) -> Output:
    """Build one of the catalogue's recurring patterns in one call (recipes.presets).

    coronary_lad (a tapering tube on an S-shaped spine, m), dna_three_lines (the catalogue's
    "DNA in 3 lines": two 20-point strands, tubes r = 0.06), lumbar_spine (five vertebral
    bodies with lordosis). Every path is also stored as a curve; statistics come back for each
    mesh and path. For other sizes use build_vessel / build_helix / build_vertebral_column.
    """
    res, _ = env.call("run_preset", args.model_dump())
    out = PresetResult.model_validate(res)
    lines = [f"preset {out.preset} ({out.units})"]
    lines += [summarize(o) for o in out.objects] + [_path_line(p) for p in out.paths]
    return Output(out, "\n".join(lines))


# -- the demo's kinematic scene ---------------------------------------------------------------


def demo_calls() -> list[tuple[str, dict[str, Any]]]:
    """(tool, arguments) for the demo's kinematic scene, laid out side by side (m): the
    coronary LAD preset at the origin, a B-DNA double helix (scale 0.02: 2 cm radius) at
    x = 0.15, the lumbar column at x = -0.15, and a filleted waypoint pipe from x = 0.28."""
    return [
        ("run_preset", {"name": "coronary_lad"}),
        (
            "build_helix",
            {
                "preset": "b_dna",
                "steps": 30,
                "scale": 0.02,
                "base": [0.15, 0.0, 0.0],
                "name": "DNA",
            },
        ),
        ("build_vertebral_column", {"preset": "lumbar", "base": [-0.15, 0.0, 0.03]}),
        (
            "grow_path",
            {
                "mode": "waypoints",
                "start": [0.28, 0.0, 0.0],
                "direction": [0.0, 0.0, 1.0],
                "step_length": 0.004,
                "fillet_steps": 10,
                "waypoints": [
                    {"distance": 0.06, "direction": [1.0, 0.0, 0.0]},
                    {"distance": 0.05, "direction": [0.0, 0.0, 1.0]},
                    {"distance": 0.04, "direction": [-1.0, 0.0, 0.0]},
                ],
                "end_distance": 0.04,
                "sweep_radius": 0.006,
                "segments": 16,
                "name": "Pipe",
            },
        ),
    ]
