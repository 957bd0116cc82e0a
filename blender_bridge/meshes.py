"""The one place that turns core arrays into Blender meshes, and Blender meshes back into arrays.

Writing goes through attribute buffers with exact dtypes (float32 positions, int32 corner
vertices and loop starts): docs/facts.md measured 0.011 s for 64,000 vertices this way against
0.153 s for per-element bmesh and 0.155 s for from_pydata. Reading uses the same buffers.
"""

from __future__ import annotations

import ctypes
import json
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import bpy
import numpy as np

from recipes import native
from recipes.errors import ToolError
from recipes.frames import kernel_threads
from recipes.graph_readback import PARENT_ATTR, RADIUS_ATTR, CleanGraph, clean_graph
from recipes.mesh import MeshArrays

RECIPE_KEY = "bp_recipe"


def write_mesh(me: bpy.types.Mesh, mesh: MeshArrays) -> None:
    """Fill an empty Blender mesh datablock from MeshArrays."""
    nv, nc, nf = mesh.n_vertices, len(mesh.corner_verts), mesh.n_faces
    me.vertices.add(nv)
    if nv:
        me.attributes["position"].data.foreach_set("vector", mesh.vertices.ravel())
    if mesh.face_edges is not None and mesh.corner_edges is not None and nf:
        # A structured mesh brings its whole edge table: no derivation needed.
        me.edges.add(len(mesh.face_edges))
        me.attributes[".edge_verts"].data.foreach_set("value", mesh.face_edges.ravel())
        me.loops.add(nc)
        me.polygons.add(nf)
        me.attributes[".corner_vert"].data.foreach_set("value", mesh.corner_verts)
        me.attributes[".corner_edge"].data.foreach_set("value", mesh.corner_edges)
        me.polygons.foreach_set("loop_start", mesh.face_starts)
        _write_materials(me, mesh)
        me.update()
        return
    if len(mesh.edges):
        me.edges.add(len(mesh.edges))
        me.edges.foreach_set("vertices", mesh.edges.ravel())
    if nf:
        me.loops.add(nc)
        me.polygons.add(nf)
        me.attributes[".corner_vert"].data.foreach_set("value", mesh.corner_verts)
        me.polygons.foreach_set("loop_start", mesh.face_starts)
        _write_materials(me, mesh)
    # Faces' edges are derived by Blender (calc_edges keeps the loose edges written above).
    me.update(calc_edges=bool(nf))


def _write_materials(me: bpy.types.Mesh, mesh: MeshArrays) -> None:
    if mesh.material_indices is not None:
        attr = me.attributes.get("material_index") or me.attributes.new(
            "material_index", "INT", "FACE"
        )
        attr.data.foreach_set("value", mesh.material_indices)


def write_point_attribute(me: bpy.types.Mesh, name: str, values: np.ndarray) -> None:
    """One value per vertex as a named point attribute: integers as INT (int32), anything
    else as FLOAT (float32); an attribute of that name is replaced."""
    vals = np.asarray(values)
    if vals.shape != (len(me.vertices),):
        raise ToolError(name, f"needs one value per vertex ({len(me.vertices)})")
    is_int = np.issubdtype(vals.dtype, np.integer)
    old = me.attributes.get(name)
    if old is not None:
        me.attributes.remove(old)
    attr = me.attributes.new(name, "INT" if is_int else "FLOAT", "POINT")
    attr.data.foreach_set("value", vals.astype(np.int32 if is_int else np.float32))


def read_point_attribute(me: bpy.types.Mesh, name: str) -> np.ndarray | None:
    """A point attribute written by write_point_attribute (int32 or float32), or None when the
    mesh has none of that name, domain and type."""
    attr = me.attributes.get(name)
    if attr is None or attr.domain != "POINT" or attr.data_type not in ("INT", "FLOAT"):
        return None
    out = np.empty(len(me.vertices), np.int32 if attr.data_type == "INT" else np.float32)
    if len(out):
        attr.data.foreach_get("value", out)
    return out


