"""Kinematic tools: loft shells, helices, grown paths, vertebral columns, catalogue presets.

Every operation validates its whole input first (the recipes raise InvalidInput naming the
field) and only then creates anything; all of them are mutating operations, so a failure part
way (a Blender refusal, the vertex cap) is rolled back by the dispatch transaction and the
scene is left as it was.

Paths (a grown centre line, helix strands, the column's centre line) become curve objects with
one POLY spline (meshes.create_curve_object) and are reported with recipes.paths.path_stats:
length, point count, Menger curvature min / max / mean (1/m), largest turn. Tubes along a path
are laid out by the same Geometry Nodes tube builder as build_vessel (meshes.tube_mesh), on
rotation-minimizing frames of the path's points, so a path's tube equals
build_vessel(spine_object=<the path>) with the same radius and segments.

Operations: build_shell, build_helix, grow_path, build_vertebral_column, run_preset, and the
read-only curve_points (a curve's world-space points as an attachment, with its statistics).
"""

from __future__ import annotations

import math
from typing import Any

import bpy
import numpy as np
from mathutils import Matrix

from recipes import checks, sections
from recipes.errors import InvalidInput
from recipes.frames import Frames, rotation_minimizing_frames
from recipes.helix import HELIX_PRESETS, base_pair_rungs, helix_model, helix_strands
from recipes.loft import HEART_PROFILE, HEART_SOURCE, HEART_TOTAL_HEIGHT_CM, build_shell
from recipes.mesh import MeshArrays
from recipes.paths import path_stats
from recipes.presets import coronary_lad, dna_three_lines
from recipes.propagate import (
    any_perpendicular,
    constant_step_helix,
    noise_angles,
    propagate,
)
from recipes.tropism import MAX_INFLUENCES, grow_tropism
from recipes.vertebrae import LUMBAR_PRESET, vertebral_chain
from recipes.waypoints import bend_radius, state_machine_path

from ..dispatch import Request, operation
from ..materials import ensure_material
from ..meshes import create_curve_object, create_object, mesh_object, read_curve_points, tube_mesh
from ..scene import new_name, object_named, object_report
from .vessel import max_vertices

PROFILE_KEYS = ("z_norm", "rx", "ry", "offset_x", "bump_start_deg", "bump_end_deg", "bump_k")
MAX_PATH_POINTS = 1_000_000

HELIX_COLORS = {
    "strand_1": (0.80, 0.30, 0.22, 1.0),
    "strand_2": (0.22, 0.42, 0.80, 1.0),
    "strand_3": (0.28, 0.65, 0.32, 1.0),
    "rungs": (0.85, 0.78, 0.40, 1.0),
}
BONE_COLOR = (0.89, 0.85, 0.76, 1.0)
ARTERY_COLOR = (0.70, 0.08, 0.08, 1.0)


# -- shared helpers ---------------------------------------------------------------------------


def _flag(value: Any, field: str, default: bool) -> bool:
    if value is None:
        return default
    if not isinstance(value, bool):
        raise InvalidInput(field, f"must be true or false, got {value!r}")
    return value


def _vec3(value: Any, field: str, default: Any = None, nonzero: bool = False) -> np.ndarray:
    if value is None:
        if default is None:
            raise InvalidInput(field, "is required")
        value = default
    arr = checks.points([value], field, 1)
    if arr.shape != (1, 3):
        raise InvalidInput(field, "must be 3 numbers [x, y, z]")
    v = arr[0]
    if nonzero and float(np.linalg.norm(v)) < 1e-12:
        raise InvalidInput(field, "must be a non-zero vector")
    return v


def path_report(obj: bpy.types.Object | None, points: np.ndarray, closed: bool) -> dict:
    """A path's record: its curve's name (None when not stored) and path_stats."""
    return {
        "name": obj.name if obj is not None else None,
        "type": "CURVE",
        "closed": bool(closed),
        "stats": path_stats(points, closed),
    }


