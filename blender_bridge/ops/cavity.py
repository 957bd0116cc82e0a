"""Cavities: add_cavity (boolean DIFFERENCE, checked), assign_cavity_material, cutaway_preview.

How a cavity is carved, checked and reported is blender_bridge.booleans.carve's (its module
notes: the solver and its EXACT fallback, the bp_cavity face attribute, the material carried
by TRANSFER, the verdict and the cavity's topology). The target is swapped only at the very
end (in_place.swap_mesh), so any failure leaves it untouched.
"""

from __future__ import annotations

from typing import Any

import bpy
import numpy as np

from recipes import checks
from recipes.cavity import cavity_faces_by_height, cavity_faces_by_normal
from recipes.cutaway import AXES, half_space_box
from recipes.ellipsoid import ellipsoid, rotation_matrix
from recipes.errors import InvalidInput, ToolError
from recipes.measure import mesh_stats
from recipes.subdivision import subdivision_cap

from .. import protocol
from ..booleans import carve, cavity_ids, difference_setup, ellipsoid_cutter
from ..contracts.cavity import (
    CUT_VIEWS,
    AddCavityArgs,
    AddEllipsoidArgs,
    AssignCavityMaterialArgs,
    CutawayArgs,
    rgba,
)
from ..dispatch import REGISTRY, Request, operation, prepare
from ..in_place import evaluated_copy, mesh_target, record_change, subdivided_mesh, swap_mesh
from ..materials import CAVITY_COLOR, color_of, ensure_material, material_names, slot_of
from ..meshes import create_object, material_indices, mesh_arrays, read_mesh, world_arrays
from ..scene import new_name, object_named, object_report, objects_named, remove_object_and_mesh

# materials.CAVITY_COLOR is recipes.heart.MATERIALS' endocardium colour, whose dict types its
# values as object: narrowed once here to the RGBA tuple it is.
assert isinstance(CAVITY_COLOR, tuple)
WALL_COLOR: tuple[float, ...] = CAVITY_COLOR


# ----------------------------------------------------------------------------- add_ellipsoid


@operation("add_ellipsoid", mutating=True, args=AddEllipsoidArgs)
def add_ellipsoid(req: Request) -> dict[str, Any]:
    """A closed, outward-oriented ellipsoid object (recipes.ellipsoid, world space): a custom
    cutter for add_cavity, or a part of its own."""
    a: AddEllipsoidArgs = req.params
    checks.vertex_cap(10 * 4**a.subdivisions + 2, req.vertex_cap, "subdivisions")
    rot = rotation_matrix(a.rotation_deg, "rotation_deg")
    mats = [ensure_material(a.material, rgba(a.color))[0]] if a.material is not None else None
    obj = create_object(
        new_name(a.name, "Ellipsoid"),
        ellipsoid(a.center, a.semi_axes, rot, a.subdivisions),
        recipe=req.recipe(),
        smooth=a.smooth,
        materials=mats,
    )
    return object_report(obj)


# ----------------------------------------------------------------------------- add_cavity


@operation("add_cavity", mutating=True, args=AddCavityArgs)
def add_cavity(req: Request) -> dict[str, Any]:
    """Carve an ellipsoid (or a closed cutter object) out of the target; see module doc."""
    a: AddCavityArgs = req.params
    obj = mesh_target(a.target)
    sub = a.subdivide_first
    cap = req.vertex_cap
    if a.cutter is not None:
        cutter = object_named(a.cutter, "cutter")
        if cutter.type != "MESH":
            raise InvalidInput("cutter", f"{cutter.name!r} is a {cutter.type}, not a mesh")
        field = "cutter"
        n_cut = len(cutter.data.vertices)
    else:
        rot = rotation_matrix(a.rotation_deg, "rotation_deg")
        field = "center"
        n_cut = 10 * 4**a.cutter_subdivisions + 2
    base_arrays = mesh_arrays(obj.data)
    n_base = base_arrays.n_vertices
    if sub:
        n_base = subdivision_cap(base_arrays, sub, cap, "subdivide_first")["vertices"]
    checks.vertex_cap(n_base + n_cut, cap)
    smooth_target = bool(len(obj.data.polygons)) and bool(obj.data.polygons[0].use_smooth)

    # Everything is checked: build.
    material = None
    if a.material is not None:
        material, _ = ensure_material(a.material, rgba(a.color), WALL_COLOR)
    made_cutter = None
    base = obj.data
    sub_me = None
    try:
        if sub:
            sub_me = subdivided_mesh(obj.data, obj.matrix_world, sub)
            base = sub_me
        if a.cutter is None:
            made_cutter = ellipsoid_cutter(a.center, a.semi_axes, rot, a.cutter_subdivisions)
            cutter = made_cutter
        new_me, rep, _ = carve(
            base,
            obj.matrix_world,
            cutter,
            a.solver,
            material,
            a.rel_tol,
            field,
            smooth_walls=smooth_target if a.cutter is None else None,
        )
    finally:
        remove_object_and_mesh(made_cutter)
    if a.require_enclosed and not rep["enclosed"]:
        raise ToolError(
            field,
            f"the cavity is not enclosed ({rep['verdict']}: {rep['message']}); nothing changed",
            protocol.INVALID_INPUT,
        )
    swap_mesh(obj, new_me)
    if sub_me is not None:
        bpy.data.meshes.remove(sub_me)
    if a.cutter is not None:
        rep["cutter_removed"] = cutter.name
        remove_object_and_mesh(cutter)
    record_change(obj, req)
    out = object_report(obj)
    out["cavity"] = rep
    out["subdivided_first"] = sub
    return out