def create_object(
    name: str,
    mesh: MeshArrays,
    recipe: dict[str, Any] | None = None,
    smooth: bool = False,
    materials: list[bpy.types.Material] | None = None,
    collection: bpy.types.Collection | None = None,
) -> bpy.types.Object:
    """A new mesh object in the scene from MeshArrays, carrying its recipe.

    name is a request: Blender appends .001 etc. when it is taken; the real name is returned
    on the object. recipe (tool, args, version) is stored as JSON on the object so that the
    object can be rebuilt and a saved .blend says how each part was made.
    """
    me = bpy.data.meshes.new(name)
    try:
        write_mesh(me, mesh)
        if smooth and mesh.n_faces:
            me.shade_smooth()
        for mat in materials or []:
            me.materials.append(mat)
        obj = bpy.data.objects.new(name, me)
    except Exception:
        bpy.data.meshes.remove(me)
        raise
    return place(obj, recipe, collection)


def place(
    obj: bpy.types.Object,
    recipe: dict[str, Any] | None,
    collection: bpy.types.Collection | None = None,
) -> bpy.types.Object:
    """Link a new object into the scene (or a collection) and record how it was made."""
    (collection or bpy.context.scene.collection).objects.link(obj)
    if recipe is not None:
        set_recipe(obj, recipe)
    return obj


def set_recipe(obj: bpy.types.Object, recipe: dict[str, Any]) -> None:
    obj[RECIPE_KEY] = json.dumps(recipe, separators=(",", ":"))


def get_recipe(obj: bpy.types.Object) -> dict[str, Any] | None:
    raw = obj.get(RECIPE_KEY)
    if raw is None:
        return None
    try:
        return json.loads(raw)
    except (TypeError, ValueError):
        return None


def _as_stored(obj: bpy.types.Object) -> bool:
    """Whether the object's evaluated mesh and world matrix are its own data and its
    loc/rot/scale: no modifier, no shape key, no parent, no constraint. Then reading needs no
    depsgraph evaluation, which costs what the whole scene weighs (relations rebuilt after
    each new object: ~120 ms per call with 700 objects, measured)."""
    return (
        not obj.modifiers
        and getattr(obj.data, "shape_keys", None) is None
        and obj.parent is None
        and not obj.constraints
    )


def read_mesh(obj: bpy.types.Object, world: bool = True, evaluated: bool = True) -> MeshArrays:
    """The object's mesh as arrays (with modifiers applied when evaluated), world space."""
    stored = _as_stored(obj)
    if not evaluated or stored:
        arrays = mesh_arrays(obj.data)
        # matrix_basis is loc/rot/scale as set now; matrix_world waits for an evaluation.
        matrix = obj.matrix_basis if stored else obj.matrix_world
    else:
        eval_obj = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
        me = eval_obj.to_mesh()
        try:
            arrays = mesh_arrays(me)
        finally:
            eval_obj.to_mesh_clear()
        matrix = obj.matrix_world
    return _in_world(arrays, matrix) if world else arrays


@contextmanager
def mesh_view(obj: bpy.types.Object) -> Iterator[MeshArrays]:
    """read_mesh(obj) (evaluated, world space) without its copies, for measuring at once:
    the arrays are read-only views of Blender's own (mesh_arrays' view), valid only inside
    the block, during which nothing may change or free the mesh. At 640k vertices the copies
    cost 4-34 ms of first-touch page faults, against 0.3 ms for the views
    (benchmarks/RESULTS.md, docs/facts.md)."""
    eval_obj = None
    if _as_stored(obj):
        me, matrix = obj.data, obj.matrix_basis  # (read_mesh's reasons)
    else:
        eval_obj = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
        me, matrix = eval_obj.to_mesh(), obj.matrix_world
    try:
        yield _in_world(mesh_arrays(me, view=True), matrix)
    finally:
        if eval_obj is not None:
            eval_obj.to_mesh_clear()


