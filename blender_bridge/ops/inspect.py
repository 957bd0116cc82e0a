"""inspect_object: exact checks of one mesh (and its clearance to another), read-only.

The evaluated mesh is read in world space (blender_bridge.meshes.read_mesh) and measured by
the core (recipes.intersections, recipes.thickness, recipes.distance, recipes.mesh_quality).
The overlap volume of two closed meshes is a Boolean INTERSECT evaluated on temporary copies
of both world-space meshes, which are removed before the reply: the scene is left as it was.
"""

from __future__ import annotations

from typing import Any

import bpy
import numpy as np

from recipes.distance import clearance
from recipes.errors import LimitExceeded
from recipes.intersections import self_intersections
from recipes.measure import mesh_stats
from recipes.mesh import MeshArrays, fan_triangles
from recipes.mesh_quality import quality
from recipes.thickness import min_thickness

from ..contracts.inspect import MAX_INSPECT_VERTICES, InspectArgs, InspectResult
from ..dispatch import Request, operation
from ..meshes import mesh_arrays, read_mesh, write_mesh
from ..scene import mesh_of


def _checked_mesh(name: str, field: str) -> tuple[bpy.types.Object, MeshArrays]:
    """The named mesh's evaluated world-space arrays, its size checked before they are read."""
    obj = mesh_of(name, field, need_faces=True)
    n = len(obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data.vertices)
    if n > MAX_INSPECT_VERTICES:
        raise LimitExceeded(
            field, f"{obj.name!r} has {n:,} vertices, over the {MAX_INSPECT_VERTICES:,} inspected"
        )
    return obj, read_mesh(obj)


def _point(p: Any) -> list[float]:
    return [float(x) for x in p]


def overlap_volume(a: MeshArrays, b: MeshArrays) -> tuple[float | None, str]:
    """Volume (m^3) of a INTERSECT b by Blender's Boolean on temporary world-space copies
    (MANIFOLD, then EXACT when that gives no closed result), and how it was found."""
    made: list[Any] = []
    try:
        objs = []
        for tag, arrays in (("a", a), ("b", b)):
            me = bpy.data.meshes.new(f"_bp_inspect_{tag}")
            made.append(me)
            write_mesh(me, arrays)
            ob = bpy.data.objects.new(f"_bp_inspect_{tag}", me)
            made.insert(0, ob)
            bpy.context.scene.collection.objects.link(ob)
            objs.append(ob)
        objs[1].hide_viewport = True
        mod = objs[0].modifiers.new("bp_intersect", "BOOLEAN")
        mod.operation = "INTERSECT"
        mod.operand_type = "OBJECT"
        mod.object = objs[1]
        for solver in ("MANIFOLD", "EXACT"):
            mod.solver = solver
            dg = bpy.context.evaluated_depsgraph_get()
            dg.update()
            ev = objs[0].evaluated_get(dg)
            try:
                res = mesh_arrays(ev.to_mesh())
            finally:
                ev.to_mesh_clear()
            stats = mesh_stats(res)
            if stats["watertight"] and stats["volume"] is not None:
                return abs(float(stats["volume"])), f"boolean INTERSECT ({solver})"
        return None, "boolean INTERSECT gave no closed result"
    finally:
        for d in made:
            try:
                if isinstance(d, bpy.types.Object):
                    bpy.data.objects.remove(d, do_unlink=True)
                else:
                    bpy.data.meshes.remove(d)
            except ReferenceError:
                pass


@operation("inspect_object", args=InspectArgs)
def inspect_object(req: Request) -> dict[str, Any]:
    """Run the asked checks on the evaluated world-space mesh (see recipes for each method)."""
    a: InspectArgs = req.params
    obj, mesh = _checked_mesh(a.name, "name")
    other = None
    if a.other is not None:
        other = _checked_mesh(a.other, "other")
    tris, _ = fan_triangles(mesh)
    stats = mesh_stats(mesh)
    closed = bool(stats["watertight"])
    out: dict[str, Any] = {
        "name": obj.name, "vertices": len(mesh.vertices), "triangles": len(tris), "closed": closed,
    }  # fmt: skip
    problems: list[str] = []
    notes: list[str] = []
    v = mesh.vertices.astype(np.float64)
    if a.wanted("quality"):
        q = quality(mesh, a.tolerance)
        out.update({k: q[k] for k in ("edge_min", "edge_max", "edge_mean")})
        out["coincident_vertices"] = q["coincident_vertices"]
        out["zero_area_faces"] = q["zero_area_faces"]
        if q["coincident_vertices"]:
            problems.append(f"{q['coincident_vertices']} coincident vertices")
        if q["zero_area_faces"]:
            problems.append(f"{q['zero_area_faces']} zero-area faces")
    if a.wanted("intersections"):
        si = self_intersections(v, tris, max_pairs=a.max_pairs)
        out["self_intersections"] = si["count"]
        out["intersection_points"] = si["points"]
        if si["count"]:
            problems.append(f"{si['count']} self-intersecting triangle pairs")
    if a.wanted("thickness"):
        if not closed:
            notes.append("thickness: not a closed mesh")
        else:
            th = min_thickness(v, tris, max_pairs=a.max_pairs)
            if th is None:
                notes.append("thickness: no face has another across it")
            else:
                out["thickness"] = th["thickness"]
                out["thickness_points"] = [_point(p) for p in th["points"]]
    if other is not None and a.wanted("clearance"):
        oobj, omesh = other
        out["other"] = oobj.name
        otris, _ = fan_triangles(omesh)
        oclosed = bool(mesh_stats(omesh)["watertight"])
        cl = clearance(
            v, tris, omesh.vertices.astype(np.float64), otris, closed_a=closed,
            closed_b=oclosed, max_pairs=a.max_pairs,
        )  # fmt: skip
        out["clearance"] = cl["distance"]
        out["clearance_points"] = [_point(p) for p in cl["points"]]
        out["overlapping"] = cl["overlapping"]
        if cl["inside"] is None:
            notes.append("overlap: neither mesh is closed; only surface contact was tested")
        if cl["overlapping"]:
            where = "surfaces meet" if cl["surfaces_meet"] else "one is inside the other"
            problems.append(f"overlaps {oobj.name} ({where})")
            if closed and oclosed:
                vol, how = overlap_volume(mesh, omesh)
                out["overlap_volume"] = vol
                notes.append(f"overlap_volume: {how}")
    out["problems"] = problems
    out["notes"] = notes
    return InspectResult.model_validate(out).model_dump()
