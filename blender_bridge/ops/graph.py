"""Graph tools: point clouds, graphs between points, space colonization, thick graphs.

- ``scatter_points``: a seeded point cloud (box, ball/ellipsoid, sphere surface, inside a
  closed object, on an object's surface; Poisson-disk with min_spacing) as a vertex-only mesh
  object that the other tools take by name (recipes.scatter).
- ``connect_points``: a graph between the points of a cloud: plexus (every pair closer than
  d_max), Delaunay (2D surface, 3D edges or the convex hull), Voronoi (closed convex 3D cells
  clipped to a box or a sphere, or the ridge edges), Euclidean MST; the mesh holds the graph's
  edges (and faces where they exist) and the result carries its statistics, measured on what
  Blender holds (recipes.plexus / delaunay / voronoi / mst, recipes.graph.graph_stats).
- ``space_colonization``: a forest grown toward attractors (Runions et al. 2007,
  recipes.colonize) as an edge mesh whose vertices are the tree nodes, with the parent links
  stored as the INT point attribute ``bp_parent`` (-1 for roots), ``bp_root`` (the root each
  node grew from) and ``bp_born`` (the iteration that made it).
- ``sweep_graph``: every branch of a graph object swept as a closed tube along
  rotation-minimizing frames (recipes.skeleton), radii from the leaves up by Murray's law
  (Murray 1926, recipes.murray) or uniform, junction spheres at forks, and with join=True the
  union of all closed parts as ONE mesh by the MANIFOLD boolean (:func:`union_parts`), checked.

How a join is checked (:func:`union_parts`): every part goes into a temporary collection, one
Boolean modifier (UNION, operand_type COLLECTION: one batched union) on an empty base is
evaluated and baked (new_from_object of the evaluated object), and the result must be a closed
manifold (0 boundary, 0 non-manifold edges, consistently oriented), of positive volume no
larger than the parts' sum and no smaller than the largest part, in no more solid pieces
(of positive volume; enclosed voids are counted apart) than the graph has connected
components. Where two tube surfaces graze, the boolean leaves slivers: closed pieces of
1e-16..1e-8 m^3 next to parts of 1e-5..1e-3 (measured). Every true piece of a union holds at
least one whole part (each part is connected), so a piece under half the smallest part's
volume is an artifact: such pieces are removed before the check and counted
(``slivers_removed``). FACTS.md: MANIFOLD silently does nothing on bad input, and
measured here: a single mesh holding overlapping closed shells comes back "watertight" with
every shell still there, so the piece count is what proves the union happened. When MANIFOLD
fails the check, EXACT is tried once (for inputs small enough, it is ~25x slower); when that
fails too the call is refused: an unjoined result is never reported as joined.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import bpy
import numpy as np
from mathutils import Vector
from mathutils.bvhtree import BVHTree
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order
from scipy.spatial import ConvexHull, HalfspaceIntersection, cKDTree

from recipes import checks, primitives, scatter
from recipes.colonize import space_colonization as colonize
from recipes.delaunay import convex_hull, delaunay_2d, delaunay_3d_edges
from recipes.errors import InvalidInput, LimitExceeded
from recipes.graph import components, dedupe_edges, graph_stats, tree_depths
from recipes.measure import mesh_stats
from recipes.mesh import MeshArrays
from recipes.mst import euclidean_mst
from recipes.murray import murray_radii, murray_residual
from recipes.plexus import plexus
from recipes.skeleton import (
    Branch,
    graph_branches,
    smooth_branch,
    sweep_branches,
    tree_branches,
)
from recipes.voronoi import cell_volumes, fibonacci_directions, voronoi_cells, voronoi_edges

from .. import protocol
from ..contracts.graph import ColonizeArgs, ConnectArgs, ScatterArgs, SweepGraphArgs
from ..dispatch import OpError, Request, operation
from ..meshes import (
    create_object,
    mesh_arrays,
    mesh_object,
    read_mesh,
    read_point_attribute,
    write_mesh,
    write_point_attribute,
)
from ..scene import new_name, object_named, object_report
from .cavity import component_volumes, face_components
from .surface import evaluated_copy

PARENT_ATTR = "bp_parent"
ROOT_ATTR = "bp_root"
BORN_ATTR = "bp_born"
#: EXACT is tried as a fallback only up to this many parts / vertices (it is ~25x slower).
EXACT_MAX_PARTS = 400
EXACT_MAX_VERTICES = 300_000
IDENTITY = np.eye(4).tolist()
#: Junction spheres are this much larger than the node radius: a sphere of exactly the tube's
#: radius is tangent to the tube's end ring there, and tangent surfaces leave the boolean
#: slivers (measured: 4 closed pieces of ~1e-10 m^3 next to one fork of a 16-part tree).
JUNCTION_SCALE = 1.03


# ----------------------------------------------------------------------------- helpers


@contextmanager
def renamed(mapping: dict[str, str]) -> Iterator[None]:
    """Re-raise a core InvalidInput with its field renamed to the tool's own argument:
    {'seeds': 'points'} turns 'seeds[3]' into 'points[3]'; a target ending in '!' drops the
    rest ('seeds[3]' -> 'points_object' for {'seeds': 'points_object!'})."""
    try:
        yield
    except InvalidInput as exc:
        f = exc.field or ""
        cut = min([i for i in (f.find("["), f.find(".")) if i >= 0], default=len(f))
        root, rest = f[:cut], f[cut:]
        if root in mapping:
            target = mapping[root]
            new = target[:-1] if target.endswith("!") else target + rest
            raise type(exc)(new, exc.message) from None
        raise


def mesh_of(name: Any, field: str, need_faces: bool = False) -> bpy.types.Object:
    """The named scene object, which must be a mesh (with faces where asked)."""
    obj = object_named(name, field)
    if obj.type != "MESH":
        raise OpError(protocol.INVALID_INPUT, f"{obj.name!r} is a {obj.type}, not a mesh", field)
    if need_faces and not len(obj.data.polygons):
        raise OpError(protocol.INVALID_INPUT, f"{obj.name!r} has no faces", field)
    return obj


def cloud(
    obj_name: str | None, points: np.ndarray | None, obj_field: str, list_field: str
) -> tuple[np.ndarray, str]:
    """The points of a mesh object's vertices (world space, modifiers applied) or of the
    validated list; the contract gives exactly one. Returns (points (n, 3), where from)."""
    if obj_name is None:
        return np.asarray(points, np.float64), f"{list_field} list"
    obj = mesh_of(obj_name, obj_field)
    pts = read_mesh(obj).vertices.astype(np.float64)
    if len(pts) < 1:
        raise InvalidInput(obj_field, f"{obj.name!r} has no vertices; this needs at least 1")
    return pts, f"object {obj.name!r}"


def surface_tree(mesh: MeshArrays) -> BVHTree:
    """A BVH over a mesh's (fan-triangulated) faces, for nearest-point queries."""
    tris, _ = scatter.fan_triangles(mesh)
    return BVHTree.FromPolygons(
        mesh.vertices.astype(np.float64).tolist(), tris.tolist(), all_triangles=True
    )


