"""build_heart: the catalogue's four-chamber heart in one call, checked (units: metres).

The technique: server/catalogue/techniques/anatomical-heart.toml (tables: recipes/heart.py).

Order (the catalogue's REGOLE QUALITÀ 2, server/guidance.py QUALITY_RULES: mesh base -> SubSurf (apply) -> Boolean -> materials):

1. the shell: recipes.loft.build_shell through recipes.heart.HEART_SHELL_PROFILE (metres,
   unit=1, closed and capped), z from the apex (0) to the base (height);
2. Catmull-Clark subdivision applied (in_place.subdivided_mesh) BEFORE any boolean;
3. the chambers' placement checked on that subdivided shell (recipes.heart.chambers_inside:
   inside by winding number, wall = distance to the outer surface; chamber_overlaps: septa):
   with strict, a chamber that breaks through the outer wall or two chambers that meet are
   refused before anything is carved;
4. the four chambers (LV, RV, LA, RA) carved one after the other as cavities (booleans.carve:
   each checked, bp_cavity ids 1..4 in that order), the endocardium material carried onto
   their walls;
5. the result must be ONE watertight object with 1 + 4 closed shells (the outer surface and
   the four cavity walls): with strict, anything else is an error and nothing is left.

Walls and septa are certified lower bounds (recipes.heart.surface_minimum, ellipsoid_gap): never
above the true thinnest wall. Anatomical sources: recipes/heart.py (Lang et al., ASE/EACVI
chamber quantification, J Am Soc Echocardiogr 28(1), 2015; Gray's Anatomy, 42nd ed.); the
adult preset's reference tables: docs/anatomy.md.
"""

from __future__ import annotations

from typing import Any

import bpy
import numpy as np

from recipes import checks
from recipes.errors import InvalidInput, ToolError
from recipes.heart import (
    MATERIALS,
    MIN_WALL,
    chamber_overlaps,
    chambers_inside,
    heart_preset,
)
from recipes.loft import build_shell
from recipes.measure import mesh_stats
from recipes.mesh import MeshArrays
from recipes.meshops import triangulate
from recipes.subdivision import subdivision_cap

from .. import protocol
from ..booleans import carve, cavity_ids, ellipsoid_cutter
from ..contracts.cavity import rgba
from ..contracts.heart import BuildHeartArgs
from ..dispatch import Request, operation
from ..in_place import subdivided_mesh, swap_mesh
from ..materials import ensure_material, material_names
from ..meshes import create_object, material_indices, mesh_arrays
from ..scene import new_name, remove_object_and_mesh

SOURCES = [
    "Lang RM et al., Recommendations for Cardiac Chamber Quantification by Echocardiography "
    "in Adults (ASE/EACVI), J Am Soc Echocardiogr 28(1):1-39, 2015",
    "Gray's Anatomy, 42nd ed., the heart (size ~12 x 8-9 x 6 cm, wall thicknesses)",
    "catalogue: LOFT DA PROFILI (HEART_FRAMES), BOOLEAN PER CAVITA' INTERNE (add_cavity)",
    "adult preset: Hudsmith LE et al., Normal human left and right ventricular and left atrial "
    "dimensions using SSFP MRI, J Cardiovasc Magn Reson 7:775-782, 2005 (docs/anatomy.md)",
]
CHAMBER_NAMES = {
    "LV": "left ventricle",
    "RV": "right ventricle",
    "LA": "left atrium",
    "RA": "right atrium",
}
IDENTITY = np.eye(4).tolist()