def frames_summary(frames: Frames) -> dict[str, Any]:
    """What an agent needs of a frame chain: its ends and how orthonormal it is."""
    t, n, b = frames.tangents, frames.normals, frames.binormals
    err = max(
        float(np.abs(np.einsum("ij,ij->i", t, n)).max()),
        float(np.abs(np.einsum("ij,ij->i", t, b)).max()),
        float(np.abs(np.einsum("ij,ij->i", n, b)).max()),
        float(np.abs(np.linalg.norm(t, axis=1) - 1.0).max()),
        float(np.abs(np.linalg.norm(n, axis=1) - 1.0).max()),
    )

    def frame(i: int) -> dict[str, list[float]]:
        return {
            "position": frames.points[i].tolist(),
            "tangent": t[i].tolist(),
            "normal": n[i].tolist(),
            "binormal": b[i].tolist(),
        }

    return {
        "count": len(frames.points),
        "first": frame(0),
        "last": frame(-1),
        "max_orthonormality_error": err,
    }


def _tube(
    name: str,
    points: np.ndarray,
    radius: float | np.ndarray,
    segments: int,
    caps: bool,
    recipe: dict[str, Any],
    tangent_mode: str = "spline",
    materials: list[bpy.types.Material] | None = None,
) -> bpy.types.Object:
    """A capped tube along points by the Geometry Nodes builder (as build_vessel's default)."""
    section = sections.circle(segments)
    frames = rotation_minimizing_frames(points, tangent_mode=tangent_mode)
    r = checks.positive_array(radius, "radius", len(points))
    me = tube_mesh(
        name, frames.points, frames.normals, frames.binormals, r, r, section, False, caps
    )
    for mat in materials or []:
        me.materials.append(mat)
    return mesh_object(name, me, recipe=recipe, smooth=True)


# -- build_shell -------------------------------------------------------------------------------


def _profile_rows(value: Any) -> list[list[float]]:
    """Rows from a list of {z_norm, rx, ry, ...} objects (missing bump keys: 0) or of 7-number
    lists; the recipe checks the numbers."""
    if value is None:
        return [list(r) for r in HEART_PROFILE]
    if not isinstance(value, list):
        raise InvalidInput("profiles", "must be a list of profile rows")
    rows = []
    for i, row in enumerate(value):
        if isinstance(row, dict):
            unknown = sorted(set(row) - set(PROFILE_KEYS))
            if unknown:
                raise InvalidInput(f"profiles[{i}]", f"unknown keys {unknown}")
            for key in ("z_norm", "rx", "ry"):
                if row.get(key) is None:
                    raise InvalidInput(f"profiles[{i}].{key}", "is required")
            rows.append([row.get(k) if row.get(k) is not None else 0.0 for k in PROFILE_KEYS])
        elif isinstance(row, (list, tuple)):
            rows.append(list(row))
        else:
            raise InvalidInput(f"profiles[{i}]", "must be an object {z_norm, rx, ry, ...}")
    return rows


def _is_heart(rows: list[list[float]]) -> bool:
    try:
        return np.array_equal(np.asarray(rows, dtype=np.float64), np.asarray(HEART_PROFILE))
    except (TypeError, ValueError):
        return False


@operation("build_shell", mutating=True)
def build_shell_op(req: Request) -> dict[str, Any]:
    """Loft a closed shell through a table of elliptic profiles (recipes.loft.build_shell)."""
    a = req.args
    rows = _profile_rows(a.get("profiles"))
    height = a.get("total_height", HEART_TOTAL_HEIGHT_CM)
    unit = a.get("unit", 0.1)
    mesh = build_shell(
        rows,
        total_height=height,
        unit=unit,
        segments=a.get("segments", 32),
        rings_between=a.get("rings_between", 8),
        cap_apex=_flag(a.get("cap_apex"), "cap_apex", True),
        cap_base=_flag(a.get("cap_base"), "cap_base", True),
        apex_tolerance=a.get("apex_tolerance", 1e-3),
        max_vertices=max_vertices(req),
    )
    base = _vec3(a.get("base"), "base", (0.0, 0.0, 0.0))
    mesh.vertices = (mesh.vertices.astype(np.float64) + base).astype(np.float32)
    name = new_name(a.get("name"), "Shell")
    obj = create_object(
        name, mesh, recipe=req.recipe(), smooth=_flag(a.get("smooth"), "smooth", True)
    )
    out = object_report(obj)
    out.update(
        rings=len(rows) + (len(rows) - 1) * int(a.get("rings_between", 8)),
        height=float(height) * float(unit),
        source=HEART_SOURCE if _is_heart(rows) else None,
    )
    return out


