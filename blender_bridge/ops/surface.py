"""Surface operations: subdivide (Catmull-Clark), shade_smooth, differential_growth.

Changing an object in place is atomic the same way everywhere in this module and in
ops/cavity.py: the new geometry is computed into a *new* mesh datablock (a temporary object
sharing the target's mesh gets the modifier, the evaluated result is baked with
``bpy.data.meshes.new_from_object``: no operator, no active object needed, FACTS.md), it is
measured and checked, and only then swapped into the target (:func:`swap_mesh`). A failure at
any step leaves the target's mesh untouched, and the transaction's rollback removes the new
datablocks.

An object changed in place records the change: ``bp_recipe`` becomes the latest call (so
edit_object refuses to re-run a builder and silently drop the change) and ``bp_history``
keeps every call, the original builder's first (see :func:`record_change`).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from typing import Any

import bpy
import numpy as np
from scipy.spatial import Delaunay

from recipes.errors import InvalidInput, LimitExceeded
from recipes.frames import rotation_minimizing_frames
from recipes.growth import grow_curve, grow_surface
from recipes.measure import mesh_stats
from recipes.mesh import MeshArrays
from recipes.meshops import edge_topology, triangulate
from recipes.sweep import sweep

from .. import protocol
from ..contracts.surface import (
    GROWTH_VERTICES,
    DifferentialGrowthArgs,
    ShadeSmoothArgs,
    SubdivideArgs,
)
from ..dispatch import OpError, Request, operation
from ..meshes import (
    create_object,
    get_recipe,
    mesh_arrays,
    read_curve_points,
    read_mesh,
    set_recipe,
    write_mesh,
)
from ..scene import new_name, object_named, object_report

HISTORY_KEY = "bp_history"


# ----------------------------------------------------------------------------- shared helpers


def mesh_target(name: Any, field: str = "target", need_faces: bool = True) -> bpy.types.Object:
    """The named mesh object, without modifiers (their result would sit on top of an in-place
    change: apply or remove them first), with faces unless need_faces is False."""
    obj = object_named(name, field)
    if obj.type != "MESH":
        raise OpError(protocol.INVALID_INPUT, f"{obj.name!r} is a {obj.type}, not a mesh", field)
    if len(obj.modifiers):
        mods = ", ".join(m.name for m in obj.modifiers)
        raise OpError(
            protocol.INVALID_INPUT,
            f"{obj.name!r} has modifiers ({mods}); apply or remove them first (this tool changes "
            "the mesh itself; use subdivide instead of a Subdivision modifier)",
            field,
        )
    if need_faces and not len(obj.data.polygons):
        raise OpError(protocol.INVALID_INPUT, f"{obj.name!r} has no faces", field)
    return obj


def world_arrays(me: bpy.types.Mesh, matrix: Any) -> MeshArrays:
    """A mesh datablock's arrays in world space under matrix (4x4)."""
    arrays = mesh_arrays(me)
    m = np.array(matrix, dtype=np.float64)
    if len(arrays.vertices) and not np.allclose(m, np.eye(4)):
        v = arrays.vertices.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
        arrays.vertices = v.astype(np.float32)
    return arrays


def evaluated_copy(
    me: bpy.types.Mesh, matrix: Any, setup: Callable[[bpy.types.Object], None]
) -> bpy.types.Mesh:
    """A new mesh: me evaluated with the modifiers setup() adds to a temporary object that
    shares me (with the given world matrix). me itself is not changed."""
    tmp = bpy.data.objects.new("_bp_eval", me)
    try:
        tmp.matrix_world = matrix
        bpy.context.scene.collection.objects.link(tmp)
        setup(tmp)
        dg = bpy.context.evaluated_depsgraph_get()
        dg.update()
        return bpy.data.meshes.new_from_object(tmp.evaluated_get(dg))
    finally:
        bpy.data.objects.remove(tmp, do_unlink=True)


def swap_mesh(obj: bpy.types.Object, new_me: bpy.types.Mesh) -> None:
    """Put new_me into obj; the old mesh goes when nothing else uses it (its name passes on)."""
    old = obj.data
    obj.data = new_me
    if old.users == 0:
        name = old.name
        bpy.data.meshes.remove(old)
        new_me.name = name


def record_change(obj: bpy.types.Object, req: Request) -> None:
    """bp_recipe := this call; bp_history := every call that made and changed the object."""
    raw = obj.get(HISTORY_KEY)
    try:
        history = json.loads(raw) if raw else []
    except (TypeError, ValueError):
        history = []
    if not history:
        first = get_recipe(obj)
        if first is not None:
            history.append(first)
    history.append(req.recipe())
    obj[HISTORY_KEY] = json.dumps(history, separators=(",", ":"))
    set_recipe(obj, req.recipe())