def chamber_walls(
    shell: MeshArrays, chambers: dict[str, Any], subdivisions: int = 3
) -> dict[str, dict[str, Any]]:
    """recipes.heart.chambers_inside's report, measured with Blender's BVH tree: the signed
    distance from a point to the closed outer shell is the exact distance to the closest
    point (BVHTree.find_nearest), signed by the side of the closest face (outward normal:
    positive inside). O(P log F) instead of the winding number's O(P F), which took 12 s for
    the subdivided heart; tests check both agree. The wall is recipes.heart.surface_minimum's
    certified lower bound of that 1-Lipschitz function over the chamber's analytic surface
    (branch and bound from 642 samples at subdivisions 3): never above the true thinnest
    wall, at most recipes.heart.WALL_TOLERANCE below the thinnest wall found."""
    from mathutils import Vector
    from mathutils.bvhtree import BVHTree

    F, _ = triangulate(shell)
    tree = BVHTree.FromPolygons(shell.vertices.astype(np.float64).tolist(), F.tolist())

    def signed(P: np.ndarray) -> np.ndarray:
        out = np.empty(len(P))
        for i, p in enumerate(P):
            loc, nrm, _idx, dist = tree.find_nearest(Vector(p))
            side = (np.asarray(loc) - p) @ np.asarray(nrm)
            out[i] = dist if side >= 0 else -dist
        return out

    return chambers_inside(shell, chambers, subdivisions=subdivisions, signed_distance=signed)


def _rgba_list(color: object) -> list[float]:
    """A recipes.heart.MATERIALS colour (an RGBA tuple; that dict types its values as object)
    as a list."""
    assert isinstance(color, tuple)
    return list(color)


def _field(name: str, key: str = "center") -> str:
    return f"{name.lower()}_{key}"


