"""Graph tools: scatter_points, connect_points, space_colonization, sweep_graph,
build_coronary_tree (catalogue Sez. 10.C, 12, 13). Units: metres.

A point cloud is a vertex-only mesh object; a graph is a mesh whose edges are the graph's
(faces where they exist); a tree also stores its parent links as the point attribute
bp_parent. Tools take these objects by name, so a workflow reads: scatter_points ->
connect_points / space_colonization -> sweep_graph (tubes, Murray radii, one watertight mesh).

Also `demo_calls()`: the tool calls of the demo's graph scene (a coronary tree and a foam).
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..models import FiniteFloat, ObjectName, ObjectResult, Point3, PositiveFloat, summarize
from .base import TOOLS, FieldError, Output, ToolEnv, tool

GROUP = "graphs"

STRICT = ConfigDict(extra="forbid")


def _one_of(model: BaseModel, *fields: str) -> None:
    given = [f for f in fields if getattr(model, f) is not None]
    if len(given) != 1:
        raise FieldError(fields[0], f"give exactly one of {', '.join(fields)}")


# ----------------------------------------------------------------------------- shared results


class GraphStats(BaseModel):
    """The graph as Blender holds it: its vertices and every edge of the mesh."""

    nodes: int
    edges: int
    components: int = Field(description="connected pieces")
    total_length: float = Field(description="sum of edge lengths (m)")
    mean_length: float = Field(description="mean edge length (m)")
    degree_histogram: dict[int, int] = Field(description="{degree: number of nodes}")
    max_degree: int
    leaves: int = Field(description="nodes of degree 1")
    junctions: int = Field(description="nodes of degree >= 3")
    is_forest: bool = Field(description="no cycle")
    is_tree: bool = Field(description="no cycle and one component")
    cycle_rank: int = Field(description="independent cycles: edges - nodes + components")


def _graph_line(g: GraphStats) -> str:
    hist = ", ".join(f"{d}: {c}" for d, c in sorted(g.degree_histogram.items()))
    return (
        f"graph: {g.nodes:,} nodes, {g.edges:,} edges, {g.components} component(s), "
        f"total length {g.total_length:.4g} m, degrees {{{hist}}}"
    )


# ----------------------------------------------------------------------------- scatter_points


class ScatterArgs(BaseModel):
    model_config = STRICT

    mode: Literal["box", "sphere", "sphere_surface", "inside_object", "on_surface"] = Field(
        "box",
        description="Where the points go: in a box (center, size), in a ball or ellipsoid "
        "(center, radius or radii), on a sphere (center, radius), inside a closed mesh "
        "object (object), on an object's faces (object, offset).",
    )
    count: int | None = Field(
        None,
        ge=1,
        le=2_000_000,
        description="Number of points. May be omitted with min_spacing: then as many as fit.",
    )
    seed: int = Field(0, ge=0, description="Random seed: the same call gives the same points.")
    min_spacing: PositiveFloat | None = Field(
        None,
        description="Poisson-disk sampling: no two points closer than this (m). Asking for "
        "more points than fit is refused with the number that did fit.",
    )
    center: Point3 = Field((0.0, 0.0, 0.0), description="Box / ball / sphere centre (m).")
    size: Point3 = Field(
        (1.0, 1.0, 1.0),
        description="Box edge lengths (m), each >= 0; a 0 makes the cloud flat on that axis.",
    )
    radius: PositiveFloat = Field(0.5, description="Ball / sphere radius (m).")
    radii: tuple[PositiveFloat, PositiveFloat, PositiveFloat] | None = Field(
        None, description="Ellipsoid semi-axes (m) for mode 'sphere' (overrides radius)."
    )
    object: ObjectName | None = Field(
        None, description="The mesh object for 'inside_object' (closed) and 'on_surface'."
    )
    offset: FiniteFloat = Field(
        0.0, description="'on_surface': move each point this far along its face normal (m)."
    )
    name: ObjectName = "Points"

    @model_validator(mode="after")
    def _check(self) -> ScatterArgs:
        if self.count is None and self.min_spacing is None:
            raise FieldError("count", "is required unless min_spacing is given (then: fill)")
        if self.mode in ("inside_object", "on_surface") and self.object is None:
            raise FieldError("object", f"is required for mode {self.mode!r}")
        if self.mode == "box" and (min(self.size) < 0 or max(self.size) <= 0):
            raise FieldError("size", "must be >= 0 on every axis and > 0 on at least one")
        if self.offset and self.mode != "on_surface":
            raise FieldError("offset", "only applies to mode 'on_surface'")
        return self


class PointsReport(BaseModel):
    count: int
    mode: str
    source: str
    seed: int
    min_spacing: float | None
    min_distance: float | None = Field(description="measured closest pair (m)")
    mean_nn_distance: float | None = Field(description="mean nearest-neighbour distance (m)")


class PointsResult(ObjectResult):
    points: PointsReport


@tool("scatter_points", ScatterArgs, PointsResult, title="Scatter points (a point cloud)")
def scatter_points(env: ToolEnv, args: ScatterArgs) -> Output:
    """A seeded point cloud as a vertex-only mesh object that other tools take by name.

    In a box, a ball or ellipsoid, on a sphere, inside a closed mesh (ray parity) or on a
    mesh's faces (area-weighted, optional offset along the normal). min_spacing gives
    Poisson-disk (blue-noise) points by dart throwing. Reports the measured closest pair.
    """
    res, _ = env.call("scatter_points", args.model_dump())
    out = PointsResult.model_validate(res)
    p = out.points
    md = f", closest pair {p.min_distance:.4g} m" if p.min_distance is not None else ""
    return Output(out, f"{out.name}: {p.count:,} points ({p.source}){md}")


# ----------------------------------------------------------------------------- connect_points


class ConnectArgs(BaseModel):
    model_config = STRICT

    points_object: ObjectName | None = Field(
        None, description="A mesh object whose vertices are the points (e.g. scatter_points)."
    )
    points: list[Point3] | None = Field(
        None, max_length=2_000_000, description="Or the points themselves, [x, y, z] (m)."
    )
    mode: Literal["plexus", "delaunay", "voronoi", "mst"] = Field(
        "plexus",
        description="plexus: every pair closer than d_max; delaunay: triangulation (2D "
        "surface, 3D edges, or the convex hull); voronoi: closed convex cells (or ridge "
        "edges); mst: Euclidean minimum spanning tree.",
    )
    d_max: PositiveFloat | None = Field(
        None, description="plexus: link distance (m), required; pairs at exactly d_max are out."
    )
    max_neighbors: int | None = Field(
        None, ge=1, le=10_000, description="plexus: keep each point's k shortest links."
    )
    neighbor_rule: Literal["both", "either"] = Field(
        "both",
        description="plexus with max_neighbors: keep a link both ends keep (degree <= k) or "
        "one that either end keeps.",
    )
    delaunay_dim: Literal[2, 3] | None = Field(
        None,
        description="delaunay: 2 (default) = triangulate in the plane normal to `normal` "
        "(terrain: heights kept), 3 = the tetrahedralization's edges; voronoi edges: 2 = in "
        "XY, 3 (default) = in space. Voronoi cells are always 3D.",
    )
    normal: Point3 | None = Field(
        None, description="delaunay_dim 2: the 'up' direction (default +Z)."
    )
    hull: bool = Field(
        False, description="delaunay_dim 3: the convex hull as a closed mesh instead of edges."
    )
    voronoi_output: Literal["cells", "edges"] = Field(
        "cells", description="voronoi: closed convex 3D cells, or the finite ridges' edges."
    )
    clip: Literal["box", "sphere"] = Field("box", description="voronoi cells: clip region.")
    clip_min: Point3 | None = Field(
        None, description="Clip box minimum (m); default the points' box grown 5 %."
    )
    clip_max: Point3 | None = Field(None, description="Clip box maximum (m).")
    clip_center: Point3 | None = Field(
        None, description="Clip sphere centre (m); default the points' centroid."
    )
    clip_radius: PositiveFloat | None = Field(
        None, description="Clip sphere radius (m); default 1.05 x the farthest point."
    )
    sphere_planes: int = Field(
        128,
        ge=8,
        le=2000,
        description="Tangent planes approximating the clip sphere (volume +2.5 % at 128).",
    )
    gap: float = Field(
        0.0, ge=0, allow_inf_nan=False, description="voronoi cells: gap between cells (m)."
    )
    shrink: float = Field(
        0.0, ge=0, lt=1, description="voronoi cells: shrink each cell toward its seed (0..1)."
    )
    name: ObjectName | None = Field(None, description="Default: the mode's name.")

    @model_validator(mode="after")
    def _check(self) -> ConnectArgs:
        _one_of(self, "points_object", "points")
        if self.mode == "plexus" and self.d_max is None:
            raise FieldError("d_max", "is required for mode 'plexus' (link distance, m)")
        if (self.clip_min is None) != (self.clip_max is None):
            raise FieldError("clip_max", "give clip_min and clip_max together")
        if self.clip_min is not None and not all(
            h > lo for lo, h in zip(self.clip_min, self.clip_max or ())
        ):
            raise FieldError("clip_max", "must exceed clip_min on every axis")
        if self.hull and (self.mode != "delaunay" or self.delaunay_dim != 3):
            raise FieldError("hull", "is for mode 'delaunay' with delaunay_dim=3")
        return self


class ConnectReport(BaseModel):
    mode: str
    output: str = Field(description="edges, triangles, hull or cells")
    source: str
    points: int
    delaunay_dim: int | None = None
    d_max: float | None = None
    clip: dict[str, Any] | None = None
    clip_volume: float | None = Field(None, description="volume of the clip region (m^3)")
    cells: int | None = Field(None, description="closed cells built")
    cells_dropped: int | None = Field(None, description="seeds whose cell the gap swallowed")
    cell_volume_total: float | None = Field(None, description="sum of cell volumes (m^3)")
    cell_volume_min: float | None = None
    cell_volume_max: float | None = None
    gap: float | None = None
    shrink: float | None = None


class ConnectResult(ObjectResult):
    graph: GraphStats
    connect: ConnectReport


@tool("connect_points", ConnectArgs, ConnectResult, title="Connect points (plexus, Delaunay, ...)")
def connect_points(env: ToolEnv, args: ConnectArgs) -> Output:
    """A graph between the points of a cloud, as a mesh, with its statistics.

    plexus: KD-tree pairs closer than d_max (optionally k nearest); delaunay: 2D surface
    (terrain, heights kept), 3D tetrahedralization edges, or the convex hull (Qhull);
    voronoi: every cell clipped to a box or sphere as a closed convex solid (gap, shrink for
    foam; material index = cell) or the ridge edges; mst: the Euclidean minimum spanning
    tree (Delaunay + Kruskal). Reports nodes, edges, components, total length and the degree
    histogram as Blender holds them, and for cells their count and volumes vs the clip volume.
    """
    res, _ = env.call("connect_points", args.model_dump())
    out = ConnectResult.model_validate(res)
    c = out.connect
    cells = ""
    if c.cells is not None:
        cells = (
            f"; {c.cells} closed cells, volume {c.cell_volume_total:.6g} of the clip's "
            f"{c.clip_volume:.6g} m^3"
        )
    return Output(out, f"{summarize(out)}; {_graph_line(out.graph)}{cells}")


# ----------------------------------------------------------------------------- colonization


class Root(BaseModel):
    model_config = STRICT

    position: Point3 = Field(description="Where the tree starts (m).")
    direction: Point3 | None = Field(
        None,
        description="Initial growth direction while no attractor is in reach (default: "
        "toward the attractors' centroid).",
    )


class ColonizeArgs(BaseModel):
    model_config = STRICT

    attractors_object: ObjectName | None = Field(
        None, description="A mesh object whose vertices are the attractors (scatter_points)."
    )
    attractors: list[Point3] | None = Field(
        None, max_length=1_000_000, description="Or the attractors themselves (m)."
    )
    attractor_count: int | None = Field(
        None,
        ge=1,
        le=1_000_000,
        description="Or generate this many uniformly in an ellipsoid (attractor_center, "
        "attractor_radii, attractor_seed).",
    )
    attractor_center: Point3 = Field(
        (0.0, 0.0, 0.0), description="Centre of the generated attractor ellipsoid (m)."
    )
    attractor_radii: tuple[PositiveFloat, PositiveFloat, PositiveFloat] = Field(
        (0.5, 0.5, 0.5), description="Semi-axes of the generated attractor ellipsoid (m)."
    )
    attractor_seed: int = Field(0, ge=0, description="Random seed of the generated attractors.")
    roots: list[Root | Point3] = Field(
        min_length=1,
        max_length=10_000,
        description="Tree starts: {position, direction} or just [x, y, z]; one tree each.",
        examples=[[{"position": [0, 0, -1], "direction": [0, 0, 1]}]],
    )
    step: PositiveFloat = Field(0.05, description="Segment length D (m).")
    influence_radius: PositiveFloat | None = Field(
        None,
        description="d_i: an attractor pulls its nearest node only within this distance (m); "
        "null = unlimited. Rule of thumb 5-10 D.",
    )
    kill_distance: PositiveFloat | None = Field(
        None, description="d_k < d_i: attractors this close to a node are removed (m); default 2 D."
    )
    tropism: Point3 | None = Field(
        None, description="A direction every growth step leans toward (gravity, light)."
    )
    tropism_weight: float | None = Field(
        None, ge=0, le=1, description="Blend weight W of the tropism (default 0.2 with tropism)."
    )
    max_iterations: int = Field(1000, ge=1, le=100_000, description="Growth steps at most.")
    max_nodes: int | None = Field(
        None, ge=1, description="Stop after this many nodes (default: the vertex cap)."
    )
    trunk_steps: int | None = Field(
        None, ge=0, description="Straight steps a root may take before any attractor is in reach."
    )
    min_gap: float | None = Field(
        None,
        ge=0,
        allow_inf_nan=False,
        description="A new node closer than this to an existing one is skipped (default D/10): "
        "the stop rule.",
    )
    name: ObjectName = "Tree"

    @model_validator(mode="after")
    def _check(self) -> ColonizeArgs:
        _one_of(self, "attractors_object", "attractors", "attractor_count")
        if (
            self.influence_radius is not None
            and self.kill_distance is not None
            and self.kill_distance >= self.influence_radius
        ):
            raise FieldError(
                "kill_distance",
                f"must be < influence_radius ({self.influence_radius:g}), got "
                f"{self.kill_distance:g}",
            )
        return self


class ColonizationReport(BaseModel):
    nodes: int
    roots: int
    iterations: int
    stop_reason: str = Field(
        description="attractors_exhausted, no_progress, no_growth, max_iterations, max_nodes"
    )
    attractors_total: int
    attractors_left: int = Field(description="attractors never reached")
    leaves: int
    branch_points: int = Field(description="nodes with >= 2 children")
    branches: int = Field(description="chains between roots, forks and leaves")
    depth: int = Field(description="most hops from a root")
    total_length: float = Field(description="m")
    attractor_source: str
    kill_distance: float = Field(description="the kill distance used (m)")
    influence_radius: float | None = Field(description="the influence radius (m); null: unlimited")
    grow_ms: float


class ColonizeResult(ObjectResult):
    graph: GraphStats
    colonization: ColonizationReport
    attributes: list[str] = Field(description="point attributes on the tree mesh")


@tool("space_colonization", ColonizeArgs, ColonizeResult, title="Space colonization (tree)")
def space_colonization(env: ToolEnv, args: ColonizeArgs) -> Output:
    """Grow trees from roots toward attraction points (Runions et al. 2007).

    Each step every attractor pulls its nearest node within influence_radius; pulled nodes
    grow one child of length step toward their attractors' mean direction (leaning toward
    tropism); attractors within kill_distance of a node are removed. Stops when attractors
    run out or growth stalls (a child landing on an existing node is skipped). The tree is an
    edge mesh; point attributes bp_parent (-1 for roots), bp_root and bp_born (iteration)
    keep its structure for sweep_graph. Reports nodes, branches, depth, attractors left and
    why it stopped. Sends a progress notification per iteration; cancelling the call stops it
    at the next iteration and changes nothing.
    """
    payload = args.model_dump()
    payload["roots"] = [
        r.model_dump() if isinstance(r, Root) else {"position": list(r), "direction": None}
        for r in args.roots
    ]
    res, _ = env.call("space_colonization", payload)
    out = ColonizeResult.model_validate(res)
    c = out.colonization
    return Output(
        out,
        f"{out.name}: {c.nodes:,} nodes, {c.branches:,} branches, depth {c.depth}, "
        f"{c.leaves:,} leaves; {c.attractors_left:,} of {c.attractors_total:,} attractors "
        f"left; stopped: {c.stop_reason} after {c.iterations} iterations",
    )


# ----------------------------------------------------------------------------- sweep_graph


class SweepGraphArgs(BaseModel):
    model_config = STRICT

    graph_object: ObjectName = Field(
        description="A graph mesh (space_colonization, connect_points): its edges are swept."
    )
    radius_mode: Literal["murray", "uniform"] = Field(
        "murray",
        description="murray: radii from the leaves up, r_parent^n = sum r_child^n (needs a "
        "tree); uniform: one radius everywhere (any graph, cycles allowed).",
    )
    murray_exponent: float = Field(
        3.0,
        ge=1,
        le=4,
        description="n in Murray's law: 3 for blood vessels (Murray 1926), ~2-2.5 for plants.",
    )
    root_radius: PositiveFloat | list[PositiveFloat] | None = Field(
        None, description="Murray: radius at each tree's root (m), one value or one per tree."
    )
    leaf_radius: PositiveFloat | None = Field(
        None,
        description="Murray: radius at the leaves (m) instead (default 0.2 x mean edge length).",
    )
    radius: PositiveFloat | None = Field(
        None, description="uniform: the tube radius (m); default 0.1 x the mean edge length."
    )
    root_position: Point3 | None = Field(
        None,
        description="A tree without bp_parent links is rooted at its vertex nearest this "
        "point (default: its lowest vertex).",
    )
    pieces: Literal["branch", "edge"] = Field(
        "branch", description="One tube per branch (chain between forks) or per edge."
    )
    segments: int = Field(12, ge=3, le=64, description="Points around each tube.")
    smooth_iterations: int = Field(
        1, ge=0, le=4, description="Chaikin corner cutting of each branch (ends kept)."
    )
    junction_spheres: bool = Field(True, description="A sphere at every fork (round joints).")
    junction_subdivisions: int = Field(2, ge=0, le=4, description="Icosphere level of those.")
    extend: float = Field(
        0.5,
        ge=0,
        le=4,
        description="Branch ends meeting others reach this many radii into them (overlap).",
    )
    join: bool = Field(
        True,
        description="Union every tube and sphere into ONE closed manifold mesh (boolean), "
        "checked; false: separate closed tubes in one object.",
    )
    solver: Literal["MANIFOLD", "EXACT"] = Field(
        "MANIFOLD", description="Union solver; EXACT is tried when MANIFOLD fails the check."
    )
    name: ObjectName | None = Field(None, description="Default: '<graph_object>_Tubes'.")

    @model_validator(mode="after")
    def _check(self) -> SweepGraphArgs:
        if self.radius_mode == "murray":
            if self.root_radius is not None and self.leaf_radius is not None:
                raise FieldError("leaf_radius", "give root_radius or leaf_radius, not both")
            if self.radius is not None:
                raise FieldError("radius", "is for radius_mode 'uniform'")
        else:
            for f in ("root_radius", "leaf_radius"):
                if getattr(self, f) is not None:
                    raise FieldError(f, "is for radius_mode 'murray'; give radius")
        return self


class Attempt(BaseModel):
    solver: str
    ok: bool | None = None
    problems: list[str] = Field(default_factory=list)
    skipped: str | None = None
    ms: float | None = None
    parts: int | None = None
    closed_shells: int | None = None
    slivers_removed: int = Field(
        0, description="closed pieces of negligible volume where two surfaces grazed, removed"
    )
    voids: int = Field(0, description="enclosed empty pockets (pieces of negative volume)")


class SweepReport(BaseModel):
    graph_object: str
    joined: bool = Field(description="one boolean union, checked closed manifold")
    pieces: str
    branches: int
    tubes: int
    junction_spheres: int
    components: int = Field(description="connected pieces of the input graph")
    segments: int
    smooth_iterations: int
    extend: float
    radius_mode: str
    radius_source: str
    radius_min: float
    radius_max: float
    parent_links: str | None = None
    murray_exponent: float | None = None
    trees: int | None = None
    root_radii: list[float] | None = None
    leaf_radius_min: float | None = None
    leaf_radius_max: float | None = None
    bifurcations: int | None = None
    murray_residual_max: float | None = Field(
        None, description="max over forks of |r_p^n - sum r_c^n| / r_p^n"
    )
    solver_requested: str | None = None
    solver_used: str | None = None
    fallback_reason: str | None = None
    attempts: list[Attempt] = Field(default_factory=list)
    input_parts: int | None = None
    input_vertices: int | None = None
    parts_volume_sum: float | None = Field(None, description="m^3, before the union")
    join_ms: float | None = None


class SweepResult(ObjectResult):
    sweep: SweepReport


def _sweep_line(s: SweepReport) -> str:
    how = (
        f"joined by {s.solver_used} ({s.input_parts} parts, {s.join_ms:.0f} ms)"
        if s.joined
        else "not joined (separate closed tubes)"
    )
    mur = ""
    if s.radius_mode == "murray":
        mur = (
            f"; Murray n={s.murray_exponent:g}: {s.bifurcations} forks, residual max "
            f"{s.murray_residual_max:.2g}, radii {s.radius_min:.3g}..{s.radius_max:.3g} m"
        )
    return f"{s.tubes} tubes + {s.junction_spheres} junction spheres, {how}{mur}"


@tool("sweep_graph", SweepGraphArgs, SweepResult, title="Sweep graph (tubes, Murray)", timeout=300)
def sweep_graph(env: ToolEnv, args: SweepGraphArgs) -> Output:
    """Give a graph thickness: every branch swept as a closed tube along rotation-minimizing
    frames, radii by Murray's law from the leaves up (or uniform), spheres at the forks.

    join=true unions every part with the MANIFOLD boolean (one batched union; EXACT as the
    fallback) into ONE mesh and checks it: closed manifold (0 boundary, 0 non-manifold edges),
    volume > 0 and within the parts' bounds, no more pieces than the graph has components;
    a union that fails the check is an error, never reported as joined. Reports the Murray
    residual at every fork (max), the radii, and the solver used.
    """
    res, _ = env.call("sweep_graph", args.model_dump())
    out = SweepResult.model_validate(res)
    return Output(out, f"{summarize(out)}; {_sweep_line(out.sweep)}")


# ----------------------------------------------------------------------------- coronary tree


class CoronaryArgs(BaseModel):
    model_config = STRICT

    heart: ObjectName | None = Field(
        None,
        description="The heart mesh (e.g. build_heart's 'Heart': apex at the bottom, base on "
        "top, left heart on +x, front on +y). Default: an ellipsoid stand-in 0.13 m tall "
        "(86 x 62 mm wide, Gray's Anatomy proportions), added to the scene.",
    )
    attractor_count: int = Field(
        1200, ge=10, le=100_000, description="Attraction points on the heart's surface."
    )
    attractor_seed: int = Field(0, ge=0, description="Random seed of the surface attractors.")
    attractor_max_height: float = Field(
        0.66,
        gt=0,
        le=1,
        description="Attractors only below this fraction of the heart's height (apex = 0): "
        "the ventricles, below the AV groove where the LCX and RCA trunks run (~0.62).",
    )
    surface_offset: float = Field(
        0.0015,
        ge=0,
        le=0.02,
        description="Vessels grow this far outside the surface (m): on the epicardium.",
    )
    step: PositiveFloat = Field(0.002, le=0.02, description="Growth step D (m).")
    influence_radius: PositiveFloat = Field(0.012, description="d_i (m).")
    kill_distance: PositiveFloat = Field(0.004, description="d_k < d_i (m).")
    max_iterations: int = Field(250, ge=1, le=5000, description="Colonization steps at most.")
    sprout_spacing: PositiveFloat = Field(
        0.006, le=0.05, description="Side branches may sprout from the trunks every this far (m)."
    )
    min_twig_length: float = Field(
        0.005, ge=0, le=0.05, description="Terminal twigs shorter than this are pruned (m)."
    )
    lm_length: PositiveFloat = Field(
        0.010, le=0.04, description="Left main length (m) before it splits into LAD and LCX."
    )
    lad_radius: PositiveFloat = Field(
        0.00185, le=0.01, description="Proximal LAD radius (m): 3.7 mm diameter (Dodge 1992)."
    )
    lcx_radius: PositiveFloat = Field(
        0.0017, le=0.01, description="Proximal LCX radius (m): 3.4 mm (Dodge 1992, right-dominant)."
    )
    rca_radius: PositiveFloat = Field(
        0.00195,
        le=0.01,
        description="Proximal RCA radius (m): 3.9 mm (Dodge 1992, right-dominant).",
    )
    murray_exponent: float = Field(3.0, ge=1, le=4, description="3 for arteries (Murray 1926).")
    segments: int = Field(10, ge=3, le=48, description="Points around each vessel tube.")
    smooth_iterations: int = Field(
        1, ge=0, le=4, description="Chaikin smoothing passes per branch."
    )
    junction_spheres: bool = Field(True, description="A sphere at every fork (round joints).")
    keep_graph: bool = Field(False, description="Also keep the tree's graph as an edge mesh.")
    name: ObjectName = "CoronaryTree"

    @model_validator(mode="after")
    def _check(self) -> CoronaryArgs:
        if self.kill_distance >= self.influence_radius:
            raise FieldError(
                "kill_distance",
                f"must be < influence_radius ({self.influence_radius:g}), got "
                f"{self.kill_distance:g}",
            )
        return self


class ArteryReport(BaseModel):
    name: str
    ostium: list[float] = Field(description="where it starts (m)")
    proximal_radius_m: float
    reference: str
    trunk_nodes: int
    nodes: int
    branches: int
    length_m: float
    leaves: int


class CoronaryReport(BaseModel):
    heart: str = Field(description="which surface the tree grew on")
    stand_in: bool
    heart_frame: dict[str, Any]
    arteries: list[ArteryReport]
    lm_radius_m: float = Field(
        description="left main radius from Murray: (r_LAD^n + r_LCX^n)^(1/n)"
    )
    lm_reference_radius_m: float = Field(description="Dodge 1992: LM 4.5 mm diameter")
    colonization: dict[str, Any]
    sweep: SweepReport
    graph_object: str | None
    sources: list[str]
    surface_distance_mm: dict[str, float] = Field(
        description="tree nodes' distance to the heart surface (mm): min, median, max"
    )


class CoronaryResult(ObjectResult):
    coronary: CoronaryReport


@tool(
    "build_coronary_tree",
    CoronaryArgs,
    CoronaryResult,
    title="Build coronary tree (graph + sweep)",
    timeout=300,
)
def build_coronary_tree(env: ToolEnv, args: CoronaryArgs) -> Output:
    """A coronary arterial tree on a heart in one call (catalogue Sez. 13, hybrid workflow).

    1. Attractors on the heart's outer surface (below attractor_max_height), pushed
       surface_offset outward; 2. trunks walked along the surface from the ostia at the
    aortic root: left main -> LAD (anterior interventricular groove to the apex) and LCX
    (left AV groove), RCA (right AV groove, then posterior descending); 3. space colonization
    (Runions 2007) grows side branches from the trunks toward the attractors, projected onto
    the epicardium; 4. Murray radii (n=3) from the proximal radii of Dodge et al. 1992; the
    left main radius follows from LAD and LCX by Murray's law; 5. every branch swept and all
    unioned into ONE watertight mesh (MANIFOLD boolean, checked). Without `heart`, an
    ellipsoid stand-in is added and the result says so.
    """
    env.progress(0, 2, "growing")
    res, _ = env.call("build_coronary_tree", args.model_dump())
    out = CoronaryResult.model_validate(res)
    env.progress(2, 2, "done")
    c = out.coronary
    arts = ", ".join(
        f"{a.name} {a.proximal_radius_m * 2e3:.1f} mm ({a.branches} branches)" for a in c.arteries
    )
    return Output(
        out,
        f"{summarize(out)}; on {c.heart}; {arts}; LM {c.lm_radius_m * 2e3:.2f} mm by Murray "
        f"(Dodge: 4.5 mm); {_sweep_line(c.sweep)}",
    )


# ----------------------------------------------------------------------------- demo


def demo_calls() -> list[tuple[str, dict[str, Any]]]:
    """The demo's graph scene as MCP tool calls, in order: a coronary tree on the heart
    (build_heart's when that tool is registered, else the ellipsoid stand-in that
    build_coronary_tree adds), a Voronoi foam beside it (Poisson seeds in a box, closed cells
    with a gap), then a preview of both."""
    calls: list[tuple[str, dict[str, Any]]] = [("clear_scene", {})]
    tree: dict[str, Any] = {"name": "CoronaryTree", "attractor_count": 1200}
    heart = "HeartStandIn"
    if "build_heart" in TOOLS:
        calls.append(("build_heart", {"name": "Heart", "subdivision_levels": 2}))
        tree["heart"] = heart = "Heart"
    calls += [
        ("build_coronary_tree", tree),
        (
            "scatter_points",
            {
                "mode": "box",
                "center": [0.2, 0.0, 0.065],
                "size": [0.11, 0.11, 0.11],
                "count": 120,
                "min_spacing": 0.012,
                "seed": 7,
                "name": "FoamSeeds",
            },
        ),
        (
            "connect_points",
            {
                "points_object": "FoamSeeds",
                "mode": "voronoi",
                "gap": 0.003,
                "clip_min": [0.14, -0.06, 0.005],
                "clip_max": [0.26, 0.06, 0.125],
                "name": "VoronoiFoam",
            },
        ),
        (
            "render_preview",
            {
                "objects": [heart, "CoronaryTree", "VoronoiFoam"],
                "view": "three_quarter",
                "size": 512,
            },
        ),
    ]
    return calls
