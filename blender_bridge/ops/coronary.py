"""build_coronary_tree: a coronary arterial tree on a heart, as one watertight mesh (metres).

The catalogue's hybrid workflow (Sez. 13, "the graph thinks, kinematics builds"), one stage
after the other, each checked:

1. Surface. The heart's OUTER surface: of the named mesh (e.g. build_heart's, whose inner
   cavity walls are separate closed shells), the closed component of largest enclosed volume;
   without a heart, an ellipsoid stand-in 0.13 m tall with semi-axes 43 x 31 x 65 mm (the
   build_heart shell's widest section 86 x 62 mm and height, Gray's Anatomy 42nd ed.: heart
   ~12 cm base to apex, 8-9 cm across, ~6 cm deep), added to the scene and named in the result.
   Frame (build_heart's): z from the apex (bottom of the bounding box) to the base, left heart
   on +x, front (anterior) on +y; the axis is the bounding box's vertical centre line.
2. Attractors: area-uniform points on that surface below ``attractor_max_height`` (the
   ventricles, below the AV groove), pushed outward along the face normal to the growth
   surface: ``surface_offset`` plus the largest radius (the left main's) outside the heart.
3. Trunks (kinematics): the main arteries as smooth paths through anatomical waypoints given
   as (azimuth, height fraction) in the heart frame (TRUNKS), each waypoint found by casting a
   ray from the axis to the surface; the path is a spline through them, resampled at the
   growth step and projected onto the growth surface. Left main from the left ostium to its
   bifurcation (length lm_length); LAD down the anterior interventricular groove to the apex;
   LCX along the left atrioventricular groove; RCA along the right AV groove to the crux,
   then down the posterior interventricular groove (posterior descending: a right-dominant
   heart, the common case).
4. Graph: space colonization (Runions et al. 2007, recipes.colonize) with trunk nodes every
   ``sprout_spacing`` as the roots (trunk_steps 0: roots only grow toward attractors), after
   removing the attractors the trunks already reach (within the kill distance), so side
   branches sprout from the trunks toward the tissue farther away; afterwards the trunk links
   are restored, every grown node is projected onto the growth surface and terminal twigs
   shorter than ``min_twig_length`` are pruned.
5. Radii: Murray's law (recipes.murray) from the leaves up in three trees (LAD, LCX, RCA)
   scaled to their proximal radii; the left main gets (r_LAD^n + r_LCX^n)^(1/n), so the law
   holds at every fork including the LM bifurcation. Then every node is moved along the
   surface normal to its own radius plus ``surface_offset`` from the heart's surface: each
   vessel lies ON the epicardium, its wall that gap clear of it, none inside the heart wall
   (a constant offset put the larger vessels' walls up to 0.8 mm into it: 4 % of the tree's
   vertices, measured). The result measures it on the mesh (``penetration``: every tree
   vertex's signed distance to the heart's outer surface along the nearest face's normal). Proximal lumen diameters (Dodge JT Jr,
   Brown BG, Bolson EL, Dodge HT, "Lumen diameter of normal human coronary arteries",
   Circulation 86(1):232-246, 1992): LM 4.5 +/- 0.5 mm, proximal LAD 3.7 +/- 0.4 mm, proximal
   LCX 3.4 +/- 0.5 mm and proximal RCA 3.9 +/- 0.6 mm in right-dominant hearts. With n = 3,
   LAD 3.7 and LCX 3.4 mm give an LM of 4.48 mm: Murray's law reproduces the measured LM.
6. Sweep and union (booleans.thick_graph): tubes along rotation-minimizing frames, junction
   spheres, one batched MANIFOLD union, checked closed manifold; the left tree (LM) and the
   right tree (RCA) are two closed shells of the one object unless their branches touch.
"""

from __future__ import annotations

import math
from typing import Any

import bpy
import numpy as np
from mathutils import Vector
from scipy.spatial import cKDTree

from recipes.colonize import space_colonization
from recipes.components import outer_shell
from recipes.coronary import attractors_on, compact, prune_twigs, trunk_path
from recipes.ellipsoid import ellipsoid
from recipes.errors import InvalidInput, ToolError
from recipes.graph_readback import PARENT_ATTR
from recipes.mesh import MeshArrays
from recipes.murray import murray_radii, murray_residual