# -- build_helix -------------------------------------------------------------------------------


def _rotate_z(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    out = v.astype(np.float64).copy()
    out[:, 0] = c * v[:, 0] - s * v[:, 1]
    out[:, 1] = s * v[:, 0] + c * v[:, 1]
    return out


def helix_parameters(a: dict[str, Any]) -> dict[str, Any]:
    """The helix's numbers: a preset's, with any explicit value taking its place."""
    preset = a.get("preset", "b_dna")
    if preset in (None, "custom"):
        p = None
        for key in ("rise", "twist_deg", "radius"):
            if a.get(key) is None:
                raise InvalidInput(key, "is required without a preset (preset='custom')")
    elif preset in HELIX_PRESETS:
        p = HELIX_PRESETS[preset]
    else:
        raise InvalidInput(
            "preset", f"must be one of {sorted(HELIX_PRESETS)} or 'custom', got {preset!r}"
        )

    def pick(key: str, default: Any) -> Any:
        return a.get(key) if a.get(key) is not None else default

    rise = checks.number(pick("rise", p.rise if p else None), "rise")
    twist_deg = checks.number(
        pick("twist_deg", math.degrees(p.twist) if p else None), "twist_deg", -360.0, 360.0
    )
    radius = checks.number(pick("radius", p.radius if p else None), "radius", 0.0, lo_open=True)
    strands = checks.integer(pick("strands", p.strands if p else 1), "strands", 1, 3)
    twist = math.radians(twist_deg)
    return {
        "preset": preset if p else "custom",
        "rise": rise,
        "twist_deg": twist_deg,
        "radius": radius,
        "strands": strands,
        "pitch": abs(2.0 * math.pi * rise / twist) if twist else None,  # JSON has no inf
        "units_per_turn": abs(360.0 / twist_deg) if twist_deg else None,
        "source": p.source if p else "explicit parameters",
    }


@operation("build_helix", mutating=True)
def build_helix_op(req: Request) -> dict[str, Any]:
    """Strands of a helix (DNA, collagen, springs) as tubes and/or curves, with base-pair rungs."""
    a = req.args
    par = helix_parameters(a)
    steps = checks.integer(a.get("steps", 20), "steps", 2, MAX_PATH_POINTS)
    phase = math.radians(checks.number(a.get("phase_deg", 0.0), "phase_deg"))
    scale = checks.number(a.get("scale", 1.0), "scale", 0.0, lo_open=True)
    k = par["strands"]
    rungs = _flag(a.get("rungs"), "rungs", k == 2)
    sweep_tubes = _flag(a.get("sweep"), "sweep", True)
    centerlines = _flag(a.get("centerlines"), "centerlines", not sweep_tubes)
    separate = _flag(a.get("separate_objects"), "separate_objects", False)
    strand_radius = checks.number(a.get("strand_radius", 0.08), "strand_radius", 0.0, lo_open=True)
    name = new_name(a.get("name"), "Helix")
    twist = math.radians(par["twist_deg"])
    strands = helix_strands(steps, par["rise"], twist, par["radius"], k)
    base = _vec3(a.get("base"), "base", (0.0, 0.0, 0.0))
    pts = _rotate_z(strands.reshape(-1, 3), phase).reshape(k, steps, 3) * scale + base
    if rungs and k != 2:
        raise InvalidInput("rungs", f"rungs pair two strands; got strands={k}")
    strand_segments = checks.integer(a.get("strand_segments", 8), "strand_segments", 3, 512)
    rung_segments = checks.integer(a.get("rung_segments", 8), "rung_segments", 3, 512)
    checks.vertex_cap(
        (k * steps * strand_segments if sweep_tubes else 0)
        + (2 * steps * rung_segments if rungs else 0),
        max_vertices(req),
    )
    parts: dict[str, MeshArrays] = {}
    if sweep_tubes:
        parts = helix_model(
            steps=steps,
            rise=par["rise"],
            twist=twist,
            radius=par["radius"],
            strands=k,
            strand_radius=strand_radius,
            strand_segments=strand_segments,
            rungs=False,
            scale=scale,
        )
        for part in parts.values():  # helix_model grows at phase 0 from the origin
            part.vertices = (_rotate_z(part.vertices, phase) + base).astype(np.float32)
    if rungs:  # between the placed strands: centred on each pair, along it (helix_model's way)
        rr = a.get("rung_radius")
        rr = (
            0.6 * strand_radius
            if rr is None
            else checks.number(rr, "rung_radius", 0.0, lo_open=True)
        )
        parts["rungs"] = base_pair_rungs(pts[0], pts[1], rr * scale, rung_segments)
    recipe = req.recipe()
    objects = []
    if parts:
        mats = {
            key: ensure_material(f"Helix_{key.title()}", fallback=HELIX_COLORS[key])[0]
            for key in parts
        }
        if separate:
            for key, mesh in parts.items():
                objects.append(
                    create_object(
                        f"{name}_{key}", mesh, recipe=recipe, smooth=True, materials=[mats[key]]
                    )
                )
        else:
            keys = list(parts)
            for i, key in enumerate(keys):
                parts[key].material_indices = np.full(len(parts[key].face_sizes), i, np.int32)
            joined = MeshArrays.concatenate([parts[key] for key in keys])
            objects.append(
                create_object(
                    name, joined, recipe=recipe, smooth=True, materials=[mats[x] for x in keys]
                )
            )
    paths = []
    for j in range(k):
        curve = None
        if centerlines:
            suffix = "_path" if sweep_tubes else ""
            curve = create_curve_object(f"{name}_strand_{j + 1}{suffix}", pts[j], recipe=recipe)
        paths.append(path_report(curve, pts[j], False))
    return {
        "objects": [object_report(o) for o in objects],
        "paths": paths,
        "parameters": {**par, "steps": steps, "phase_deg": math.degrees(phase), "scale": scale},
    }


# -- grow_path ---------------------------------------------------------------------------------


def _start_matrix(start: np.ndarray, direction: np.ndarray, normal: Any) -> np.ndarray:
    """Rigid 4x4 with columns X = normal (projected), Y = Z x X, Z = direction, at start."""
    z = direction / np.linalg.norm(direction)
    if normal is None:
        x = any_perpendicular(z[None, :])[0]
    else:
        x = _vec3(normal, "initial_normal")
        x = x - float(np.dot(x, z)) * z
        if float(np.linalg.norm(x)) < 1e-9:
            raise InvalidInput("initial_normal", "must not be parallel to direction")
    x = x / np.linalg.norm(x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, np.cross(z, x), z, start
    return m


def _angles(a: dict[str, Any], key: str, steps: int, seed_offset: int) -> np.ndarray:
    """Per-step angles (radians): the table (degrees) or the constant, plus the noise."""
    table = a.get(f"{key}_table_deg")
    if table is not None:
        arr = np.asarray(table, dtype=np.float64) if isinstance(table, list) else None
        if arr is None or arr.ndim != 1:
            raise InvalidInput(f"{key}_table_deg", "must be a list of angles in degrees")
        if len(arr) != steps:
            raise InvalidInput(
                f"{key}_table_deg", f"needs one angle per step ({steps}), got {len(arr)}"
            )
        bad = ~np.isfinite(arr)
        if bad.any():
            raise InvalidInput(f"{key}_table_deg[{int(np.argmax(bad))}]", "must be finite")
        out = np.radians(arr)
    else:
        out = np.full(steps, math.radians(checks.number(a.get(f"{key}_deg", 0.0), f"{key}_deg")))
    amp = checks.number(a.get("noise_amplitude_deg", 0.0), "noise_amplitude_deg", 0.0, 180.0)
    if amp > 0:
        seed = checks.integer(a.get("seed", 0), "seed", 0, 2**62)
        freq = checks.number(a.get("noise_frequency", 0.1), "noise_frequency", 0.0, lo_open=True)
        out = out + noise_angles(steps, math.radians(amp), freq, seed + seed_offset)
    return out


def _grow_propagate(a: dict[str, Any], start: np.ndarray, direction: np.ndarray) -> dict:
    steps = checks.integer(a.get("steps", 100), "steps", 1, MAX_PATH_POINTS - 1)
    d = checks.number(a.get("step_length", 0.01), "step_length", 0.0, lo_open=True)
    alpha = _angles(a, "alpha", steps, 0)
    beta = _angles(a, "beta", steps, 1)
    m0 = _start_matrix(start, direction, a.get("initial_normal"))
    prop = propagate(steps, d, alpha, beta, start=m0)
    mats = prop.matrices
    frames = Frames(
        points=prop.positions,
        tangents=mats[:, :3, 2],
        normals=mats[:, :3, 0],
        binormals=mats[:, :3, 1],
    )
    closed_form = None
    constant = (
        a.get("alpha_table_deg") is None
        and a.get("beta_table_deg") is None
        and not a.get("noise_amplitude_deg")
    )
    if constant:
        h = constant_step_helix(float(alpha[0]), float(beta[0]), d)
        r0, t0 = m0[:3, :3], m0[:3, 3]
        closed_form = {
            "radius": h["radius"],
            "pitch": h["pitch"] if math.isfinite(h["pitch"]) else None,
            "rise_per_step": h["rise_per_step"],
            "angle_per_step_deg": math.degrees(h["angle_per_step"]),
            "axis": (r0 @ h["axis"]).tolist(),
            "axis_point": (r0 @ h["axis_point"] + t0).tolist(),
        }
    return {"frames": frames, "closed_form": closed_form}


def _grow_tropism(a: dict[str, Any], start: np.ndarray, direction: np.ndarray) -> dict:
    infs = a.get("influences") or []
    if not isinstance(infs, list):
        raise InvalidInput("influences", "must be a list of influences")
    if len(infs) > MAX_INFLUENCES:
        raise InvalidInput("influences", f"at most {MAX_INFLUENCES}, got {len(infs)}")
    # Drop unset optional keys: each influence's dataclass has its own defaults.
    clean = [
        {k: v for k, v in inf.items() if v is not None} if isinstance(inf, dict) else inf
        for inf in infs
    ]
    frames = grow_tropism(
        start,
        direction,
        checks.integer(a.get("steps", 100), "steps", 1, MAX_PATH_POINTS - 1),
        a.get("step_length", 0.01),
        a.get("W", 0.3),
        clean,
        seed=a.get("seed", 0),
        initial_normal=a.get("initial_normal"),
    )
    return {"frames": frames}


def _grow_waypoints(a: dict[str, Any], start: np.ndarray, direction: np.ndarray) -> dict:
    wps = a.get("waypoints")
    if not isinstance(wps, list) or not wps:
        raise InvalidInput("waypoints", "needs at least one waypoint {distance, direction}")
    d = checks.number(a.get("step_length", 0.01), "step_length", 0.0, lo_open=True)
    nf0 = checks.integer(a.get("fillet_steps", 8), "fillet_steps", 1, 10_000)
    wps = [{k: v for k, v in w.items() if v is not None} if isinstance(w, dict) else w for w in wps]
    frames = state_machine_path(
        wps,
        start=start,
        direction=direction,
        step_length=d,
        fillet_steps=nf0,
        end_distance=a.get("end_distance", 0.0),
        initial_normal=a.get("initial_normal"),
    )
    # The turns, replayed from the directions (state_machine_path validated them).
    turns = []
    current = direction / np.linalg.norm(direction)
    for w in wps:
        target = np.asarray(w["direction"] if isinstance(w, dict) else w[1], dtype=np.float64)
        target = target / np.linalg.norm(target)
        nf = int(w.get("fillet_steps", nf0) if isinstance(w, dict) else nf0)
        ang = math.acos(max(-1.0, min(1.0, float(np.dot(current, target)))))
        turns.append(
            {
                "angle_deg": math.degrees(ang),
                "fillet_steps": nf,
                "bend_radius": bend_radius(d, nf, ang) if ang > 0 else None,
                "bend_radius_approx": d * nf / ang if ang > 0 else None,
            }
        )
        current = target
    return {"frames": frames, "turns": turns}


GROWERS = {"propagate": _grow_propagate, "tropism": _grow_tropism, "waypoints": _grow_waypoints}


@operation("grow_path", mutating=True)
def grow_path_op(req: Request) -> dict[str, Any]:
    """Grow a path (propagate / tropism / waypoints), store it as a curve, optionally a tube."""
    a = req.args
    mode = a.get("mode", "propagate")
    if mode not in GROWERS:
        raise InvalidInput("mode", f"must be one of {sorted(GROWERS)}, got {mode!r}")
    start = _vec3(a.get("start"), "start", (0.0, 0.0, 0.0))
    direction = _vec3(a.get("direction"), "direction", (0.0, 0.0, 1.0), nonzero=True)
    radius = a.get("sweep_radius")
    if radius is not None:
        radius = checks.number(radius, "sweep_radius", 0.0, lo_open=True)
    segments = checks.integer(a.get("segments", 12), "segments", 3, 512)
    caps = _flag(a.get("caps"), "caps", True)
    grown = GROWERS[mode](a, start, direction)
    frames: Frames = grown["frames"]
    pts = frames.points
    if len(pts) > MAX_PATH_POINTS:
        raise InvalidInput("steps", f"the path has {len(pts):,} points, over {MAX_PATH_POINTS:,}")
    if radius is not None:
        checks.vertex_cap(len(pts) * segments, max_vertices(req))
    name = new_name(a.get("name"), "Path")
    recipe = req.recipe()
    curve = create_curve_object(name, pts, recipe=recipe)
    tube = None
    if radius is not None:
        tube = _tube(
            f"{curve.name}_Tube",
            pts,
            radius,
            segments,
            caps,
            recipe,
            tangent_mode="chord" if mode == "waypoints" else "spline",
        )
    return {
        "mode": mode,
        "path": path_report(curve, pts, False),
        "frames": frames_summary(frames),
        "tube": object_report(tube) if tube is not None else None,
        "closed_form": grown.get("closed_form"),
        "turns": grown.get("turns"),
    }


# -- build_vertebral_column -------------------------------------------------------------------


def _column(
    a: dict[str, Any], recipe: dict[str, Any], cap: int
) -> tuple[list[bpy.types.Object], dict[str, Any]]:
    preset = a.get("preset", "lumbar")
    if preset not in (None, "lumbar", "custom"):
        raise InvalidInput("preset", f"must be 'lumbar' or 'custom', got {preset!r}")
    p = LUMBAR_PRESET if preset == "lumbar" else {}

    def pick(key: str, default: Any) -> Any:
        return a.get(key) if a.get(key) is not None else p.get(key, default)

    count = checks.integer(pick("count", 5), "count", 1, 10_000)
    heights = pick("heights", None)
    names = pick("names", None)
    segments = checks.integer(a.get("segments", 24), "segments", 3, 512)
    checks.vertex_cap(2 * segments * count, cap)
    chain = vertebral_chain(
        count=count,
        spacing=pick("spacing", 0.033),
        angles_deg=pick("angles_deg", 0.0),
        heights=heights,
        radius=pick("radius", 0.022),
        segments=segments,
        upright=_flag(a.get("upright"), "upright", True),
        base=_vec3(a.get("base"), "base", (0.0, 0.0, 0.0)),
        names=names,
        max_vertices=cap,
    )
    name = new_name(a.get("name"), "Spine")
    separate = _flag(a.get("separate_objects"), "separate_objects", True)
    mat, _ = ensure_material("Vertebra", fallback=BONE_COLOR)
    objects = []
    if separate:
        from recipes.cylinders import capped_cylinders

        for i in range(count):
            local = capped_cylinders(np.eye(4)[None], chain.radii[i], chain.heights[i], segments)
            obj = create_object(
                f"{name}_{chain.names[i]}", local, recipe=recipe, smooth=False, materials=[mat]
            )
            obj.matrix_world = Matrix(chain.matrices[i].tolist())
            objects.append(obj)
    else:
        objects.append(create_object(name, chain.mesh, recipe=recipe, materials=[mat]))
    centers = chain.centers
    curve = None
    if _flag(a.get("centerline"), "centerline", False) and count >= 2:
        curve = create_curve_object(f"{name}_centerline", centers, recipe=recipe)
    bodies = []
    for i in range(count):
        axis = chain.matrices[i, :3, 2]
        if count >= 3:
            lo, hi = max(i - 1, 0), min(i + 1, count - 1)
            chord = centers[hi] - centers[lo]
            c = float(np.dot(axis, chord) / np.linalg.norm(chord))
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, c))))
        else:
            tilt = None
        bodies.append(
            {
                "name": chain.names[i],
                "object": objects[i].name if separate else objects[0].name,
                "center": centers[i].tolist(),
                "axis": axis.tolist(),
                "anterior": chain.matrices[i, :3, 0].tolist(),
                "height": float(chain.heights[i]),
                "radius": float(chain.radii[i]),
                "axis_to_chord_deg": tilt,
            }
        )
    angles = np.asarray(pick("angles_deg", 0.0), dtype=np.float64)
    info = {
        "bodies": bodies,
        "path": path_report(curve, centers, False) if count >= 2 else None,
        "total_angle_deg": float(angles.sum() if angles.ndim else angles * (count - 1)),
        "source": p.get("source") if p else None,
    }
    return objects, info


