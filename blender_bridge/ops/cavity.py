"""Cavities: add_cavity (boolean DIFFERENCE, checked), assign_cavity_material, cutaway_preview.

How a cavity is carved (:func:`carve`), in this order:

1. the target's and the cutter's statistics (recipes.measure.mesh_stats, world space); the
   cutter must be a closed manifold (its own volume is what a full carve removes,
   recipes.cavity.expected_volume_change);
2. the solver: MANIFOLD by default, but FACTS.md measured that it returns FINISHED and leaves
   the mesh unchanged on non-manifold input, so when the target or the cutter is not a closed
   manifold EXACT is used instead (``fallback_reason`` says why); and when MANIFOLD still
   produced nothing, EXACT is tried once more. A carve that creates no face from the cutter is
   an error (nothing is ever reported carved that was not);
3. the boolean runs on a temporary object that shares the target's mesh and a temporary copy of
   the cutter, and the result is baked into a NEW mesh (new_from_object of the evaluated
   object); the target is swapped only at the very end, so any failure leaves it untouched;
4. every face the boolean makes from the cutter carries the integer face attribute
   ``bp_cavity`` = this cavity's id (1, 2, ...: all three solvers propagate face attributes,
   measured in 5.2.3), which is how the cavity walls are found later (assign_cavity_material's
   default rule). The cavity material rides on the cutter with ``material_mode='TRANSFER'``
   (EXACT and MANIFOLD carry it; FLOAT does not), then is checked on exactly those faces and set
   from the attribute where the solver did not carry it (``material_via``);
5. the verdict: recipes.cavity.classify_boolean (still watertight, volume dropped by about the
   cutter's own volume), plus the topology of the faces just made: they lie on closed
   components whose signed volume is negative (an enclosed cavity: inner shells face inward)
   or positive (the outer surface: the cavity broke through and is open to the outside,
   verdict "opened the shell"), and ``merged_with`` lists earlier cavities it joined.
"""

from __future__ import annotations

import time
from typing import Any

import bpy
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from recipes import checks
from recipes.cavity import (
    cavity_faces_by_height,
    cavity_faces_by_normal,
    classify_boolean,
    expected_volume_change,
)
from recipes.ellipsoid import ellipsoid, rotation_matrix
from recipes.errors import InvalidInput
from recipes.measure import mesh_stats
from recipes.mesh import MeshArrays
from recipes.meshops import triangulate

from .. import protocol
from ..contracts.cavity import (
    CUT_VIEWS,
    AddCavityArgs,
    AddEllipsoidArgs,
    AssignCavityMaterialArgs,
    CutawayArgs,
    rgba,
)
from ..dispatch import REGISTRY, OpError, Request, operation, prepare
from ..materials import CAVITY_COLOR, color_of, ensure_material, material_names, slot_of
from ..meshes import create_object, mesh_arrays, read_mesh
from ..scene import new_name, object_named, object_report, objects_named
from .surface import (
    evaluated_copy,
    mesh_target,
    record_change,
    subdivided_mesh,
    subdivision_cap,
    swap_mesh,
    world_arrays,
)

CAVITY_ATTR = "bp_cavity"


# ----------------------------------------------------------------------------- helpers


def cavity_ids(me: bpy.types.Mesh) -> np.ndarray:
    """The bp_cavity id of every face (0 where none; all zeros when the mesh has no record)."""
    out = np.zeros(len(me.polygons), np.int32)
    attr = me.attributes.get(CAVITY_ATTR)
    if attr is not None and attr.domain == "FACE" and attr.data_type == "INT" and len(out):
        attr.data.foreach_get("value", out)
    return out


def material_indices(me: bpy.types.Mesh) -> np.ndarray:
    out = np.zeros(len(me.polygons), np.int32)
    if len(out):
        me.polygons.foreach_get("material_index", out)
    return out


def face_components(mesh: MeshArrays) -> tuple[np.ndarray, int]:
    """Connected component (over shared vertices) of every face, and their number."""
    nv = mesh.n_vertices
    cv = mesh.corner_verts.astype(np.int64)
    face = np.repeat(np.arange(mesh.n_faces), mesh.face_sizes)
    first = cv[mesh.face_starts.astype(np.int64)]
    # Join each corner's vertex to its face's first vertex: faces sharing a vertex are joined.
    g = coo_matrix((np.ones(len(cv), np.int8), (cv, first[face])), shape=(nv, nv))
    _, labels = connected_components(g, directed=False)
    comp = labels[first]
    uniq, comp = np.unique(comp, return_inverse=True)
    return comp.ravel(), len(uniq)