# ----------------------------------------------------------------------------- materials


@operation("assign_cavity_material", mutating=True, args=AssignCavityMaterialArgs)
def assign_cavity_material(req: Request) -> dict[str, Any]:
    """Give cavity walls their own material slot: the faces add_cavity recorded (rule
    'cutter'), or the catalogue's heuristics: normal toward a centre, or below a height
    (recipes/cavity.py cavity_faces_by_normal / cavity_faces_by_height; the technique:
    server/catalogue/techniques/boolean-cavity.toml)."""
    a: AssignCavityMaterialArgs = req.params
    obj = mesh_target(a.target)
    rule = a.rule
    color = rgba(a.color)
    me = obj.data
    if rule == "cutter":
        ids = cavity_ids(me)
        if a.cavities is not None:
            wanted = a.cavities
            present = set(np.unique(ids).tolist())
            for i, c in enumerate(wanted):
                if c not in present:
                    raise InvalidInput(
                        f"cavities[{i}]",
                        f"{obj.name!r} has no cavity {c}; it has {sorted(present - {0})}",
                    )
            mask = np.isin(ids, wanted)
        else:
            mask = ids > 0
        if not mask.any():
            raise InvalidInput(
                "rule",
                f"{obj.name!r} has no faces recorded as cavity walls (carve with add_cavity "
                "first, or use rule='normal' or 'height')",
            )
    else:
        arrays = read_mesh(obj, evaluated=False)
        if rule == "normal":
            centre = a.center
            if centre is None:
                st = mesh_stats(arrays)
                lo, hi = st["bbox_min"], st["bbox_max"]
                centre = ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2)
            mask = cavity_faces_by_normal(arrays, centre, a.threshold)
        else:
            assert a.threshold_z is not None  # the contract requires it with rule='height'
            mask = cavity_faces_by_height(arrays, a.threshold_z)
        if not mask.any():
            raise InvalidInput(
                "threshold_z" if rule == "height" else "threshold",
                f"no face matches rule {rule!r}: nothing to assign",
            )
    # Checked: change (material slots and indices only; nothing below can fail).
    mat, created = ensure_material(a.material, color, WALL_COLOR)
    base_name = a.base_material
    if not len(me.materials):
        base = ensure_material(base_name)[0] if base_name is not None else None
        me.materials.append(base)
    elif base_name is not None and me.materials[0] is None:
        me.materials[0] = ensure_material(base_name)[0]
    slot = slot_of(me, mat)
    mi = material_indices(me)
    mi[mask] = slot
    me.polygons.foreach_set("material_index", mi)
    me.update()
    record_change(obj, req)
    out = object_report(obj)
    counts = np.bincount(mi, minlength=len(me.materials))
    out.update(
        rule=rule,
        material=mat.name,
        material_created=created,
        color=color_of(mat),
        slot=slot,
        assigned_faces=int(mask.sum()),
        faces_per_material={
            (n or f"slot {i} (empty)"): int(c)
            for i, (n, c) in enumerate(zip(material_names(me), counts))
        },
    )
    return out


# ----------------------------------------------------------------------------- cut-away


def _flat_section(me: bpy.types.Mesh) -> None:
    """Flat shading on the section faces (those the box made): a cut is a plane."""
    attr = me.attributes.get("bp_section")
    if attr is None or not len(me.polygons):
        return
    sec = np.zeros(len(me.polygons), np.int32)
    attr.data.foreach_get("value", sec)
    smooth = np.zeros(len(me.polygons), bool)
    me.polygons.foreach_get("use_smooth", smooth)
    smooth[sec == 1] = False
    me.polygons.foreach_set("use_smooth", smooth)
    me.update()