@operation("build_vertebral_column", mutating=True)
def build_vertebral_column_op(req: Request) -> dict[str, Any]:
    """Vertebral bodies placed by propagated frames, each along the local tangent."""
    objects, info = _column(req.args, req.recipe(), max_vertices(req))
    return {"objects": [object_report(o) for o in objects], **info}


# -- run_preset --------------------------------------------------------------------------------


def _preset_coronary(recipe: dict[str, Any]) -> dict[str, Any]:
    p = coronary_lad()
    curve = create_curve_object(f"{p['name']}_path", p["spine"], recipe=recipe)
    mat, _ = ensure_material("Artery", fallback=ARTERY_COLOR)
    tube = _tube(p["name"], p["spine"], p["radius"], p["segments"], True, recipe, materials=[mat])
    return {
        "objects": [object_report(tube)],
        "paths": [path_report(curve, p["spine"], False)],
        "units": p["units"],
        "source": p["source"],
    }


def _preset_dna(recipe: dict[str, Any]) -> dict[str, Any]:
    p = dna_three_lines()
    objects, paths = [], []
    for j, strand in enumerate(p["strands"]):
        key = f"strand_{j + 1}"
        mat, _ = ensure_material(f"Helix_{key.title()}", fallback=HELIX_COLORS[key])
        base = f"{p['name']}_{j + 1}"
        objects.append(
            _tube(base, strand, p["strand_radius"], p["segments"], True, recipe, materials=[mat])
        )
        curve = create_curve_object(f"{base}_path", strand, recipe=recipe)
        paths.append(path_report(curve, strand, False))
    return {
        "objects": [object_report(o) for o in objects],
        "paths": paths,
        "units": p["units"],
        "source": p["source"],
    }