@operation("build_heart", mutating=True, args=BuildHeartArgs)
def build_heart(req: Request) -> dict[str, Any]:
    """Shell, subdivision, four checked cavities, two materials: one manifold object."""
    a: BuildHeartArgs = req.params
    levels, solver, csub, strict, smooth = (
        a.subdivision_levels, a.solver, a.cutter_subdivisions, a.strict, a.smooth
    )  # fmt: skip
    name = new_name(a.name, "Heart")
    try:
        base = heart_preset(a.preset)
        spec = base.with_overrides(
            total_height=base.total_height if a.height is None else a.height,
            segments=a.segments,
            chambers=a.chambers(),
        )
    except InvalidInput as exc:  # chambers.LV.center -> lv_center (the tool's own field)
        parts = exc.field.split(".")
        if len(parts) >= 3 and parts[0] == "chambers":
            raise InvalidInput(_field(parts[1], parts[2]) + exc.field[len(".".join(parts[:3])) :],
                               exc.message) from None  # fmt: skip
        raise
    cap = req.vertex_cap
    shell = build_shell(spec.profile, total_height=spec.total_height, unit=1.0,
                        segments=spec.segments, max_vertices=cap)  # fmt: skip
    n_pred = subdivision_cap(shell, levels, cap, "subdivision_levels")["vertices"]
    checks.vertex_cap(n_pred + len(spec.chambers) * (10 * 4**csub + 2), cap)

    # Checked: build (every new datablock is rolled back if a later step fails).
    myo = ensure_material("myocardium", rgba(a.myocardium_color))[0]
    endo = ensure_material("endocardium", rgba(a.endocardium_color))[0]
    obj = create_object(name, shell, recipe=req.recipe(), smooth=smooth, materials=[myo, endo])
    cur = subdivided_mesh(obj.data, IDENTITY, levels) if levels else obj.data.copy()
    outer = mesh_arrays(cur)
    outer_stats = mesh_stats(outer)
    if not outer_stats["watertight"]:
        raise ToolError(None, "the subdivided shell is not watertight", protocol.INTERNAL)
    inside = chamber_walls(outer, spec.chambers)
    gaps = chamber_overlaps(spec.chambers, subdivisions=3)
    warnings = []
    for nm, res in inside.items():
        if not res["inside"]:
            msg = (
                f"the {CHAMBER_NAMES.get(nm, nm)} ({nm}) breaks through the outer wall: "
                f"{res['outside_fraction']:.0%} of its surface lies outside the shell "
                f"(deepest {-res['min_wall_m'] * 1e3:.1f} mm, near {np.round(res['thinnest_at'], 4).tolist()})"
            )
            if strict:
                raise InvalidInput(_field(nm), msg + "; move or shrink it, or strict=false")
            warnings.append(msg)
        elif not res["ok"]:
            warnings.append(
                f"{nm} wall {res['min_wall_m'] * 1e3:.1f} mm is thinner than the plausible "
                f"{res['min_wall_required_m'] * 1e3:.1f} mm"
            )
    for pair, g in gaps.items():
        if g["intersect"]:
            msg = f"chambers {pair} overlap: the boolean would merge the two cavities"
            if strict:
                second = pair.split("-")[1]
                raise InvalidInput(_field(second), msg + "; move or shrink one, or strict=false")
            warnings.append(msg)

    reports: dict[str, dict[str, Any]] = {}
    st = outer_stats
    for nm, ch in spec.chambers.items():
        cutter = ellipsoid_cutter(ch.center, ch.semi_axes, ch.rotation, csub, f"_bp_cut_{nm}")
        try:
            new, rep, st = carve(
                cur, IDENTITY, cutter, solver, endo, 0.02, _field(nm), smooth, before=st
            )
        finally:
            remove_object_and_mesh(cutter)
        bpy.data.meshes.remove(cur)
        cur = new
        reports[nm] = rep
    swap_mesh(obj, cur)

    n_ch = len(spec.chambers)
    ok = st["watertight"] and st["closed_shells"] == 1 + n_ch and st["parts"] == 1 + n_ch
    if not ok and strict:
        raise ToolError(
            None,
            f"the heart came out with {st['closed_shells']} closed shells and {st['parts']} "
            f"parts (watertight {st['watertight']}); expected {1 + n_ch}: the outer surface and "
            f"{n_ch} enclosed cavities. Verdicts: "
            + ", ".join(f"{k}: {r['verdict']}" for k, r in reports.items()),
            protocol.INVALID_INPUT,
        )
    ids = cavity_ids(obj.data)
    mi = material_indices(obj.data)
    walls_on_endo = bool((mi[ids > 0] == 1).all())
    chambers = {}
    for nm, ch in spec.chambers.items():
        rep, ins = reports[nm], inside[nm]
        chambers[nm] = {
            "name": CHAMBER_NAMES.get(nm, nm),
            "cavity_id": rep["cavity_id"],
            "center_m": list(ch.center),
            "semi_axes_m": list(ch.semi_axes),
            "volume_ml": round(ins["volume_ml"], 3),
            "carved_volume_ml": round((rep["volume_drop"] or 0.0) * 1e6, 3),
            "cutter_volume_ml": round(rep["expected_drop"] * 1e6, 3),
            "verdict": rep["verdict"],
            "enclosed": rep["enclosed"],
            "inside": ins["inside"],
            "min_wall_mm": round(ins["min_wall_m"] * 1e3, 2),
            "min_wall_required_mm": round(MIN_WALL.get(nm, 0.002) * 1e3, 2),
            "wall_ok": ins["ok"],
            "thinnest_at_m": [round(x, 5) for x in ins["thinnest_at"]],
            "wall_faces": int((ids == rep["cavity_id"]).sum()),
            "solver_used": rep["solver_used"],
        }
    # The object sits at the origin with no modifiers: st (world space) is its report.
    out = {"name": obj.name, "type": obj.type, "stats": st, "materials": material_names(obj.data)}
    out["heart"] = {
        "preset": a.preset,
        "units": "metres (1 Blender unit = 1 m); volumes in ml (1 ml = 1e-6 m^3)",
        "height_m": spec.total_height,
        "subdivision_levels": levels,
        "solver": solver,
        "closed_shells": st["closed_shells"],
        "parts": st["parts"],
        "inner_cavities": st["closed_shells"] - 1,
        "expected_shells": 1 + n_ch,
        "one_manifold_object": bool(ok),
        "shell_volume_ml": round(outer_stats["volume"] * 1e6, 3),
        "myocardium_volume_ml": round((st["volume"] or 0.0) * 1e6, 3),
        "chambers": chambers,
        "septa_mm": {p: round(g["gap_m"] * 1e3, 2) for p, g in gaps.items()},
        "materials": {
            "myocardium": int((mi == 0).sum()),
            "endocardium": int((mi == 1).sum()),
        },
        "material_colors": {k: _rgba_list(v["color"]) for k, v in MATERIALS.items()},
        "cavity_walls_on_endocardium": walls_on_endo,
        "warnings": warnings,
        "sources": SOURCES,
    }
    return out