def _in_world(arrays: MeshArrays, matrix: Any) -> MeshArrays:
    """arrays with their vertices moved by matrix (4x4; new float32 positions unless it is
    the identity)."""
    m = np.array(matrix, dtype=np.float64)
    if len(arrays.vertices) and not np.allclose(m, np.eye(4)):
        v = arrays.vertices.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
        arrays.vertices = v.astype(np.float32)
    return arrays


def mesh_arrays(me: bpy.types.Mesh, view: bool = False) -> MeshArrays:
    """A Blender mesh datablock as MeshArrays (loose edges included in `edges`). view: each
    array a read-only view of the mesh's own block where its layout checks (_block), valid
    only while the mesh stays as it is; else (and for any array that does not check) copies.
    Only face_sizes is always new."""
    a = me.attributes
    nv, nc, nf, ne = len(me.vertices), len(me.loops), len(me.polygons), len(me.edges)
    verts = _values(a["position"].data if nv else None, nv, 3, np.float32, "vector", view)
    corner = _values(a[".corner_vert"].data if nf else None, nc, 1, np.int32, "value", view)
    # Face offsets: MeshPolygon items are views into the mesh's offsets array; foreach_get of
    # loop_start costs 25 ms at 640k faces, the block's copy 0.3 ms (Blender 5.2).
    starts = _values(me.polygons if nf else None, nf, 1, np.int32, "loop_start", view)
    sizes = np.empty(nf, np.int32)
    if nf:
        # Each size is the next start minus its own (loop_total would cost 19-32 ms at 320k).
        np.subtract(starts[1:], starts[:-1], out=sizes[:-1])
        sizes[-1] = nc - starts[-1]
    # The edge attribute, not MeshEdge.vertices: the same pairs, 0.8 ms instead of 50-95 ms
    # at 640k edges (Blender 5.0 and 5.2).
    edges = _values(a[".edge_verts"].data if ne else None, ne, 2, np.int32, "value", view)
    mats = None
    attr = a.get("material_index")
    if attr is not None and nf:
        mats = _values(attr.data, nf, 1, np.int32, "value", view)
    return MeshArrays(
        vertices=verts.reshape(-1, 3),
        corner_verts=corner,
        face_starts=starts,
        face_sizes=sizes,
        edges=edges.reshape(-1, 2),
        material_indices=mats,
    )


def _values(items: Any, count: int, width: int, dtype: Any, prop: str, view: bool) -> np.ndarray:
    """count x width values of an RNA collection's property, flat: the block behind it
    (_block) as a read-only view when view, else copied from it; foreach_get where it does
    not check."""
    if not count:
        return np.empty(0, dtype)
    block = _block(items, count, width, dtype, prop)
    if block is not None:
        return block if view else block.copy()
    out = np.empty(count * width, dtype)
    items.foreach_get(prop, out)
    return out


def _block(items: Any, count: int, width: int, dtype: Any, prop: str) -> np.ndarray | None:
    """The mesh array an RNA collection shows, as a read-only view of Blender's memory:
    where its elements lie width x itemsize bytes apart in one block (_array_base: checked at
    both ends by address, so nothing outside it is read) and the block's first and last
    elements are what RNA reads there; else None."""
    item = np.dtype(dtype).itemsize
    base = _array_base(items, count, width * item)
    if base is None:
        return None
    raw = (ctypes.c_char * (count * width * item)).from_address(base)
    block = np.frombuffer(raw, dtype)
    block.flags.writeable = False
    for i in (0, count - 1):
        got = np.asarray(getattr(items[i], prop), dtype).ravel()
        if not np.array_equal(got, block[i * width : (i + 1) * width]):
            return None
    return block


def world_arrays(me: bpy.types.Mesh, matrix: Any) -> MeshArrays:
    """A mesh datablock's arrays in world space under matrix (4x4)."""
    return _in_world(mesh_arrays(me), matrix)


def material_indices(me: bpy.types.Mesh) -> np.ndarray:
    """The material slot (f,) int32 of every face of a mesh datablock."""
    out = np.zeros(len(me.polygons), np.int32)
    if len(out):
        me.polygons.foreach_get("material_index", out)
    return out