def _preset_lumbar(recipe: dict[str, Any], cap: int) -> dict[str, Any]:
    objects, info = _column({"preset": "lumbar", "name": "Lumbar", "centerline": True}, recipe, cap)
    return {
        "objects": [object_report(o) for o in objects],
        "paths": [info["path"]],
        "units": LUMBAR_PRESET["units"],
        "source": LUMBAR_PRESET["source"],
        "bodies": info["bodies"],
    }


PRESET_NAMES = ("coronary_lad", "dna_three_lines", "lumbar_spine")


@operation("run_preset", mutating=True)
def run_preset_op(req: Request) -> dict[str, Any]:
    """One of the catalogue's recurring patterns, built in one call (recipes.presets)."""
    name = req.args.get("name")
    recipe = req.recipe()
    if name == "coronary_lad":
        out = _preset_coronary(recipe)
    elif name == "dna_three_lines":
        out = _preset_dna(recipe)
    elif name == "lumbar_spine":
        out = _preset_lumbar(recipe, max_vertices(req))
    else:
        raise InvalidInput("name", f"must be one of {list(PRESET_NAMES)}, got {name!r}")
    return {"preset": name, **out}


# -- reading paths back ------------------------------------------------------------------------


@operation("curve_points")
def curve_points_op(req: Request) -> dict[str, Any]:
    """A curve object's world-space points (attachment 'points', float64 (n, 3)) and its
    path statistics."""
    obj = object_named(req.args.get("name"))
    if obj.type != "CURVE":
        raise InvalidInput("name", f"{obj.name!r} is a {obj.type}, not a curve object")
    pts = read_curve_points(obj)
    closed = bool(len(obj.data.splines) and obj.data.splines[0].use_cyclic_u)
    req.out_attachments["points"] = pts
    return {
        "name": obj.name,
        "splines": len(obj.data.splines),
        **path_report(obj, pts, closed and len(pts) > 2),
    }