@operation("cutaway_preview", args=CutawayArgs)
def cutaway_preview(req: Request) -> dict[str, Any]:
    """Render objects cut by an axis plane (the half toward the camera removed, the section
    filled), so inner cavities show. Temporary objects only: the scene is not changed."""
    a: CutawayArgs = req.params
    names = a.objects
    if names is None:
        objs = [o for o in bpy.context.scene.objects if o.type == "MESH"]
        if not objs:
            raise ToolError("objects", "the scene has no mesh to cut", protocol.INVALID_INPUT)
    else:
        objs = objects_named(names, "objects")
        for i, o in enumerate(objs):
            if o.type != "MESH":
                raise InvalidInput(f"objects[{i}]", f"{o.name!r} is a {o.type}, not a mesh")
    axis_name = a.axis
    axis = AXES[axis_name]
    sign = CUT_VIEWS[axis_name][1]

    dg = bpy.context.evaluated_depsgraph_get()
    made: list[bpy.types.Object] = []
    box = None
    src_meshes: list[bpy.types.Mesh] = []
    try:
        arrays = [read_mesh(o) for o in objs]
        allv = np.concatenate([m.vertices for m in arrays]).astype(np.float64)
        lo, hi = allv.min(axis=0), allv.max(axis=0)
        centre = (lo + hi) / 2
        offset = centre[axis] if a.offset is None else a.offset
        if not lo[axis] < offset < hi[axis]:
            raise InvalidInput(
                "offset",
                f"the plane {axis_name} = {offset:g} misses the objects "
                f"({axis_name} spans {lo[axis]:g}..{hi[axis]:g} m)",
            )
        size = 2.0 * float(np.ptp(allv, axis=0).max()) + 1.0
        box = create_object("_bp_cut_box", half_space_box(axis, offset, sign, centre, size))
        box.data.attributes.new("bp_section", "INT", "FACE").data.foreach_set(
            "value", np.ones(6, np.int32)
        )
        cut_objs = []
        report = []
        for o, arr in zip(objs, arrays):
            st = mesh_stats(arr)
            olo, ohi = arr.vertices[:, axis].min(), arr.vertices[:, axis].max()
            src = bpy.data.meshes.new_from_object(o.evaluated_get(dg))
            src_meshes.append(src)
            if not olo < offset < ohi:  # not crossed by the plane: shown whole, or hidden
                if (sign > 0 and olo >= offset) or (sign < 0 and ohi <= offset):
                    continue  # entirely in the removed half
                cut_me = src.copy()
                src_meshes.append(cut_me)
            else:
                solver = "MANIFOLD" if st["watertight"] else "EXACT"
                cut_me = evaluated_copy(src, o.matrix_world,
                                        difference_setup(box, solver, not st["watertight"], "INDEX"))  # fmt: skip
                src_meshes.append(cut_me)
                got = world_arrays(cut_me, o.matrix_world).vertices[:, axis]
                tol = 1e-6 * size
                done = len(got) and (
                    got.min() >= offset - tol if sign < 0 else got.max() <= offset + tol
                )
                if not done and solver == "MANIFOLD":
                    cut_me = evaluated_copy(
                        src, o.matrix_world, difference_setup(box, "EXACT", True, "INDEX")
                    )
                    src_meshes.append(cut_me)
                    solver = "EXACT"
                _flat_section(cut_me)
                report.append({"name": o.name, "solver": solver, "faces": len(cut_me.polygons)})
            tmp = bpy.data.objects.new(f"_bp_cut_{o.name}"[:63], cut_me)
            tmp.matrix_world = o.matrix_world
            bpy.context.scene.collection.objects.link(tmp)
            made.append(tmp)
            cut_objs.append(tmp)
        box.hide_render = True
        sub = Request(
            op="render_views",
            args={
                "objects": [t.name for t in cut_objs],
                "views": a.views,
                "size": a.size,
                "engine": a.engine,
                "samples": a.samples,
            },
            attachments={},
            settings=req.settings,
            out_attachments=req.out_attachments,
            channel=req.channel,  # the render's progress and cancel are this call's
        )
        render = REGISTRY["render_views"]  # ops/render.py's, found through the table
        prepare(sub, render)  # its contract, where it has one
        res = render.func(sub)
    finally:
        for o in made:
            try:
                bpy.data.objects.remove(o, do_unlink=True)
            except ReferenceError:
                pass
        remove_object_and_mesh(box)
        for me in src_meshes:
            try:
                bpy.data.meshes.remove(me)
            except ReferenceError:
                pass
    res["objects"] = [o.name for o in objs]
    res["axis"] = axis_name
    res["offset"] = float(offset)
    res["removed_side"] = "+" if sign > 0 else "-"
    res["cut"] = report
    return res