# -- Tubes: Blender's Curve to Mesh layout from our frames -------------------------------
#
# A tube's topology and the placement of its vertices are both regular. Curve to Mesh on a line
# (or circle, for closed spines) resampled to n points with a k-point profile gives the faces
# and corners of recipes.sweep.tube_faces (same vertex order, same corners, same caps; checked
# by tests) with Blender's own edge order (rails, then rings) and its sharp cap faces and rims;
# vertex (i, j) goes at P_i + x_j rx_i N_i + y_j ry_i B_i from our own rotation-minimizing
# frames. Two ways to that same mesh:
# - with the compiled kernels (recipes/native, bp_tube_layout): Blender sizes the mesh, the
#   kernel writes the whole layout straight into its arrays in one call (ring ranges on
#   several threads for large tubes), no depsgraph, no temporary object; positions are
#   recipes.sweep's float32 arithmetic, so equal to the core's sweep to the bit.
#   benchmarks/RESULTS.md ("Tubes") has the measured split.
# - without them: a node tree (Set Position after Curve to Mesh) evaluated on a temporary
#   source mesh that carries the n frames; Python writes O(n + k) values, Blender's C++ the
#   O(n k) ones, in float32 (positions equal the core's to float32 rounding).

TUBE_TREE = "bp_tube_v2"
#: the tree's inputs (modifier inputs: setting them does not re-tag the tree for a rebuild)
_TUBE_INPUTS = (("Rings", "NodeSocketInt"), ("Sides", "NodeSocketInt"),
                ("Closed", "NodeSocketBool"), ("Caps", "NodeSocketBool"))  # fmt: skip