def component_volumes(mesh: MeshArrays, comp: np.ndarray, n: int) -> np.ndarray:
    """Signed enclosed volume of each face component (divergence theorem on fan triangles)."""
    F, face_of = triangulate(mesh)
    V = mesh.vertices.astype(np.float64)
    p0, p1, p2 = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    tri_vol = np.einsum("ij,ij->i", p0, np.cross(p1, p2)) / 6.0
    return np.bincount(comp[face_of], weights=tri_vol, minlength=n)


def cavity_topology(mesh: MeshArrays, ids: np.ndarray, cid: int, watertight: bool) -> dict:
    """Where the faces of cavity cid ended up: enclosed (inner shells only), open to the
    outside (on a component of positive volume: the outer surface), merged with which ids."""
    mine = ids == cid
    if not watertight or not mine.any():
        return {"enclosed": False, "opens_outside": None, "merged_with": [], "wall_shells": 0}
    comp, n = face_components(mesh)
    vol = component_volumes(mesh, comp, n)
    hit = np.unique(comp[mine])
    opens = bool((vol[hit] > 0).any())
    others = np.isin(comp, hit) & (ids != cid) & (ids > 0)
    return {
        "enclosed": not opens,
        "opens_outside": opens,
        "merged_with": sorted(int(i) for i in np.unique(ids[others])),
        "wall_shells": len(hit),
    }


def _remove_object_and_mesh(obj: bpy.types.Object | None) -> None:
    if obj is None:
        return
    try:
        data = obj.data
        bpy.data.objects.remove(obj, do_unlink=True)
        if data is not None and data.users == 0:
            bpy.data.meshes.remove(data)
    except ReferenceError:
        pass


def _boolean_setup(cutter: bpy.types.Object, solver: str, hole_tolerant: bool, mode: str):
    def setup(tmp: bpy.types.Object) -> None:
        mod = tmp.modifiers.new("bp_boolean", "BOOLEAN")
        mod.operation = "DIFFERENCE"
        mod.operand_type = "OBJECT"
        mod.object = cutter
        mod.solver = solver
        mod.material_mode = mode
        if solver == "EXACT":
            mod.use_self = False
            mod.use_hole_tolerant = hole_tolerant

    return setup


# ----------------------------------------------------------------------------- the carve