def predict_subdivision(mesh: MeshArrays, levels: int) -> dict[str, int]:
    """Exact element counts after `levels` Catmull-Clark steps (Blender's Subdivision Surface).

    Level 1: V + E + F vertices, every n-gon becomes n quads (F1 = corners), E1 = 2E + corners;
    then quads only: V' = V + E + F, E' = 2E + 4F, F' = 4F. Loose edges are split too.
    """
    st = mesh_stats(mesh)
    v, e, f, c = st["vertices"], st["edges"], mesh.n_faces, len(mesh.corner_verts)
    for k in range(levels):
        if k == 0:
            v, e, f = v + e + f, 2 * e + c, c
        else:
            v, e, f = v + e + f, 2 * e + 4 * f, 4 * f
    return {"vertices": v, "edges": e, "faces": f}


def subdivided_mesh(me: bpy.types.Mesh, matrix: Any, levels: int) -> bpy.types.Mesh:
    """A new mesh: me after `levels` Catmull-Clark steps.

    The vertices are the Catmull-Clark points of that level (use_limit_surface off), not
    pushed on to the limit surface: the textbook scheme, and measured (bpy 5.2.3, a 1,100-vertex
    shell to 18,000 vertices) 0.06 s against 2.0 s with the limit surface, whose evaluator
    setup costs ~2 s whatever the level. Same counts and topology either way.
    """

    def setup(tmp: bpy.types.Object) -> None:
        mod = tmp.modifiers.new("bp_subsurf", "SUBSURF")
        mod.subdivision_type = "CATMULL_CLARK"
        mod.levels = levels
        mod.render_levels = levels
        mod.use_limit_surface = False

    return evaluated_copy(me, matrix, setup)


def subdivision_cap(
    mesh: MeshArrays, levels: int, cap: int, field: str = "levels"
) -> dict[str, int]:
    """The predicted counts; refuses (before anything is computed) when over the vertex cap."""
    pred = predict_subdivision(mesh, levels)
    if pred["vertices"] > cap:
        raise LimitExceeded(
            field,
            f"{levels} level(s) would make {pred['vertices']:,} vertices, over the cap of "
            f"{cap:,} (lower levels or raise max_vertices)",
        )
    return pred


# ----------------------------------------------------------------------------- subdivide


@operation("subdivide", mutating=True, args=SubdivideArgs)
def subdivide(req: Request) -> dict[str, Any]:
    """Catmull-Clark subdivision applied to the target's mesh (atomic swap, see module doc)."""
    a: SubdivideArgs = req.params
    obj = mesh_target(a.target)
    levels = a.levels
    cap = req.vertex_cap
    before = mesh_stats(read_mesh(obj))
    pred = subdivision_cap(mesh_arrays(obj.data), levels, cap)
    t0 = time.perf_counter()
    new_me = subdivided_mesh(obj.data, obj.matrix_world, levels)
    elapsed = time.perf_counter() - t0
    if len(new_me.vertices) > cap:  # the prediction is exact; this only guards a surprise
        raise LimitExceeded("levels", f"made {len(new_me.vertices):,} vertices, over {cap:,}")
    swap_mesh(obj, new_me)
    record_change(obj, req)
    out = object_report(obj)
    out.update(
        levels=levels,
        predicted_vertices=pred["vertices"],
        before=before,
        subdivide_ms=round(elapsed * 1e3, 3),
    )
    return out


# ----------------------------------------------------------------------------- shade_smooth


@operation("shade_smooth", mutating=True, args=ShadeSmoothArgs)
def shade_smooth(req: Request) -> dict[str, Any]:
    """Smooth or flat shading, set on the mesh data (Mesh.shade_smooth / shade_flat: the
    catalogue's rule 4, the operator leaves sharp_face on bmesh-made meshes)."""
    a: ShadeSmoothArgs = req.params
    obj = object_named(a.target, "target")
    if obj.type != "MESH":
        raise OpError(protocol.INVALID_INPUT, f"{obj.name!r} is a {obj.type}, not a mesh", "target")
    smooth, angle = a.smooth, a.sharp_angle_deg
    me = obj.data
    if smooth:
        me.shade_smooth()
        if angle is not None:
            me.set_sharp_from_angle(angle=math.radians(angle))
    else:
        me.shade_flat()
    record_change(obj, req)
    flags = np.zeros(len(me.polygons), bool)
    if len(flags):
        me.polygons.foreach_get("use_smooth", flags)
    out = object_report(obj)
    out.update(smooth=smooth, smooth_faces=int(flags.sum()), sharp_angle_deg=angle)
    return out