def _tube_tree() -> bpy.types.NodeTree:
    tree = bpy.data.node_groups.get(TUBE_TREE)
    if tree is not None:
        return tree
    tree = bpy.data.node_groups.new(TUBE_TREE, "GeometryNodeTree")
    tree.interface.new_socket(name="Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    for label, kind in _TUBE_INPUTS:
        tree.interface.new_socket(name=label, in_out="INPUT", socket_type=kind)
    tree.interface.new_socket(name="Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, link = tree.nodes, tree.links.new
    g_in, g_out = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    geo = g_in.outputs[0]
    rings, sides, closed, caps = (g_in.outputs[label] for label, _ in _TUBE_INPUTS)

    def node(kind: str, name: str | None = None, **props: Any) -> bpy.types.Node:
        n = nodes.new(kind)
        if name:
            n.name = name
        for k, v in props.items():
            setattr(n, k, v)
        return n

    line = node("GeometryNodeCurvePrimitiveLine")
    resample = node("GeometryNodeResampleCurve", "rings_open")
    link(line.outputs[0], resample.inputs["Curve"])
    link(rings, resample.inputs["Count"])
    loop = node("GeometryNodeCurvePrimitiveCircle", "rings_closed")
    link(rings, loop.inputs["Resolution"])
    switch = node("GeometryNodeSwitch", "closed", input_type="GEOMETRY")
    link(closed, switch.inputs["Switch"])
    link(resample.outputs[0], switch.inputs["False"])
    link(loop.outputs[0], switch.inputs["True"])
    profile = node("GeometryNodeCurvePrimitiveCircle", "profile")
    link(sides, profile.inputs["Resolution"])
    c2m = node("GeometryNodeCurveToMesh", "caps")
    link(switch.outputs[0], c2m.inputs["Curve"])
    link(profile.outputs[0], c2m.inputs["Profile Curve"])
    link(caps, c2m.inputs["Fill Caps"])

    index = node("GeometryNodeInputIndex").outputs[0]
    ring = node("FunctionNodeIntegerMath", "ring", operation="DIVIDE_FLOOR")
    link(index, ring.inputs[0])
    link(sides, ring.inputs[1])
    corner = node("FunctionNodeIntegerMath", "corner", operation="MODULO")
    link(index, corner.inputs[0])
    link(sides, corner.inputs[1])
    section = node("FunctionNodeIntegerMath", "section", operation="ADD")
    link(corner.outputs[0], section.inputs[0])
    link(rings, section.inputs[1])

    def sample(
        value: bpy.types.NodeSocket, at: bpy.types.NodeSocket, dtype: str
    ) -> bpy.types.NodeSocket:
        s = node("GeometryNodeSampleIndex", data_type=dtype, domain="POINT")
        link(geo, s.inputs["Geometry"])
        link(value, s.inputs["Value"])
        link(at, s.inputs["Index"])
        return s.outputs[0]

    def attr(name: str, dtype: str) -> bpy.types.NodeSocket:
        a = node("GeometryNodeInputNamedAttribute", data_type=dtype)
        a.inputs["Name"].default_value = name
        return a.outputs["Attribute"]

    position = node("GeometryNodeInputPosition").outputs[0]
    p = sample(position, ring.outputs[0], "FLOAT_VECTOR")
    nrm = sample(attr("bp_n", "FLOAT_VECTOR"), ring.outputs[0], "FLOAT_VECTOR")
    bin_ = sample(attr("bp_b", "FLOAT_VECTOR"), ring.outputs[0], "FLOAT_VECTOR")
    rx = sample(attr("bp_rx", "FLOAT"), ring.outputs[0], "FLOAT")
    ry = sample(attr("bp_ry", "FLOAT"), ring.outputs[0], "FLOAT")
    xy = node("ShaderNodeSeparateXYZ")
    link(sample(position, section.outputs[0], "FLOAT_VECTOR"), xy.inputs[0])

    def mul(a: bpy.types.NodeSocket, b: bpy.types.NodeSocket) -> bpy.types.NodeSocket:
        m = node("ShaderNodeMath", operation="MULTIPLY")
        link(a, m.inputs[0])
        link(b, m.inputs[1])
        return m.outputs[0]

    def scale(v: bpy.types.NodeSocket, s: bpy.types.NodeSocket) -> bpy.types.NodeSocket:
        m = node("ShaderNodeVectorMath", operation="SCALE")
        link(v, m.inputs[0])
        link(s, m.inputs["Scale"])
        return m.outputs[0]

    def add(a: bpy.types.NodeSocket, b: bpy.types.NodeSocket) -> bpy.types.NodeSocket:
        m = node("ShaderNodeVectorMath", operation="ADD")
        link(a, m.inputs[0])
        link(b, m.inputs[1])
        return m.outputs[0]

    offset = add(scale(nrm, mul(xy.outputs["X"], rx)), scale(bin_, mul(xy.outputs["Y"], ry)))
    set_pos = node("GeometryNodeSetPosition")
    link(c2m.outputs[0], set_pos.inputs["Geometry"])
    link(add(p, offset), set_pos.inputs["Position"])
    link(set_pos.outputs[0], g_out.inputs[0])
    return tree


def _tube_input_ids(tree: bpy.types.NodeTree) -> dict[str, str]:
    """The modifier property names (socket identifiers) of the tube tree's inputs by label."""
    return {
        item.name: item.identifier
        for item in tree.interface.items_tree
        if item.item_type == "SOCKET" and item.in_out == "INPUT"
    }


def _set_modifier_input(mod: bpy.types.Modifier, identifier: str, value: Any) -> None:
    """A Geometry Nodes modifier input: Blender 5.2's properties.inputs, else the older ID
    property of the socket's identifier."""
    props = getattr(mod, "properties", None)
    socket = getattr(getattr(props, "inputs", None), identifier, None)
    if socket is not None:
        socket.value = value
    else:
        mod[identifier] = value


def tube_mesh(
    name: str,
    points: np.ndarray,
    normals: np.ndarray,
    binormals: np.ndarray,
    rx: np.ndarray,
    ry: np.ndarray,
    section: np.ndarray,
    closed: bool,
    caps: bool,
    split: dict[str, float] | None = None,
) -> bpy.types.Mesh:
    """A standalone tube mesh with Curve to Mesh's layout from per-ring frames (see above).

    points, normals, binormals: (n, 3); rx, ry: (n,) section scale per ring (radius times
    per-axis scale); section: (k, 2) counter-clockwise. Identical faces and corners to
    recipes.sweep.tube_faces; positions equal the core's (to the bit with the compiled
    kernels, else to float32 rounding). split, when given, receives the seconds each stage
    took (benchmarks/bench_tube.py prints them).
    """
    args = (name, points, normals, binormals, rx, ry, section, closed, caps)
    layout = _tube_layout_kernel()
    if layout is not None and len(points) >= 2 and len(section) >= 3:
        me = _tube_mesh_direct(layout, *args, split=split)
        if me is not None:
            return me
    return _tube_mesh_nodes(*args, split=split)


class _Stages:
    """Seconds per named stage into a caller's dict (nothing recorded without one)."""

    def __init__(self, out: dict[str, float] | None) -> None:
        self.out, self.t = out, time.perf_counter()

    def done(self, stage: str) -> None:
        if self.out is not None:
            now = time.perf_counter()
            self.out[stage] = self.out.get(stage, 0.0) + now - self.t
            self.t = now


def _tube_layout_kernel() -> Any | None:
    P, I64 = native.P, native.I64
    return native.function(
        "bp_tube_layout", I64, P, P, P, P, P, I64, P, I64, I64, I64, I64, I64, P, P, P, P, P
    )


def _array_base(items: Any, count: int, stride: int) -> int | None:
    """The address of element 0 of a mesh array seen through an RNA collection, when its
    elements lie `stride` bytes apart in one block (checked at both ends), else None."""
    base = int(items[0].as_pointer())
    if base == 0 or count < 2:
        return base or None
    if items[1].as_pointer() - base != stride:
        return None
    if items[count - 1].as_pointer() - base != (count - 1) * stride:
        return None
    return base


def _tube_mesh_direct(
    layout: Any,
    name: str,
    points: np.ndarray,
    normals: np.ndarray,
    binormals: np.ndarray,
    rx: np.ndarray,
    ry: np.ndarray,
    section: np.ndarray,
    closed: bool,
    caps: bool,
    split: dict[str, float] | None = None,
) -> bpy.types.Mesh | None:
    """tube_mesh by the compiled kernel: the mesh's arrays are sized by Blender and filled
    by bp_tube_layout in place (each array's layout checked first; where one cannot be
    checked the kernel fills buffers that foreach_set copies). None, with nothing left
    behind, where the mesh did not come out as laid out (the caller takes the node tree)."""
    f64 = np.float64
    n, k = len(points), len(section)
    caps = bool(caps and not closed)
    bands = n if closed else n - 1
    nv, nq = n * k, bands * k
    nf, nc, ne = nq + 2 * caps, 4 * nq + 2 * k * caps, nv + nq
    frames = [np.ascontiguousarray(a, dtype=f64) for a in (points, normals, binormals)]
    scales = [np.ascontiguousarray(np.broadcast_to(a, (n,)), dtype=f64) for a in (rx, ry)]
    sec = np.ascontiguousarray(section, dtype=f64)
    stage = _Stages(split)
    me = bpy.data.meshes.new(name)
    try:
        me.vertices.add(nv)
        me.edges.add(ne)
        me.loops.add(nc)
        me.polygons.add(nf)
        stage.done("allocate")
        a = me.attributes
        arrays = (
            (a["position"].data, nv, 12, np.float32, 3, "vector"),
            (a[".edge_verts"].data, ne, 8, np.int32, 2, "value"),
            (a[".corner_vert"].data, nc, 4, np.int32, 1, "value"),
            (a[".corner_edge"].data, nc, 4, np.int32, 1, "value"),
            (me.polygons, nf, 4, np.int32, 1, "loop_start"),
        )
        bases = [_array_base(items, count, stride) for items, count, stride, *_ in arrays]
        buffers: list[np.ndarray | None] = [None] * len(arrays)
        for i, (_, count, _, dtype, width, _) in enumerate(arrays):
            if bases[i] is None:
                buf = np.empty(count * width, dtype)
                buffers[i], bases[i] = buf, buf.ctypes.data
        status = layout(
            *(native.ptr(x, f64) for x in frames), *(native.ptr(x, f64) for x in scales),
            n, native.ptr(sec, f64), k, int(closed), int(caps), 1, kernel_threads(), *bases,
        )  # fmt: skip
        if status != 0:
            raise ToolError("section", f"a tube of {n} x {k} is too large to index")
        for (items, _, _, _, _, prop), copy in zip(arrays, buffers, strict=True):
            if copy is not None:
                items.foreach_set(prop, copy)
        last = me.polygons[nf - 1]
        if last.loop_start != nc - last.loop_total or last.loop_total != (k if caps else 4):
            bpy.data.meshes.remove(me)  # the face offsets did not land in the mesh
            return None
        stage.done("layout")
        for key in (".select_vert", ".select_edge", ".select_poly"):  # add() selects all
            layer = a.get(key)
            if layer is not None:
                a.remove(layer)
        if caps:
            _mark_cap_rims(me, n, k, nq, nf)
        me.update()
        stage.done("finish")
    except Exception:
        bpy.data.meshes.remove(me)
        raise
    return me


def _mark_cap_rims(me: bpy.types.Mesh, n: int, k: int, nq: int, nf: int) -> None:
    """As Curve to Mesh marks them: both caps sharp faces, their rim edges sharp edges (the
    ring edges of the first and last ring, which Blender's edge order puts after the nq
    rails)."""
    face = np.zeros(nf, bool)
    face[-2:] = True
    me.attributes.new("sharp_face", "BOOLEAN", "FACE").data.foreach_set("value", face)
    edge = np.zeros(nq + n * k, bool)
    edge[nq : nq + k] = True
    edge[nq + (n - 1) * k :] = True
    me.attributes.new("sharp_edge", "BOOLEAN", "EDGE").data.foreach_set("value", edge)


def _tube_mesh_nodes(
    name: str,
    points: np.ndarray,
    normals: np.ndarray,
    binormals: np.ndarray,
    rx: np.ndarray,
    ry: np.ndarray,
    section: np.ndarray,
    closed: bool,
    caps: bool,
    split: dict[str, float] | None = None,
) -> bpy.types.Mesh:
    """tube_mesh by the node tree on a temporary source mesh (no compiled kernels)."""
    n, k = len(points), len(section)
    stage = _Stages(split)
    src = bpy.data.meshes.new("_bp_tube_src")
    obj = None
    try:
        src.vertices.add(n + k)
        pos = np.zeros((n + k, 3), np.float32)
        pos[:n] = points
        pos[n:, :2] = section
        src.attributes["position"].data.foreach_set("vector", pos.ravel())
        for key, val in (("bp_n", normals), ("bp_b", binormals)):
            buf = np.zeros((n + k, 3), np.float32)
            buf[:n] = val
            src.attributes.new(key, "FLOAT_VECTOR", "POINT").data.foreach_set("vector", buf.ravel())
        for key, val in (("bp_rx", rx), ("bp_ry", ry)):
            flat = np.zeros(n + k, np.float32)
            flat[:n] = val
            src.attributes.new(key, "FLOAT", "POINT").data.foreach_set("value", flat)
        stage.done("source write")
        tree = _tube_tree()
        obj = bpy.data.objects.new("_bp_tube_src", src)
        bpy.context.scene.collection.objects.link(obj)
        mod = obj.modifiers.new("tube", "NODES")
        mod.node_group = tree
        ids = _tube_input_ids(tree)
        for label, value in (("Rings", n), ("Sides", k), ("Closed", bool(closed)),
                             ("Caps", bool(caps and not closed))):  # fmt: skip
            _set_modifier_input(mod, ids[label], value)
        stage.done("setup")
        dg = bpy.context.evaluated_depsgraph_get()
        stage.done("GN eval")
        me = bpy.data.meshes.new_from_object(obj.evaluated_get(dg))
        me.name = name
        for key in ("bp_n", "bp_b", "bp_rx", "bp_ry"):
            a = me.attributes.get(key)
            if a is not None:
                me.attributes.remove(a)
        stage.done("new_from_object")
        return me
    finally:
        if obj is not None:
            bpy.data.objects.remove(obj)
        bpy.data.meshes.remove(src)
        stage.done("cleanup")


def mesh_object(
    name: str,
    me: bpy.types.Mesh,
    recipe: dict[str, Any] | None = None,
    smooth: bool = False,
    collection: bpy.types.Collection | None = None,
) -> bpy.types.Object:
    """Wrap an existing mesh datablock in a new scene object carrying its recipe."""
    if smooth and len(me.polygons):
        me.shade_smooth()
    obj = bpy.data.objects.new(name, me)
    return place(obj, recipe, collection)


# -- Paths as curve objects -------------------------------------------------------------------
#
# A path result (a grown centre line, a helix strand) is stored as what Blender users expect
# of a path: a curve object with one POLY spline whose points are exactly the path's points
# (float32, like mesh positions), so it can be bevelled, used by a Curve modifier, or given
# back by name to a tool (build_vessel's spine_object).


def create_curve_object(
    name: str,
    points: np.ndarray,
    recipe: dict[str, Any] | None = None,
    closed: bool = False,
    collection: bpy.types.Collection | None = None,
) -> bpy.types.Object:
    """A new curve object (3D, one POLY spline through points (n, 3), n >= 2, w = 1) in the
    scene, carrying its recipe; closed makes the spline cyclic. The real name is on the
    object (Blender may append .001)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    cu = bpy.data.curves.new(name, type="CURVE")
    try:
        cu.dimensions = "3D"
        spline = cu.splines.new("POLY")
        spline.points.add(len(pts) - 1)  # a new spline has one point
        co = np.ones((len(pts), 4), np.float32)
        co[:, :3] = pts
        spline.points.foreach_set("co", co.ravel())
        spline.use_cyclic_u = bool(closed)
        obj = bpy.data.objects.new(name, cu)
    except Exception:
        bpy.data.curves.remove(cu)
        raise
    return place(obj, recipe, collection)


def read_curve_points(obj: bpy.types.Object, world: bool = True) -> np.ndarray:
    """The points (n, 3) float64 of a curve object's splines, in order, world space by
    default: POLY and NURBS spline points (x, y, z of co; for NURBS these are control
    points), Bezier knots (bezier_points co, which lie on the curve). Several splines are
    concatenated in order; whether the first is cyclic is obj.data.splines[0].use_cyclic_u."""
    parts = []
    for spline in obj.data.splines:
        if spline.type == "BEZIER":
            n = len(spline.bezier_points)
            buf = np.empty(n * 3, np.float32)
            if n:
                spline.bezier_points.foreach_get("co", buf)
            parts.append(buf.reshape(n, 3))
        else:
            n = len(spline.points)
            buf = np.empty(n * 4, np.float32)
            if n:
                spline.points.foreach_get("co", buf)
            parts.append(buf.reshape(n, 4)[:, :3])
    pts = np.concatenate(parts).astype(np.float64) if parts else np.zeros((0, 3))
    if world and len(pts):
        m = np.array(obj.matrix_world, dtype=np.float64)
        if not np.allclose(m, np.eye(4)):
            pts = pts @ m[:3, :3].T + m[:3, 3]
    return pts


def read_graph(obj: bpy.types.Object) -> CleanGraph:
    """A graph object's nodes (n, 3) in world space, edges (e, 2), parent links (n,) or None,
    and per-node radii (n,) from bp_radius or None.

    The parent links are the bp_parent attribute when it is present and still describes a
    forest of exactly this mesh's edges (an edit in Blender can break it: then it is ignored).
    Vertices on no edge are dropped (they have nothing to sweep).
    """
    arr = read_mesh(obj, evaluated=False)
    me = obj.data
    return clean_graph(
        arr.vertices,
        arr.edges,
        read_point_attribute(me, PARENT_ATTR),
        read_point_attribute(me, RADIUS_ATTR),
    )