def carve(
    base: bpy.types.Mesh,
    matrix: Any,
    cutter: bpy.types.Object,
    solver: str = "MANIFOLD",
    material: bpy.types.Material | None = None,
    rel_tol: float = 0.02,
    field: str = "cutter",
    smooth_walls: bool | None = None,
    before: dict[str, Any] | None = None,
) -> tuple[bpy.types.Mesh, dict[str, Any], dict[str, Any]]:
    """base (a mesh under world matrix) minus the closed cutter object, as a NEW mesh, the
    report (module docstring) and the new mesh's world-space mesh_stats. base and the cutter
    are not changed. before: base's world-space mesh_stats when the caller has them (a chain
    of carves passes the last result's). Raises InvalidInput for an open cutter and OpError
    when nothing was carved or nothing is left."""
    t0 = time.perf_counter()
    if before is None:
        before = mesh_stats(world_arrays(base, matrix))
    cut_arr = read_mesh(cutter)
    cut_stats = mesh_stats(cut_arr)
    if not cut_stats["watertight"]:
        raise InvalidInput(
            field,
            f"the cutter must be a closed manifold mesh; {cutter.name!r} has "
            f"{cut_stats['boundary_edges']} boundary and {cut_stats['non_manifold_edges']} "
            "non-manifold edges",
        )
    expected = expected_volume_change(cut_arr)
    if expected <= 0:
        raise InvalidInput(field, "the cutter encloses no volume")
    cid = int(cavity_ids(base).max(initial=0)) + 1

    dg = bpy.context.evaluated_depsgraph_get()
    cut_me = bpy.data.meshes.new_from_object(cutter.evaluated_get(dg))
    tmp_cut = None
    results: list[bpy.types.Mesh] = []
    try:
        old = cut_me.attributes.get(CAVITY_ATTR)
        if old is not None:
            cut_me.attributes.remove(old)
        nf = len(cut_me.polygons)
        cut_me.attributes.new(CAVITY_ATTR, "INT", "FACE").data.foreach_set(
            "value", np.full(nf, cid, np.int32)
        )
        if material is not None:
            cut_me.materials.clear()
            cut_me.materials.append(material)
            cut_me.polygons.foreach_set("material_index", np.zeros(nf, np.int32))
        if smooth_walls is not None:
            cut_me.polygons.foreach_set("use_smooth", np.full(nf, smooth_walls, bool))
        tmp_cut = bpy.data.objects.new("_bp_cutter_tmp", cut_me)
        tmp_cut.matrix_world = cutter.matrix_world
        bpy.context.scene.collection.objects.link(tmp_cut)

        used = solver
        fallback = None
        if solver == "MANIFOLD" and not before["watertight"]:
            used = "EXACT"
            fallback = (
                f"the target is not a closed manifold ({before['boundary_edges']} boundary, "
                f"{before['non_manifold_edges']} non-manifold edges), where MANIFOLD does "
                "nothing: used EXACT"
            )
        hole_tolerant = not before["watertight"]
        new_me = evaluated_copy(
            base, matrix, _boolean_setup(tmp_cut, used, hole_tolerant, "TRANSFER")
        )
        results.append(new_me)
        ids = cavity_ids(new_me)
        if not (ids == cid).any() and used == "MANIFOLD":
            fallback = "MANIFOLD left the mesh unchanged: retried with EXACT"
            used = "EXACT"
            new_me = evaluated_copy(
                base, matrix, _boolean_setup(tmp_cut, used, hole_tolerant, "TRANSFER")
            )
            results.append(new_me)
            ids = cavity_ids(new_me)
        if not (ids == cid).any():
            raise OpError(
                protocol.INVALID_INPUT,
                f"nothing was carved: the boolean ({used}) made no face from the cutter, which "
                "lies outside the target (or inside an earlier cavity)",
                field,
            )
        if not len(new_me.polygons) or not (ids != cid).any():
            raise OpError(
                protocol.INVALID_INPUT,
                "the cutter contains the whole target: nothing would be left",
                field,
            )
    finally:
        if tmp_cut is not None:
            bpy.data.objects.remove(tmp_cut, do_unlink=True)
        bpy.data.meshes.remove(cut_me)
        for me in results[:-1]:
            bpy.data.meshes.remove(me)

    after_arr = world_arrays(new_me, matrix)
    after = mesh_stats(after_arr)
    verdict = classify_boolean(before, after, expected, rel_tol)
    topo = cavity_topology(after_arr, ids, cid, after["watertight"])
    mine = ids == cid
    if verdict["verdict"] in ("carved", "partial") and topo["opens_outside"]:
        share = (verdict["volume_drop"] or 0.0) / expected
        verdict["verdict"] = "opened the shell"
        verdict["message"] = (
            f"the cavity breaks through the outer surface: it is open to the outside "
            f"(removed {share:.1%} of the cutter's volume; the rest lay outside the target)"
        )
    elif topo["merged_with"]:
        verdict["message"] += f"; joined earlier cavity {topo['merged_with']}"
    if verdict["verdict"] == "invalid input":
        verdict["message"] = (
            "carved, but the target was not a closed solid before, so the volume check is not "
            f"possible ({before['boundary_edges']} boundary edges)"
        )

    via = None
    mat_faces = 0
    if material is None and not len(base.materials) and not any(new_me.materials):
        new_me.materials.clear()  # an empty slot TRANSFER adds for a material-less cutter
    if material is not None:
        if not len(new_me.materials):
            new_me.materials.append(None)  # slot 0 stays the rest of the target's (none)
        slot = slot_of(new_me, material)
        mi = material_indices(new_me)
        if (mi[mine] == slot).all():
            via = "boolean (material_mode TRANSFER)"
        else:
            mi[mine] = slot
            new_me.polygons.foreach_set("material_index", mi)
            via = f"cavity attribute ({used} did not carry the material)"
        mat_faces = int((material_indices(new_me)[mine] == slot).sum())

    new_shell = bool(verdict.pop("enclosed", False))
    report = {
        "cavity_id": cid,
        "solver_requested": solver,
        "solver_used": used,
        "fallback_reason": fallback,
        **verdict,
        **topo,
        "new_shell": new_shell,
        "cavity_faces": int(mine.sum()),
        "material": material.name if material is not None else None,
        "material_faces": mat_faces,
        "material_via": via,
        "cutter": {
            "name": cutter.name,
            "vertices": cut_stats["vertices"],
            "faces": cut_stats["faces"],
            "volume": cut_stats["volume"],
        },
        "boolean_ms": round((time.perf_counter() - t0) * 1e3, 3),
    }
    return new_me, report, after