from .. import protocol
from ..booleans import thick_graph
from ..bvh import nearest_on_surface, surface_tree
from ..contracts.coronary import CoronaryArgs
from ..dispatch import Request, operation
from ..meshes import create_object, mesh_object, read_mesh, write_point_attribute
from ..scene import mesh_of, new_name, object_report

SOURCES = [
    "Dodge JT Jr, Brown BG, Bolson EL, Dodge HT. Lumen diameter of normal human coronary "
    "arteries. Circulation 86(1):232-246, 1992 (LM 4.5, proximal LAD 3.7, LCX 3.4 and RCA "
    "3.9 mm in right-dominant hearts)",
    "Murray CD. The physiological principle of minimum work: I. The vascular system and the "
    "cost of blood volume. PNAS 12(3):207-214, 1926 (r_parent^3 = sum r_child^3)",
    "Runions A, Lane B, Prusinkiewicz P. Modeling trees with a space colonization algorithm. "
    "Eurographics Workshop on Natural Phenomena, 2007",
    "Wang W, Juttler B, Zheng D, Liu Y. Computation of rotation minimizing frames. ACM TOG "
    "27(1), 2008 (tube frames)",
    "Gray's Anatomy, 42nd ed.: heart ~12 cm base to apex, 8-9 cm across, ~6 cm deep (stand-in)",
]
#: Stand-in heart: the build_heart shell's widest section and height (m), apex at z = 0.
STAND_IN_SEMI_AXES = (0.043, 0.031, 0.065)
STAND_IN_CENTER = (0.0, 0.0, 0.065)
STAND_IN_NAME = "HeartStandIn"

#: Trunk waypoints: (azimuth deg from +x toward +y (anterior), height fraction from the apex).
#: Left main: left ostium to the bifurcation; LAD: anterior interventricular groove (the septum
#: lies between the LV on +x and the RV on -x) to the apex; LCX: left AV groove to the obtuse
#: margin; RCA: right AV groove to the crux, then the posterior interventricular groove.
LM_OSTIUM = (78.0, 0.78)
LM_TOWARD = (55.0, 0.66)
TRUNKS: dict[str, tuple[tuple[float, float], ...]] = {
    "LAD": ((96.0, 0.55), (99.0, 0.35), (97.0, 0.16), (90.0, 0.05)),
    "LCX": ((30.0, 0.63), (0.0, 0.62), (-30.0, 0.61), (-60.0, 0.60)),
    "RCA": (
        (112.0, 0.78),
        (135.0, 0.67),
        (180.0, 0.64),
        (225.0, 0.63),
        (258.0, 0.61),
        (262.0, 0.45),
        (263.0, 0.28),
    ),
}
REFERENCE = {
    "LAD": "Dodge 1992: proximal LAD 3.7 +/- 0.4 mm",
    "LCX": "Dodge 1992: proximal LCX 3.4 +/- 0.5 mm (right-dominant)",
    "RCA": "Dodge 1992: proximal RCA 3.9 +/- 0.6 mm (right-dominant)",
}
LM_REFERENCE_RADIUS = 0.00225  # Dodge 1992: LM 4.5 mm diameter