# ----------------------------------------------------------------------------- growth


def disc_preset(radius: float, rings: int, seed: int) -> MeshArrays:
    """A triangulated disc in the XY plane (normal +Z): centre + rings of 6i points, jittered
    (a regular mesh gives zero growth force, FACTS.md), Delaunay-triangulated."""
    rng = np.random.default_rng(seed)
    pts = [np.zeros((1, 2))]
    h = radius / rings
    for i in range(1, rings + 1):
        m = 6 * i
        t = 2 * np.pi * (np.arange(m) + rng.uniform(-0.15, 0.15, m) * (i < rings)) / m
        r = h * i + (rng.uniform(-0.12, 0.12, m) * h if i < rings else 0.0)
        pts.append(np.c_[r * np.cos(t), r * np.sin(t)])
    P = np.concatenate(pts)
    tri = Delaunay(P).simplices.astype(np.int64)
    a, b, c = P[tri[:, 0]], P[tri[:, 1]], P[tri[:, 2]]
    cw = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0] < 0
    tri[cw] = tri[cw][:, [0, 2, 1]]
    return MeshArrays.from_faces(np.c_[P, np.zeros(len(P))], tri)


def circle_preset(radius: float, points: int, seed: int) -> np.ndarray:
    """A closed jittered circle (m, 3) in the XY plane."""
    rng = np.random.default_rng(seed)
    t = 2 * np.pi * (np.arange(points) + rng.uniform(-0.2, 0.2, points)) / points
    r = radius * (1.0 + rng.uniform(-0.02, 0.02, points))
    return np.c_[r * np.cos(t), r * np.sin(t), np.zeros(points)]


def curve_loop(mesh: MeshArrays, field: str) -> np.ndarray:
    """The one closed loop of a mesh: its wire edges, or else its faces' boundary; (m, 3) in
    order. Refuses anything that is not exactly one simple closed loop."""
    E = mesh.edges.astype(np.int64)
    if mesh.n_faces:
        F, _ = triangulate(mesh)
        Ef, _, count = edge_topology(F, mesh.n_vertices)
        E = Ef[count == 1]
        if not len(E):
            raise InvalidInput(field, "the surface is closed: no boundary loop to grow as a curve")
    if len(E) < 3:
        raise InvalidInput(field, "needs a closed loop of at least 3 edges")
    used = np.unique(E)
    deg = np.bincount(E.ravel(), minlength=mesh.n_vertices)[used]
    if (deg != 2).any():
        raise InvalidInput(field, "is not one simple closed loop (a vertex joins != 2 edges)")
    nbr: dict[int, list[int]] = {}
    for u, v in E.tolist():
        nbr.setdefault(u, []).append(v)
        nbr.setdefault(v, []).append(u)
    start = int(E[0, 0])
    order, prev, cur = [start], -1, start
    while True:
        a, b = nbr[cur]
        nxt = a if a != prev else b
        if nxt == start:
            break
        order.append(nxt)
        prev, cur = cur, nxt
    if len(order) != len(used):
        raise InvalidInput(field, f"holds {len(used)} loop vertices in several loops; needs one")
    return mesh.vertices[np.array(order)].astype(np.float64)


def group_weights(obj: bpy.types.Object, group: str, field: str) -> np.ndarray:
    """Per-vertex weights from a vertex group (vertices not in it: 0, i.e. frozen)."""
    vg = obj.vertex_groups.get(group)
    if vg is None:
        names = [g.name for g in obj.vertex_groups]
        raise InvalidInput(field, f"{obj.name!r} has no vertex group {group!r}; it has {names}")
    idx = vg.index
    w = np.zeros(len(obj.data.vertices))
    for v in obj.data.vertices:
        for g in v.groups:
            if g.group == idx:
                w[v.index] = g.weight
    return np.clip(w, 0.0, 1.0)