def ellipsoid_cutter(
    center: Any, semi_axes: Any, rotation: Any, subdivisions: int, name: str = "_bp_cutter"
) -> bpy.types.Object:
    """A temporary closed ellipsoid object (world space) to carve with."""
    return create_object(name, ellipsoid(center, semi_axes, rotation, subdivisions))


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
        material, _ = ensure_material(a.material, rgba(a.color), CAVITY_COLOR)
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
        _remove_object_and_mesh(made_cutter)
    if a.require_enclosed and not rep["enclosed"]:
        raise OpError(
            protocol.INVALID_INPUT,
            f"the cavity is not enclosed ({rep['verdict']}: {rep['message']}); nothing changed",
            field,
        )
    swap_mesh(obj, new_me)
    if sub_me is not None:
        bpy.data.meshes.remove(sub_me)
    if a.cutter is not None:
        rep["cutter_removed"] = cutter.name
        _remove_object_and_mesh(cutter)
    record_change(obj, req)
    out = object_report(obj)
    out["cavity"] = rep
    out["subdivided_first"] = sub
    return out


# ----------------------------------------------------------------------------- materials


@operation("assign_cavity_material", mutating=True, args=AssignCavityMaterialArgs)
def assign_cavity_material(req: Request) -> dict[str, Any]:
    """Give cavity walls their own material slot: the faces add_cavity recorded (rule
    'cutter'), or the catalogue's heuristics: normal toward a centre, or below a height."""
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
                centre = [(lo + hi) / 2 for lo, hi in zip(st["bbox_min"], st["bbox_max"])]
            mask = cavity_faces_by_normal(arrays, centre, a.threshold)
        else:
            mask = cavity_faces_by_height(arrays, a.threshold_z)
        if not mask.any():
            raise InvalidInput(
                "threshold_z" if rule == "height" else "threshold",
                f"no face matches rule {rule!r}: nothing to assign",
            )
    # Checked: change (material slots and indices only; nothing below can fail).
    mat, created = ensure_material(a.material, color, CAVITY_COLOR)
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

AXES = {"x": 0, "y": 1, "z": 2}


def _half_space_box(axis: int, offset: float, sign: float, centre: np.ndarray, size: float):
    """A closed box covering the removed half: from the plane to `size` on the sign side."""
    lo = centre - size
    hi = centre + size
    if sign > 0:
        lo[axis], hi[axis] = offset, offset + size
    else:
        lo[axis], hi[axis] = offset - size, offset
    V = np.array(
        [[x, y, z] for z in (lo[2], hi[2]) for y in (lo[1], hi[1]) for x in (lo[0], hi[0])]
    )
    F = np.array(
        [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    )
    return MeshArrays.from_faces(V, F)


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
    from .render import render_views

    a: CutawayArgs = req.params
    names = a.objects
    if names is None:
        objs = [o for o in bpy.context.scene.objects if o.type == "MESH"]
        if not objs:
            raise OpError(protocol.INVALID_INPUT, "the scene has no mesh to cut", "objects")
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
        box = create_object("_bp_cut_box", _half_space_box(axis, offset, sign, centre, size))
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
                                        _boolean_setup(box, solver, not st["watertight"], "INDEX"))  # fmt: skip
                src_meshes.append(cut_me)
                got = world_arrays(cut_me, o.matrix_world).vertices[:, axis]
                tol = 1e-6 * size
                done = len(got) and (
                    got.min() >= offset - tol if sign < 0 else got.max() <= offset + tol
                )
                if not done and solver == "MANIFOLD":
                    cut_me = evaluated_copy(
                        src, o.matrix_world, _boolean_setup(box, "EXACT", True, "INDEX")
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
        prepare(sub, REGISTRY["render_views"])  # its contract, where it has one
        res = render_views(sub)
    finally:
        for o in made:
            try:
                bpy.data.objects.remove(o, do_unlink=True)
            except ReferenceError:
                pass
        _remove_object_and_mesh(box)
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