class Surface:
    """Nearest points, rays and the heart frame over the outer shell."""

    def __init__(self, mesh: MeshArrays, offset: float) -> None:
        self.mesh = mesh
        self.tree = surface_tree(mesh)
        v = mesh.vertices.astype(np.float64)
        self.lo, self.hi = v.min(axis=0), v.max(axis=0)
        self.height = float(self.hi[2] - self.lo[2])
        self.axis = 0.5 * (self.lo[:2] + self.hi[:2])
        self.offset = offset

    def z(self, h: float) -> float:
        return float(self.lo[2] + h * self.height)

    def project(self, pts: np.ndarray) -> np.ndarray:
        """Points moved to the surface, then offset outward along its normal."""
        q, n = nearest_on_surface(self.tree, np.asarray(pts, np.float64))
        return q + self.offset * n

    def distance(self, pts: np.ndarray) -> np.ndarray:
        q, _ = nearest_on_surface(self.tree, pts)
        return np.linalg.norm(pts - q, axis=1)

    def penetration(self, pts: np.ndarray) -> dict[str, Any]:
        """How far points (n, 3) lie inside the surface: signed distance along the nearest
        face's outward normal, negative inside."""
        q, n = nearest_on_surface(self.tree, np.asarray(pts, np.float64))
        sd = np.einsum("ij,ij->i", pts - q, n)
        inside = sd < 0
        return {
            "max_depth_mm": float(-sd.min() * 1e3),
            "vertices_inside": int(inside.sum()),
            "fraction_inside": float(inside.mean()),
            "vertices": len(pts),
        }

    def waypoint(self, azimuth_deg: float, h: float, field: str) -> np.ndarray:
        """The surface point seen from the axis at height fraction h in direction azimuth."""
        a = math.radians(azimuth_deg)
        origin = Vector((float(self.axis[0]), float(self.axis[1]), self.z(h)))
        d = Vector((math.cos(a), math.sin(a), 0.0))
        hit = self.tree.ray_cast(origin, d)
        if hit[0] is None:
            raise InvalidInput(
                field,
                f"no surface found from the axis at {h:.0%} of the height toward azimuth "
                f"{azimuth_deg:g} deg: is the heart upright (apex down, base up)?",
            )
        return np.array(hit[0])


def _stand_in(req: Request) -> bpy.types.Object:
    """The ellipsoid stand-in heart, with a recipe add_ellipsoid can rebuild."""
    return create_object(
        STAND_IN_NAME,
        ellipsoid(STAND_IN_CENTER, STAND_IN_SEMI_AXES, None, 4),
        recipe={
            "tool": "add_ellipsoid",
            "args": {
                "center": list(STAND_IN_CENTER),
                "semi_axes": list(STAND_IN_SEMI_AXES),
                "subdivisions": 4,
                "smooth": True,
                "name": STAND_IN_NAME,
            },
            "version": req.settings.version,
        },
        smooth=True,
    )