@operation("differential_growth", mutating=True, args=DifferentialGrowthArgs)
def differential_growth(req: Request) -> dict[str, Any]:
    """Grow a surface (triangles) or a closed curve with recipes.growth; writes a NEW object
    (world space) unless replace_target, which swaps the grown mesh into the target."""
    a: DifferentialGrowthArgs = req.params
    mode, target, replace, tube = a.mode, a.target, a.replace_target, a.tube_radius
    cap = req.vertex_cap
    vcap = a.max_vertices or min(cap, GROWTH_VERTICES)  # vertex_cap refused one over the host's
    obj = None
    weights = None
    curve_pts = None
    if target is not None and getattr(bpy.context.scene.objects.get(target), "type", "") == "CURVE":
        # A closed curve object (e.g. a path another tool made) grows as a curve.
        cu = bpy.context.scene.objects[target]
        if mode != "curve":
            raise InvalidInput("mode", f"{cu.name!r} is a curve: grow it with mode='curve'")
        if replace:
            raise InvalidInput("replace_target", "a curve object is not replaced by a mesh")
        if len(cu.data.splines) != 1 or not cu.data.splines[0].use_cyclic_u:
            raise InvalidInput("target", f"{cu.name!r} needs exactly one closed (cyclic) spline")
        curve_pts = read_curve_points(cu)
    elif target is not None:
        obj = mesh_target(target, need_faces=mode == "surface")
        arrays = read_mesh(obj, evaluated=False)
        if a.weights_group is not None:
            weights = group_weights(obj, a.weights_group, "weights_group")
    kw = {
        "iterations": a.iterations,
        "growth_rate": a.growth_rate,
        "rest_length": a.rest_length,
        "split_length": a.split_length,
        "repulsion_radius": a.repulsion_radius,
        "attraction": a.attraction,
        "repulsion": a.repulsion,
        "noise": a.noise,
        "noise_scale": a.noise_scale,
        "max_vertices": vcap,
        "seed": a.seed,
    }
    t0 = time.perf_counter()
    deadline = t0 + a.max_seconds
    timed_out = [False]

    def progress(it: int, total: int, n: int) -> bool:
        # Live progress to the client, and its cancel (raises: the call changes nothing).
        req.progress(it, total, f"iteration {it}/{total}: {n:,} vertices")
        if time.perf_counter() > deadline:
            timed_out[0] = True
            return False
        return True

    name = new_name(a.name, "Growth")
    smooth = a.smooth
    if mode == "surface":
        if obj is None:
            arrays = disc_preset(a.preset_radius, a.preset_resolution, a.seed)
        kw["smoothing"] = a.smoothing
        kw["boundary_stiffness"] = a.boundary_stiffness
        if weights is not None:
            kw["weights"] = weights
        grown = grow_surface(arrays, progress=progress, **kw)
        stats = grown.stats
        out_mesh = grown.mesh
        X = out_mesh.vertices
    else:
        if curve_pts is not None:
            pts = curve_pts
        elif obj is not None:
            pts = curve_loop(arrays, "target")
        else:
            pts = circle_preset(a.preset_radius, a.preset_resolution, a.seed)
        grown_c = grow_curve(pts, progress=progress, **kw)
        stats = grown_c.stats
        X = grown_c.points
        n = len(X)
        if tube is not None:
            frames = rotation_minimizing_frames(X, closed=True)
            out_mesh = sweep(frames, segments=8, radius=tube, closed=True, caps=False,
                             max_vertices=cap)  # fmt: skip
        else:
            loop = np.stack([np.arange(n), np.roll(np.arange(n), -1)], axis=1)
            out_mesh = MeshArrays(vertices=X, edges=loop)
    elapsed = time.perf_counter() - t0
    if not np.isfinite(np.asarray(X, dtype=np.float64)).all():
        raise OpError(protocol.INTERNAL, "growth produced non-finite positions (NaN/inf)")
    if stats.get("stop_reason") == "cancelled" and timed_out[0]:
        stats["stop_reason"] = "max_seconds"
    recipe = req.recipe()
    if replace and obj is not None:
        me = bpy.data.meshes.new(obj.data.name)
        # The grown arrays are in world space: back into the object's local space.
        inv = np.linalg.inv(np.array(obj.matrix_world, dtype=np.float64))
        local = out_mesh.vertices.astype(np.float64) @ inv[:3, :3].T + inv[:3, 3]
        out_mesh.vertices = local.astype(np.float32)
        write_mesh(me, out_mesh)
        for m in obj.data.materials:
            me.materials.append(m)
        if smooth and out_mesh.n_faces:
            me.shade_smooth()
        swap_mesh(obj, me)
        record_change(obj, req)
        result_obj = obj
    else:
        result_obj = create_object(name, out_mesh, recipe=recipe, smooth=smooth)
    out = object_report(result_obj)
    growth = {
        k: v for k, v in stats.items() if isinstance(v, (int, float, str, bool)) and k[0] != "_"
    }
    growth["finite"] = True
    growth["seconds"] = round(elapsed, 4)
    growth["max_seconds"] = a.max_seconds
    growth["mode"] = mode
    out["growth"] = growth
    return out