def nearest_on_surface(tree: BVHTree, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(closest surface point (n, 3), that face's unit normal (n, 3)) for every point."""
    loc = np.empty((len(points), 3))
    nrm = np.empty((len(points), 3))
    for i, p in enumerate(points.tolist()):
        hit = tree.find_nearest(Vector(p))
        if hit[0] is None:
            raise OpError(protocol.INTERNAL, "nearest-point query found no surface")
        loc[i] = hit[0]
        nrm[i] = hit[1]
    return loc, nrm


def nn_distances(pts: np.ndarray) -> np.ndarray:
    """Distance from each point to its nearest other point (empty for < 2 points)."""
    if len(pts) < 2:
        return np.zeros(0)
    d, _ = cKDTree(pts).query(pts, k=2)
    return d[:, 1]


def graph_report(arr: MeshArrays) -> dict[str, Any]:
    """graph_stats of a mesh read back from Blender: its vertices and every edge it holds."""
    st = graph_stats(arr.vertices.astype(np.float64), arr.edges.astype(np.int64))
    st["degree_histogram"] = {str(k): v for k, v in st["degree_histogram"].items()}
    return st


# ----------------------------------------------------------------------------- scatter_points


@operation("scatter_points", mutating=True, args=ScatterArgs)
def scatter_points(req: Request) -> dict[str, Any]:
    """A seeded point cloud as a vertex-only mesh object (recipes.scatter)."""
    a: ScatterArgs = req.params
    cap = req.vertex_cap
    count, spacing, seed = a.count, a.min_spacing, a.seed
    if count is not None and count > cap:
        raise LimitExceeded("count", f"{count:,} points, over the cap of {cap:,}")
    center = np.asarray(a.center, np.float64)
    name = new_name(a.name, "Points")
    source = a.mode
    if a.mode == "box":
        size = np.asarray(a.size, np.float64)
        flat = size == 0
        # A flat axis (size 0: points on a plane or a line) is sampled over a vanishing extent
        # and then set exactly, so Poisson spacing is measured in the remaining axes.
        ext = np.where(flat, 1e-9 * size.max(), size)
        with renamed({"low": "size!", "high": "size!"}):
            pts = scatter.in_box(count, center - ext / 2, center + ext / 2, seed, spacing)
        pts[:, flat] = center[flat]
    elif a.mode == "sphere":
        radii = np.asarray(a.radii, np.float64) if a.radii is not None else a.radius
        pts = scatter.in_ellipsoid(count, center, radii, seed, spacing)
    elif a.mode == "sphere_surface":
        pts = scatter.on_sphere(count, center, a.radius, seed, spacing)
    else:
        obj = mesh_of(a.object, "object", need_faces=True)
        mesh = read_mesh(obj)
        source = f"{a.mode} of {obj.name!r}"
        with renamed({"mesh": "object!"}):
            if a.mode == "inside_object":
                pts = scatter.in_mesh(mesh, count, seed, spacing)
            else:
                pts = scatter.on_surface(mesh, count, seed, spacing)
        if a.offset:
            _, nrm = nearest_on_surface(surface_tree(mesh), pts)
            pts = pts + a.offset * nrm
    if len(pts) > cap:
        raise LimitExceeded("count", f"{len(pts):,} points, over the cap of {cap:,}")
    obj = create_object(name, MeshArrays(vertices=pts), recipe=req.recipe())
    out = object_report(obj)
    nn = nn_distances(read_mesh(obj).vertices.astype(np.float64))
    out["points"] = {
        "count": len(pts),
        "mode": a.mode,
        "source": source,
        "seed": seed,
        "min_spacing": spacing,
        "min_distance": float(nn.min()) if len(nn) else None,
        "mean_nn_distance": float(nn.mean()) if len(nn) else None,
    }
    return out


# ----------------------------------------------------------------------------- connect_points


def _clip_box(a: ConnectArgs, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The Voronoi clip box: clip_min / clip_max, or the points' box grown 5 % of its side."""
    if a.clip_min is None:
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = 0.05 * max(float((hi - lo).max()), 1e-9)
        return lo - pad, hi + pad
    return np.asarray(a.clip_min, np.float64), np.asarray(a.clip_max, np.float64)


def _polyhedron_volume(normals: np.ndarray, offsets: np.ndarray, inside: np.ndarray) -> float:
    hs = np.column_stack([normals, offsets])
    return float(ConvexHull(HalfspaceIntersection(hs, inside).intersections).volume)


@operation("connect_points", mutating=True, args=ConnectArgs)
def connect_points(req: Request) -> dict[str, Any]:
    """A graph (edges, and faces where they exist) between the points of a cloud."""
    a: ConnectArgs = req.params
    mode, dim = a.mode, a.dim
    name = new_name(a.name, {"voronoi": "Voronoi", "mst": "MST"}.get(mode, mode.title()))
    cap = req.vertex_cap
    pts, source = cloud(a.points_object, a.points, "points_object", "points")
    pfield = "points_object!" if a.points_object is not None else "points"
    extra: dict[str, Any] = {"mode": mode, "source": source, "points": len(pts)}
    if mode == "plexus":
        with renamed({"points": pfield}):
            g = plexus(pts, a.d_max, a.max_neighbors, a.neighbor_rule)
        mesh = g.to_mesh()
        extra.update(output="edges", d_max=a.d_max)
    elif mode == "mst":
        with renamed({"points": pfield}):
            g = euclidean_mst(pts)
        mesh = g.to_mesh()
        extra.update(output="edges")
    elif mode == "delaunay":
        if dim == 2:
            normal = None if a.normal is None else np.asarray(a.normal, np.float64)
            with renamed({"points": pfield}):
                mesh = delaunay_2d(pts, normal)
            extra.update(output="triangles", delaunay_dim=2)
        elif a.hull:
            with renamed({"points": pfield}):
                mesh = convex_hull(pts)
            extra.update(output="hull", delaunay_dim=3)
        else:
            with renamed({"points": pfield}):
                mesh = delaunay_3d_edges(pts).to_mesh()
            extra.update(output="edges", delaunay_dim=3)
    elif a.voronoi_output == "edges":
        lo, hi = _clip_box(a, pts)
        seeds = pts[:, :2] if dim == 2 else pts
        bounds = (lo[:dim], hi[:dim])
        with renamed({"seeds": pfield, "bounds": "clip_min"}):
            mesh = voronoi_edges(seeds, bounds).to_mesh()
        extra.update(
            output="edges", delaunay_dim=dim, clip={"min": lo.tolist(), "max": hi.tolist()}
        )
    else:
        if a.clip == "box":
            lo, hi = _clip_box(a, pts)
            clip_info = {"kind": "box", "min": lo.tolist(), "max": hi.tolist()}
            clip_volume = float(np.prod(hi - lo))
            kw: dict[str, Any] = {"box": (lo, hi)}
        else:
            c = pts.mean(axis=0) if a.clip_center is None else np.asarray(a.clip_center, float)
            r = a.clip_radius
            if r is None:
                r = 1.05 * float(np.linalg.norm(pts - c, axis=1).max()) or 1.0
            dirs = fibonacci_directions(a.sphere_planes)
            clip_volume = _polyhedron_volume(dirs, -(dirs @ c) - r, c)
            clip_info = {
                "kind": "sphere",
                "center": c.tolist(),
                "radius": r,
                "planes": a.sphere_planes,
                "sphere_volume": 4.0 / 3.0 * np.pi * r**3,
            }
            kw = {"sphere": (c, r), "sphere_planes": a.sphere_planes}
        checks.vertex_cap(len(pts) * 20, cap, pfield.rstrip("!"))  # ~14-20 corners a cell
        with renamed({"seeds": pfield, "box": "clip_min", "sphere": "clip_radius"}):
            mesh = voronoi_cells(pts, gap=a.gap, shrink=a.shrink, **kw)
        extra.update(output="cells", clip=clip_info, clip_volume=clip_volume, gap=a.gap,
                     shrink=a.shrink)  # fmt: skip
    checks.vertex_cap(mesh.n_vertices, cap)
    obj = create_object(name, mesh, recipe=req.recipe())
    if mesh.n_faces:
        obj.data.shade_flat()  # facets (cells, hull, triangulation) read as facets
    arr = read_mesh(obj)
    out = object_report(obj)
    out["graph"] = graph_report(arr)
    if extra.get("output") == "cells":
        vols = cell_volumes(arr)
        present = np.unique(arr.material_indices)
        v = vols[present]
        extra.update(
            cells=len(present),
            cells_dropped=len(pts) - len(present),
            cell_volume_total=float(v.sum()),
            cell_volume_min=float(v.min()),
            cell_volume_max=float(v.max()),
        )
    out["connect"] = extra
    return out


# ----------------------------------------------------------------------------- colonization


@operation("space_colonization", mutating=True, args=ColonizeArgs)
def space_colonization(req: Request) -> dict[str, Any]:
    """A forest grown toward attractors as an edge mesh with its parent links (bp_parent)."""
    a: ColonizeArgs = req.params
    cap = req.vertex_cap
    if a.attractor_count is not None:
        n = a.attractor_count
        att = scatter.in_ellipsoid(
            n, np.asarray(a.attractor_center), np.asarray(a.attractor_radii), a.attractor_seed
        )
        source, att_field = f"{n} generated in an ellipsoid", "attractor_count"
    else:
        att, source = cloud(a.attractors_object, a.attractors, "attractors_object", "attractors")
        att_field = "attractors_object" if a.attractors_object is not None else "attractors"
    roots, dirs = a.root_arrays()
    if any(d is not None for d in dirs):
        default = att.mean(axis=0) - roots
        directions = np.array([d if d is not None else default[i] for i, d in enumerate(dirs)])
        zero = np.linalg.norm(directions, axis=1) == 0
        directions[zero] = (0.0, 0.0, 1.0)
    else:
        directions = None
    di, dk = a.influence_radius, a.kill_distance
    max_nodes = min(cap, 1_000_000) if a.max_nodes is None else a.max_nodes
    if max_nodes > cap:
        raise InvalidInput("max_nodes", f"must be in 1..{cap}, got {max_nodes}")
    name = new_name(a.name, "Tree")
    t0 = time.perf_counter()
    with renamed({"directions": "roots", "attractors": att_field}):
        res = colonize(
            att,
            roots,
            directions=directions,
            step=a.step,
            influence_radius=di,
            kill_distance=dk,
            tropism=a.tropism,
            tropism_weight=a.tropism_w,
            max_iterations=a.max_iterations,
            max_nodes=max_nodes,
            trunk_steps=a.trunk_steps,
            min_gap=a.min_gap,
            progress=lambda it, total, n: req.progress(it, total, f"iteration {it}: {n:,} nodes"),
        )
    grow_ms = (time.perf_counter() - t0) * 1e3
    mesh = MeshArrays(vertices=res.nodes, edges=res.edges())
    obj = create_object(name, mesh, recipe=req.recipe())
    write_point_attribute(obj.data, PARENT_ATTR, res.parent.astype(np.int32))
    write_point_attribute(obj.data, ROOT_ATTR, res.root.astype(np.int32))
    write_point_attribute(obj.data, BORN_ATTR, res.born.astype(np.int32))
    out = object_report(obj)
    out["graph"] = graph_report(read_mesh(obj))
    st = dict(res.stats)
    st["branches"] = st.pop("segments")
    st["attractor_source"] = source
    if dk is None:  # the core's default: 2 D, or d_i / 2 when that is not below d_i
        d_i = np.inf if di is None else float(di)
        dk = 2.0 * a.step if d_i > 2.0 * a.step else d_i / 2.0
    st["kill_distance"] = float(dk)
    st["influence_radius"] = None if di is None else float(di)
    st["grow_ms"] = round(grow_ms, 3)
    out["colonization"] = st
    out["attributes"] = [PARENT_ATTR, ROOT_ATTR, BORN_ATTR]
    return out


# ----------------------------------------------------------------------------- sweep_graph


def _forest_from_edges(
    nodes: np.ndarray, edges: np.ndarray, root_position: np.ndarray | None
) -> np.ndarray:
    """Parent links (n,) of an acyclic graph: every component rooted at its vertex nearest
    root_position, or (default) its lowest vertex (smallest z, then smallest index)."""
    n = len(nodes)
    _count, label = components(n, edges)
    if root_position is not None:
        key = np.linalg.norm(nodes - root_position, axis=1)
    else:
        key = nodes[:, 2]
    order = np.lexsort((np.arange(n), key, label))
    first = order[np.r_[True, label[order][1:] != label[order][:-1]]]
    g = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    parent = np.full(n, -1, np.int64)
    for r in first:
        _, pred = breadth_first_order(g, int(r), directed=False, return_predecessors=True)
        reached = pred >= 0
        parent[reached] = pred[reached]
    return parent


def read_graph(obj: bpy.types.Object) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(nodes (n, 3) world space, edges (e, 2), parent links (n,) or None) of a graph object.

    The parent links are the bp_parent attribute when it is present and still describes a
    forest of exactly this mesh's edges (an edit in Blender can break it: then it is ignored).
    Vertices on no edge are dropped (they have nothing to sweep).
    """
    arr = read_mesh(obj, evaluated=False)
    nodes = arr.vertices.astype(np.float64)
    edges = dedupe_edges(arr.edges.astype(np.int64), len(nodes))
    parent = read_point_attribute(obj.data, PARENT_ATTR)
    if parent is not None:
        p = parent.astype(np.int64)
        try:
            tree_depths(p)
            child = np.flatnonzero(p >= 0)
            pe = dedupe_edges(np.stack([p[child], child], 1), len(nodes))
            if not np.array_equal(pe, edges):
                p = None
        except InvalidInput:
            p = None
        parent = p
    used = np.zeros(len(nodes), bool)
    used[edges.ravel()] = True
    if not used.all():
        keep = np.flatnonzero(used)
        remap = np.full(len(nodes), -1, np.int64)
        remap[keep] = np.arange(len(keep))
        nodes, edges = nodes[keep], remap[edges]
        if parent is not None:
            p = parent[keep]
            parent = np.where(p >= 0, remap[np.maximum(p, 0)], -1)
    return nodes, edges, parent


def edge_pieces(
    nodes: np.ndarray, edges: np.ndarray, radii: np.ndarray, parent: np.ndarray | None
) -> list[Branch]:
    """Every edge its own 2-point branch; in a tree an edge takes its child's radius (the
    segment's Murray radius), in a graph it tapers between its nodes' radii."""
    deg = np.bincount(edges.ravel(), minlength=len(nodes))
    out = []
    if parent is not None:
        child = np.flatnonzero(parent >= 0)
        for c in child.tolist():
            p = int(parent[c])
            out.append(
                Branch(
                    nodes=np.array([p, c]),
                    points=nodes[[p, c]],
                    radii=np.array([radii[c], radii[c]]),
                    extend_start=bool(deg[p] >= 2),
                    extend_end=bool(deg[c] >= 2),
                )
            )
        return out
    for i, j in edges.tolist():
        out.append(
            Branch(
                nodes=np.array([i, j]),
                points=nodes[[i, j]],
                radii=radii[[i, j]],
                extend_start=bool(deg[i] >= 2),
                extend_end=bool(deg[j] >= 2),
            )
        )
    return out


def _part_volume(m: MeshArrays) -> float:
    tris, _ = scatter.fan_triangles(m)
    v = m.vertices.astype(np.float64)
    return float(
        np.einsum("ij,ij->i", v[tris[:, 0]], np.cross(v[tris[:, 1]], v[tris[:, 2]])).sum() / 6.0
    )


def union_problems(st: dict[str, Any], part_volumes: np.ndarray, expected: int) -> list[str]:
    """Why a boolean result is not the union of closed parts (empty: it is): closed manifold,
    volume within [largest part, sum of parts], at most `expected` solid pieces (enclosed
    voids, pieces of negative volume, are allowed; they are counted in closed_shells)."""
    problems = []
    vol = st["volume"]
    if not st["watertight"]:
        problems.append(
            f"not closed ({st['boundary_edges']} boundary, {st['non_manifold_edges']} "
            f"non-manifold, {st['inconsistent_edges']} inconsistent edges)"
        )
    elif vol is None or vol <= 0:
        problems.append(f"volume {vol} is not positive")
    else:
        if vol > part_volumes.sum() * (1 + 1e-6) + 1e-15:
            problems.append(f"volume {vol:.6g} exceeds the parts' sum {part_volumes.sum():.6g}")
        if vol < part_volumes.max() * 0.99:
            problems.append(f"volume {vol:.6g} is below the largest part's")
    solid = st.get("solid_pieces", st["parts"])
    if solid > expected:
        problems.append(
            f"{solid} pieces where the graph has {expected} connected component(s): the "
            "parts were not merged"
        )
    return problems


def _drop_slivers(me: bpy.types.Mesh, arr: MeshArrays, limit: float) -> tuple[bpy.types.Mesh, int]:
    """Closed pieces of |volume| under limit (a boolean's slivers where two surfaces graze;
    see the module notes) removed: (a new mesh, or me unchanged, and how many)."""
    comp, n = face_components(arr)
    vol = component_volumes(arr, comp, n)
    tiny = np.abs(vol) < limit
    if not tiny.any() or tiny.all():
        return me, 0
    keep = ~tiny[comp]
    sizes = arr.face_sizes[keep]
    corners = np.concatenate(
        [
            arr.corner_verts[s : s + k]
            for s, k in zip(arr.face_starts[keep].tolist(), sizes.tolist())
        ]
    )
    used, cv = np.unique(corners, return_inverse=True)
    out = bpy.data.meshes.new(me.name)
    write_mesh(
        out,
        MeshArrays(
            vertices=arr.vertices[used],
            corner_verts=cv.ravel(),
            face_starts=np.cumsum(sizes) - sizes,
            face_sizes=sizes,
            material_indices=None if arr.material_indices is None else arr.material_indices[keep],
        ),
    )
    return out, int(tiny.sum())


def union_parts(
    parts: list[MeshArrays], expected_pieces: int, solver: str = "MANIFOLD"
) -> tuple[bpy.types.Mesh, dict[str, Any]]:
    """The boolean union of closed parts as ONE new mesh, checked (module notes).

    parts: closed, outward-oriented MeshArrays (world space). expected_pieces: the most
    connected pieces the union may have (the input graph's components). Raises OpError when
    neither solver gives a closed manifold that is a real union."""
    t0 = time.perf_counter()
    vols = np.array([_part_volume(p) for p in parts])
    n_verts = sum(p.n_vertices for p in parts)
    coll = bpy.data.collections.new("_bp_union_parts")
    bpy.context.scene.collection.children.link(coll)
    objs: list[bpy.types.Object] = []
    base = bpy.data.meshes.new("_bp_union_base")
    results: list[bpy.types.Mesh] = []
    attempts: list[dict[str, Any]] = []
    try:
        for i, p in enumerate(parts):
            objs.append(create_object(f"_bp_part_{i}", p, collection=coll))
        order = [solver] + (["EXACT"] if solver == "MANIFOLD" else [])
        for used in order:
            if (
                used == "EXACT"
                and attempts
                and (len(parts) > EXACT_MAX_PARTS or n_verts > EXACT_MAX_VERTICES)
            ):
                attempts.append({"solver": "EXACT", "skipped": f"too large for EXACT "
                                 f"({len(parts)} parts, {n_verts:,} vertices; at most "
                                 f"{EXACT_MAX_PARTS} / {EXACT_MAX_VERTICES:,})"})  # fmt: skip
                break
            t1 = time.perf_counter()

            def setup(tmp: bpy.types.Object, used: str = used) -> None:
                mod = tmp.modifiers.new("bp_union", "BOOLEAN")
                mod.operation = "UNION"
                mod.operand_type = "COLLECTION"
                mod.collection = coll
                mod.solver = used
                if used == "EXACT":
                    mod.use_self = True
                    mod.use_hole_tolerant = False

            me = evaluated_copy(base, IDENTITY, setup)
            results.append(me)
            arr = mesh_arrays(me)
            st = mesh_stats(arr)
            slivers = 0
            if st["watertight"] and st["parts"] > 1:
                me, slivers = _drop_slivers(me, arr, 0.5 * float(vols.min()))
                if slivers:
                    results.append(me)
                    arr = mesh_arrays(me)
                    st = mesh_stats(arr)
            if arr.n_faces:
                comp, n_comp = face_components(arr)
                cvol = component_volumes(arr, comp, n_comp)
                st["solid_pieces"] = int((cvol > 0).sum())
                st["voids"] = int((cvol < 0).sum())
            problems = union_problems(st, vols, expected_pieces)
            attempts.append(
                {
                    "solver": used,
                    "ok": not problems,
                    "problems": problems,
                    "ms": round((time.perf_counter() - t1) * 1e3, 3),
                    "parts": st["parts"],
                    "closed_shells": st["closed_shells"],
                    "slivers_removed": slivers,
                    "voids": st.get("voids", 0),
                }
            )
            if not problems:
                break
        final = attempts[-1]
        if not final.get("ok"):
            why = "; ".join(
                f"{t['solver']}: " + ("; ".join(t["problems"]) if "problems" in t else t["skipped"])
                for t in attempts
            )
            raise OpError(
                protocol.BLENDER_ERROR,
                f"the union of {len(parts)} parts did not give one closed manifold ({why}); "
                "try join=false, fewer segments, smooth_iterations >= 1 or smaller radii",
                "join",
            )
        me = results.pop()
        fallback = None
        if len(attempts) > 1:
            fallback = f"{attempts[0]['solver']} failed the check ({'; '.join(attempts[0]['problems'])}): used EXACT"
        return me, {
            "solver_requested": solver,
            "solver_used": final["solver"],
            "fallback_reason": fallback,
            "attempts": attempts,
            "input_parts": len(parts),
            "input_vertices": n_verts,
            "parts_volume_sum": float(vols.sum()),
            "join_ms": round((time.perf_counter() - t0) * 1e3, 3),
        }
    finally:
        for o in objs:
            data = o.data
            bpy.data.objects.remove(o, do_unlink=True)
            bpy.data.meshes.remove(data)
        bpy.data.collections.remove(coll)
        bpy.data.meshes.remove(base)
        for me in results:
            bpy.data.meshes.remove(me)


def thick_graph(
    nodes: np.ndarray,
    edges: np.ndarray,
    parent: np.ndarray | None,
    radii: np.ndarray,
    *,
    pieces: str = "branch",
    segments: int = 12,
    smooth_iterations: int = 1,
    junctions: bool = True,
    junction_subdivisions: int = 2,
    extend: float = 0.5,
    join: bool = True,
    solver: str = "MANIFOLD",
    cap: int | None = None,
) -> tuple[MeshArrays | bpy.types.Mesh, dict[str, Any]]:
    """Tubes (and junction spheres) of a graph with node radii: the joined mesh (a new
    bpy Mesh) when join, else one MeshArrays of separate closed parts; and a report."""
    n = len(nodes)
    if pieces == "edge":
        branches = edge_pieces(nodes, edges, radii, parent)
    elif parent is not None:
        branches = tree_branches(nodes, parent, radii)
    else:
        branches = graph_branches(nodes, edges, radii)
    if pieces == "branch" and smooth_iterations:
        branches = [smooth_branch(b, smooth_iterations) for b in branches]
    deg = np.bincount(edges.ravel(), minlength=n)
    if pieces == "edge":
        jn = np.flatnonzero(deg >= 2)
    elif parent is not None:
        jn = np.flatnonzero(np.bincount(parent[parent >= 0], minlength=n) >= 2)
    else:
        jn = np.flatnonzero(deg >= 3)
    n_sph = len(jn) if junctions else 0
    sph_verts = 10 * 4**junction_subdivisions + 2
    checks.vertex_cap(sum(len(b.points) for b in branches) * segments + n_sph * sph_verts, cap)
    tubes = sweep_branches(branches, segments=segments, caps=True, extend=extend, max_vertices=cap)
    parts = list(tubes)
    if n_sph:
        # Each junction its own closed part (a batched union takes them one by one).
        parts += [
            primitives.icosphere(JUNCTION_SCALE * float(radii[j]), junction_subdivisions, nodes[j])
            for j in jn
        ]
    n_comp = components(n, edges)[0]
    report: dict[str, Any] = {
        "pieces": pieces,
        "branches": len(branches),
        "tubes": len(tubes),
        "junction_spheres": n_sph,
        "components": n_comp,
        "segments": segments,
        "smooth_iterations": smooth_iterations if pieces == "branch" else 0,
        "extend": extend,
        "joined": False,
    }
    if not join:
        return MeshArrays.concatenate(parts), report
    me, info = union_parts(parts, n_comp, solver)
    report.update(info, joined=True)
    return me, report


@operation("sweep_graph", mutating=True, args=SweepGraphArgs)
def sweep_graph(req: Request) -> dict[str, Any]:
    """Every branch of a graph object as a tube (Murray or uniform radii), optionally joined
    into one closed manifold mesh (checked)."""
    a: SweepGraphArgs = req.params
    cap = req.vertex_cap
    src = mesh_of(a.graph_object, "graph_object")
    nodes, edges, parent = read_graph(src)
    if len(edges) == 0:
        raise InvalidInput("graph_object", f"{src.name!r} has no edges: nothing to sweep")
    exponent = a.murray_exponent
    name = new_name(a.name, f"{src.name}_Tubes")
    mean_len = float(np.linalg.norm(nodes[edges[:, 1]] - nodes[edges[:, 0]], axis=1).mean())
    murray: dict[str, Any] = {"radius_mode": a.radius_mode}
    tree_parent = None
    if a.radius_mode == "murray":
        n_comp = components(len(nodes), edges)[0]
        rank = len(edges) - len(nodes) + n_comp
        if parent is None:
            if rank > 0:
                raise InvalidInput(
                    "graph_object",
                    f"{src.name!r} has cycles (cycle rank {rank}); Murray radii need a tree: "
                    "use radius_mode='uniform', or a tree (connect_points mode='mst', "
                    "space_colonization)",
                )
            rp = a.root_position
            parent = _forest_from_edges(
                nodes, edges, None if rp is None else np.asarray(rp, np.float64)
            )
            murray["parent_links"] = "from the edges, each tree rooted at its vertex " + (
                "nearest root_position" if rp is not None else "with the lowest z"
            )
        else:
            murray["parent_links"] = f"the {PARENT_ATTR} attribute"
        n_roots = int((parent < 0).sum())
        root_r = a.root_radii(n_roots)
        if root_r is not None:
            radii = murray_radii(parent, root_radius=root_r, exponent=exponent)
            murray["radius_source"] = "root_radius"
        else:
            leaf_r = a.leaf_radius
            if leaf_r is None:
                leaf_r = 0.2 * mean_len
                murray["radius_source"] = "default: leaves 0.2 x the mean edge length"
            else:
                murray["radius_source"] = "leaf_radius"
            radii = murray_radii(parent, leaf_radius=leaf_r, exponent=exponent)
        kids = np.bincount(parent[parent >= 0], minlength=len(nodes))
        forks = kids >= 2
        res = murray_residual(parent, radii, exponent)
        murray.update(
            murray_exponent=exponent,
            trees=n_roots,
            root_radii=radii[parent < 0].tolist(),
            leaf_radius_min=float(radii[kids == 0].min()),
            leaf_radius_max=float(radii[kids == 0].max()),
            bifurcations=int(forks.sum()),
            murray_residual_max=float(res[forks].max()) if forks.any() else 0.0,
        )
        tree_parent = parent
    else:
        r = a.radius
        if r is None:
            r = 0.1 * mean_len
            murray["radius_source"] = "default: 0.1 x the mean edge length"
            if not r > 0:
                raise InvalidInput("radius", "must be > 0 (the graph's edges have no length)")
        else:
            murray["radius_source"] = "radius"
        radii = np.full(len(nodes), r)
    murray.update(radius_min=float(radii.min()), radius_max=float(radii.max()))
    with renamed({"branches": "graph_object", "radii": "radius"}):
        made, report = thick_graph(
            nodes, edges, tree_parent, radii,
            pieces=a.pieces, segments=a.segments, smooth_iterations=a.smooth_iterations,
            junctions=a.junction_spheres, junction_subdivisions=a.junction_subdivisions,
            extend=a.extend, join=a.join, solver=a.solver, cap=cap,
        )  # fmt: skip
    if isinstance(made, MeshArrays):
        obj = create_object(name, made, recipe=req.recipe(), smooth=True)
    else:
        made.name = name
        obj = mesh_object(name, made, recipe=req.recipe(), smooth=True)
    out = object_report(obj)
    report.update(murray)
    report["graph_object"] = src.name
    out["sweep"] = report
    req.out_attachments["radii"] = radii.astype(np.float64)
    if tree_parent is not None:
        req.out_attachments["parent"] = tree_parent.astype(np.int64)
    req.out_attachments["nodes"] = nodes
    return out