@operation("build_coronary_tree", mutating=True, args=CoronaryArgs)
def build_coronary_tree(req: Request) -> dict[str, Any]:
    """Attractors on the heart -> trunks -> space colonization -> Murray radii -> sweep ->
    one watertight mesh (module notes)."""
    a: CoronaryArgs = req.params
    cap = req.vertex_cap
    step, di, dk = a.step, a.influence_radius, a.kill_distance
    radius = a.radii
    exponent = a.murray_exponent
    name = new_name(a.name, "CoronaryTree")

    # 1. The surface.
    recipe = req.recipe()
    stand_in = a.heart is None
    if stand_in:
        heart_obj = _stand_in(req)
        shell = read_mesh(heart_obj)
        # A rebuild (edit_object) grows on this stand-in instead of adding another one.
        recipe = {**recipe, "args": {**recipe["args"], "heart": heart_obj.name}}
        heart_desc = (
            f"an ellipsoid stand-in {heart_obj.name!r} (no heart given): semi-axes "
            f"{[round(x * 1e3) for x in STAND_IN_SEMI_AXES]} mm, 0.13 m tall"
        )
    else:
        heart_obj = mesh_of(a.heart, "heart", need_faces=True)
        outer = outer_shell(read_mesh(heart_obj))
        if outer is None:
            raise InvalidInput("heart", "encloses no volume: the heart must be a closed surface")
        shell = outer
        heart_desc = f"the outer surface of {heart_obj.name!r}"
    # Grown on the surface offset by the largest radius (the left main's, by Murray's law);
    # each node goes to its own radius's distance once the radii are known (step 5).
    r_lm = (radius["LAD"] ** exponent + radius["LCX"] ** exponent) ** (1.0 / exponent)
    surf = Surface(shell, a.surface_offset + max(r_lm, *radius.values()))
    if not 0.03 <= surf.height <= 0.5:
        raise InvalidInput(
            "heart", f"is {surf.height:.3g} m tall; a heart in metres is ~0.1-0.15 m (0.03..0.5)"
        )

    # 2. Attractors; 3. trunks (the LCX starts one step after the bifurcation).
    att = attractors_on(
        surf.mesh, a.attractor_count, a.attractor_seed, surf.z(a.attractor_max_height),
        surf.offset,
    )  # fmt: skip
    lm_guess = trunk_path(
        surf.project, [surf.waypoint(*LM_TOWARD, "heart")], step, surf.waypoint(*LM_OSTIUM, "heart")
    )
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(lm_guess, axis=0), axis=1))])
    lm = lm_guess[: max(2, int(np.searchsorted(arc, a.lm_length)) + 1)]
    bif = lm[-1]

    def path(key: str, start: np.ndarray | None) -> np.ndarray:
        way = [surf.waypoint(az, h, "heart") for az, h in TRUNKS[key]]
        return trunk_path(surf.project, way, step, start)

    trunks = {"LAD": path("LAD", bif), "LCX": path("LCX", bif)[1:], "RCA": path("RCA", None)}
    order = ("LAD", "LCX", "RCA")
    roots = np.concatenate([trunks[k] for k in order])
    first = np.cumsum([0] + [len(trunks[k]) for k in order])
    n_trunk = int(first[-1])

    # 4. Side branches sprout from trunk nodes every sprout_spacing; attractors the trunks
    # already reach (within the kill distance) are gone; trunk links restored afterwards,
    # grown nodes projected onto the epicardium, twigs shorter than min_twig_length pruned.
    every = max(1, round(a.sprout_spacing / step))
    sprouts = np.concatenate([np.arange(first[i], first[i + 1])[::every] for i in range(3)])
    near, _ = cKDTree(roots).query(att, distance_upper_bound=dk)
    att_left = att[~np.isfinite(near)]
    if len(att_left) == 0:
        raise InvalidInput("kill_distance", "removes every attractor next to the trunks")

    def progress(it: int, total: int, n: int) -> bool:
        req.progress(it, total, f"side branches: {n:,} nodes")  # raises on a cancel
        return True  # go on

    res = space_colonization(
        att_left, roots[sprouts], directions=(0.0, 0.0, -1.0), step=step,
        influence_radius=di, kill_distance=dk, max_iterations=a.max_iterations, max_nodes=cap,
        trunk_steps=0,
        progress=progress,
    )  # fmt: skip
    n_s = len(sprouts)
    to_full = np.concatenate([sprouts, n_trunk + np.arange(len(res.nodes) - n_s)])
    nodes = np.vstack([roots, surf.project(res.nodes[n_s:])]) if len(res.nodes) > n_s else roots
    parent = np.full(len(nodes), -1, np.int64)
    artery = np.empty(len(nodes), np.int64)
    for i in range(len(order)):
        idx = np.arange(first[i], first[i + 1])
        parent[idx[1:]] = idx[:-1]
        artery[idx] = i
    grown = np.arange(n_s, len(res.nodes))
    parent[n_trunk:] = to_full[res.parent[grown]]
    artery[n_trunk:] = artery[sprouts[res.root[grown]]]
    keep = prune_twigs(nodes, parent, n_trunk, a.min_twig_length)
    pruned = int((~keep).sum())
    nodes, parent = compact(nodes, parent, keep)
    artery = artery[keep]
    # 5. Murray in three trees (LAD from the bifurcation, LCX, RCA) scaled to their radii;
    # the left main joins LAD and LCX, so Murray's law gives its radius.
    radii = murray_radii(parent, root_radius=[radius[k] for k in order], exponent=exponent)
    n0 = len(nodes)
    lm_idx = n0 + np.arange(len(lm) - 1)
    nodes = np.vstack([nodes, lm[:-1]])
    parent = np.concatenate([parent, np.r_[-1, lm_idx[:-1]]])
    b_idx, lcx0 = int(first[0]), int(first[1])
    parent[b_idx] = lm_idx[-1]
    parent[lcx0] = b_idx
    radii = np.concatenate([radii, np.full(len(lm_idx), r_lm)])
    radii[b_idx] = r_lm
    artery = np.concatenate([artery, np.zeros(len(lm_idx), np.int64)])
    # Each node its radius plus surface_offset outside the surface: no wall inside the heart.
    q, nrm = nearest_on_surface(surf.tree, nodes)
    nodes = q + (radii + a.surface_offset)[:, None] * nrm
    lm = np.vstack([nodes[lm_idx], nodes[b_idx]])
    bif = lm[-1]
    trunks = {k: nodes[first[i] : first[i + 1]] for i, k in enumerate(order)}

    # 6. Sweep and union: one closed manifold mesh.
    child = np.flatnonzero(parent >= 0)
    edges = np.stack([parent[child], child], axis=1)
    made, sweep = thick_graph(
        nodes, edges, parent, radii, pieces="branch", segments=a.segments,
        smooth_iterations=a.smooth_iterations, junctions=a.junction_spheres,
        junction_subdivisions=2, extend=0.5, join=True, solver="MANIFOLD", cap=cap,
    )  # fmt: skip
    if not isinstance(made, bpy.types.Mesh):
        raise ToolError(None, "the coronary tree was not joined", protocol.INTERNAL)
    made.name = name
    obj = mesh_object(name, made, recipe=recipe, smooth=True)
    kids = np.bincount(parent[parent >= 0], minlength=len(nodes))
    forks = kids >= 2
    resid = murray_residual(parent, radii, exponent)
    sweep.update(
        radius_mode="murray",
        radius_source="lad_radius, lcx_radius, rca_radius (Dodge 1992); left main by Murray",
        radius_min=float(radii.min()),
        radius_max=float(radii.max()),
        parent_links="trunks + space colonization",
        murray_exponent=exponent,
        trees=int((parent < 0).sum()),
        root_radii=radii[parent < 0].tolist(),
        leaf_radius_min=float(radii[kids == 0].min()),
        leaf_radius_max=float(radii[kids == 0].max()),
        bifurcations=int(forks.sum()),
        murray_residual_max=float(resid[forks].max()) if forks.any() else 0.0,
        graph_object="(not kept)",
    )
    graph_name = None
    if a.keep_graph:
        g = create_object(f"{name}_Graph", MeshArrays(vertices=nodes, edges=edges))
        write_point_attribute(g.data, PARENT_ATTR, parent.astype(np.int32))
        write_point_attribute(g.data, "bp_radius", radii.astype(np.float32))
        write_point_attribute(g.data, "bp_artery", artery.astype(np.int32))
        graph_name = sweep["graph_object"] = g.name

    seg_len = np.zeros(len(nodes))
    seg_len[child] = np.linalg.norm(nodes[child] - nodes[parent[child]], axis=1)
    arteries = []
    for i, k in enumerate(order):
        mine = artery == i
        mine[n0:] = False  # the left main is reported on its own
        arteries.append(
            {
                "name": k,
                "ostium": (trunks["RCA"][0] if k == "RCA" else lm[0]).tolist(),
                "proximal_radius_m": radius[k],
                "reference": REFERENCE[k],
                "trunk_nodes": len(trunks[k]),
                "nodes": int(mine.sum()),
                "branches": int((mine & forks).sum()) + 1,
                "length_m": float(seg_len[mine].sum()),
                "leaves": int((mine & (kids == 0)).sum()),
            }
        )
    d = surf.distance(nodes) * 1e3
    pen = surf.penetration(read_mesh(obj).vertices)
    out = object_report(obj)
    out["coronary"] = {
        "heart": heart_desc,
        "stand_in": stand_in,
        "heart_frame": {
            "apex_z": float(surf.lo[2]),
            "base_z": float(surf.hi[2]),
            "height_m": surf.height,
            "axis_xy": surf.axis.tolist(),
            "convention": "z apex -> base, left heart +x, anterior +y (build_heart's)",
            "lm_ostium": lm[0].tolist(),
            "lm_bifurcation": bif.tolist(),
            "lm_length_m": float(np.linalg.norm(np.diff(lm, axis=0), axis=1).sum()),
            "rca_ostium": trunks["RCA"][0].tolist(),
            "attractors": len(att),
        },
        "arteries": arteries,
        "lm_radius_m": float(r_lm),
        "lm_reference_radius_m": LM_REFERENCE_RADIUS,
        "colonization": {
            **res.stats,
            "trunk_nodes": n_trunk,
            "sprouts": n_s,
            "attractors_near_trunks": int(len(att) - len(att_left)),
            "twig_nodes_pruned": pruned,
        },
        "sweep": sweep,
        "graph_object": graph_name,
        "sources": SOURCES,
        "surface_distance_mm": {
            "min": float(d.min()),
            "median": float(np.median(d)),
            "max": float(d.max()),
        },
        "penetration": pen,
    }
    return out
