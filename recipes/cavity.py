"""Pure helpers around the boolean that carves a cavity (the bridge runs the boolean in Blender).

* what the boolean should remove: the cutter's own tessellated volume when it lies fully
  inside the shell (:func:`expected_volume_change`; the analytic ellipsoid volume is larger,
  see recipes.ellipsoid);
* what it did: :func:`classify_boolean` compares recipes.measure.mesh_stats of the shell before
  and after and returns a verdict the tool can report. docs/facts.md: the MANIFOLD solver returns
  FINISHED and leaves the mesh unchanged on non-manifold input, so only the geometry tells;
* which faces line the cavity, for the endocardium material: the catalogue's two heuristics
  (assign_cavity_material), vectorized, plus a geometric one. The robust default is the
  material carried from the cutter through the boolean, done in Blender.
The technique: server/catalogue/techniques/boolean-cavity.toml.

Catalogue rule kept (REGOLE QUALITÀ 2, the rules now in server/guidance.py QUALITY_RULES):
subdivide the shell before the boolean, never after.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import checks
from .ellipsoid import inside_ellipsoid
from .errors import InvalidInput
from .mesh import MeshArrays
from .meshops import edge_topology, signed_volume, triangulate

VERDICTS = ("carved", "partial", "no-op", "opened the shell", "unexpected", "invalid input")


def expected_volume_change(cutter: MeshArrays) -> float:
    """Volume (cubic scene units) a DIFFERENCE boolean removes when the closed cutter lies
    fully inside the shell and away from other cavities: the cutter mesh's own enclosed
    volume (positive for an outward cutter). Raises InvalidInput for an open or inverted one."""
    F, _ = triangulate(cutter)

    _, _, count = edge_topology(F, cutter.n_vertices)
    if (count != 2).any():
        raise InvalidInput("cutter", "must be a closed mesh (every edge shared by two faces)")
    vol = signed_volume(cutter.vertices, F)
    if vol <= 0:
        raise InvalidInput("cutter", f"must be outward-oriented (signed volume {vol:g} <= 0)")
    return vol


def classify_boolean(
    before: dict[str, Any],
    after: dict[str, Any],
    expected_drop: float,
    rel_tol: float = 0.02,
) -> dict[str, Any]:
    """Verdict on a cavity boolean from recipes.measure.mesh_stats before and after.

    before, after: mesh_stats dicts (need volume, watertight, boundary_edges,
    non_manifold_edges, closed_shells, vertices, faces). expected_drop: what a full carve
    removes (:func:`expected_volume_change`, scene units^3). rel_tol: accepted relative error
    of the drop (0 < rel_tol <= 1).

    verdict: "invalid input" (shell not watertight before), "opened the shell" (boundary or
    non-manifold edges appeared, or it stopped being watertight), "no-op" (volume unchanged:
    the boolean did nothing, e.g. MANIFOLD on a non-manifold mesh), "carved" (drop within
    rel_tol of expected; enclosed is True when a new closed shell, the cavity wall, appeared),
    "partial" (less than expected: the cutter is partly outside the shell or overlaps an earlier
    cavity), "unexpected" (more removed than the cutter holds, or volume grew).
    Returns {verdict, message, volume_before, volume_after, volume_drop, expected_drop,
    relative_error, closed_shells_before, closed_shells_after, enclosed, boundary_edges_added}.
    """
    exp = checks.number(expected_drop, "expected_drop", 0, lo_open=True)
    tol = checks.number(rel_tol, "rel_tol", 0, 1, lo_open=True)
    for name, st in (("before", before), ("after", after)):
        missing = {"volume", "watertight", "boundary_edges", "closed_shells"} - set(st)
        if missing:
            raise InvalidInput(name, f"needs mesh_stats keys, missing {sorted(missing)}")
    out: dict[str, Any] = {
        "volume_before": before["volume"],
        "volume_after": after["volume"],
        "volume_drop": None,
        "expected_drop": exp,
        "relative_error": None,
        "closed_shells_before": before["closed_shells"],
        "closed_shells_after": after["closed_shells"],
        "enclosed": False,
        "boundary_edges_added": int(after["boundary_edges"]) - int(before["boundary_edges"]),
    }
    if not before["watertight"] or before["volume"] is None:
        return {**out, "verdict": "invalid input", "message": "the shell was not watertight"}
    opened = (
        out["boundary_edges_added"] > 0
        or int(after.get("non_manifold_edges", 0)) > int(before.get("non_manifold_edges", 0))
        or not after["watertight"]
        or after["volume"] is None
    )
    if opened:
        return {
            **out,
            "verdict": "opened the shell",
            "message": f"{out['boundary_edges_added']} boundary edges appeared; the result is "
            "not a closed solid (check the cutter and the solver)",
        }
    drop = float(before["volume"]) - float(after["volume"])
    rel = (drop - exp) / exp
    out.update(volume_drop=drop, relative_error=rel)
    if abs(drop) <= 1e-9 * abs(float(before["volume"])) + 1e-12 * exp:
        return {**out, "verdict": "no-op", "message": "volume unchanged: nothing was carved"}
    enclosed = int(after["closed_shells"]) > int(before["closed_shells"])
    out["enclosed"] = enclosed
    if abs(rel) <= tol:
        where = "an enclosed cavity" if enclosed else "a cavity open to an earlier one or outside"
        return {**out, "verdict": "carved", "message": f"removed {drop:.6g} as expected: {where}"}
    if 0 < drop < exp:
        return {
            **out,
            "verdict": "partial",
            "message": f"removed {drop / exp:.1%} of the cutter: it is partly outside the shell "
            "or overlaps an earlier cavity",
        }
    return {**out, "verdict": "unexpected", "message": f"volume changed by {-drop:.6g}"}


def face_centroids_normals(mesh: MeshArrays) -> tuple[np.ndarray, np.ndarray]:
    """Per face: centroid (f, 3) (corner average) and unit normal (f, 3) (Newell's method,
    exact for planar polygons, the winding's normal; zero for degenerate faces)."""
    V = mesh.vertices.astype(np.float64)
    cv = mesh.corner_verts.astype(np.int64)
    starts = mesh.face_starts.astype(np.int64)
    sizes = mesh.face_sizes.astype(np.int64)
    if len(sizes) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    face = np.repeat(np.arange(len(sizes)), sizes)
    corner = np.arange(len(cv))
    nxt = corner + 1
    wrap = nxt == (starts + sizes)[face]
    nxt[wrap] = starts[face[wrap]]
    P, Q = V[cv], V[cv[nxt]]
    order = np.argsort(face, kind="stable")
    bounds = np.searchsorted(face[order], np.arange(len(sizes)))
    cen = np.add.reduceat(P[order], bounds, axis=0) / sizes[:, None]
    newell = np.add.reduceat(np.cross(P, Q)[order], bounds, axis=0)
    ln = np.linalg.norm(newell, axis=1, keepdims=True)
    return cen, np.divide(newell, ln, out=np.zeros_like(newell), where=ln > 0)


def cavity_faces_by_normal(
    mesh: MeshArrays, center: Any = (0.0, 0.0, 0.0), threshold: float = 0.3
) -> np.ndarray:
    """Catalogue heuristic 1: faces whose normal points toward center (dot of the unit normal
    with the unit direction face -> center > threshold, in -1..1; catalogue: origin, 0.3).
    Returns (f,) bool. Works for one convex cavity around center; an outer shell that curves
    in (the heart's apex region) is misclassified, hence the boolean-carried default."""
    c = checks.points([center], "center")[0]
    t = checks.number(threshold, "threshold", -1, 1)
    cen, nrm = face_centroids_normals(mesh)
    to_c = c - cen
    ln = np.linalg.norm(to_c, axis=1, keepdims=True)
    to_c = np.divide(to_c, ln, out=np.zeros_like(to_c), where=ln > 0)
    return np.einsum("ij,ij->i", nrm, to_c) > t


def cavity_faces_by_height(mesh: MeshArrays, threshold_z: float) -> np.ndarray:
    """Catalogue heuristic 2: faces whose centroid is below threshold_z (scene units).
    Returns (f,) bool."""
    z = checks.number(threshold_z, "threshold_z")
    cen, _ = face_centroids_normals(mesh)
    return cen[:, 2] < z


def faces_from_cutters(mesh: MeshArrays, cutters: Any, tolerance: float) -> np.ndarray:
    """Geometric fallback: faces whose centroid lies inside some cutter ellipsoid grown by
    tolerance (scene units) on every semi-axis, i.e. the faces a boolean made from the cutter.

    cutters: iterable of objects with center, semi_axes, rotation (recipes.heart.Chamber) or
    dicts with those keys. tolerance > 0: about the cutter's tessellation sagitta plus the
    shell's subdivision noise (e.g. 1 % of the smallest semi-axis). Returns (f,) bool.
    """
    tol = checks.number(tolerance, "tolerance", 0, lo_open=True)
    cen, _ = face_centroids_normals(mesh)
    hit = np.zeros(len(cen), bool)
    for i, c in enumerate(cutters):
        get = c.get if isinstance(c, dict) else lambda k, c=c: getattr(c, k, None)
        center, semi, rot = get("center"), get("semi_axes"), get("rotation")
        if center is None or semi is None:
            raise InvalidInput(f"cutters[{i}]", "needs center and semi_axes")
        grown = checks.positive_array(semi, f"cutters[{i}].semi_axes", 3) + tol
        hit |= inside_ellipsoid(cen, center, grown, rot) <= 1.0
    return hit


def cavity_material_indices(mask: Any, slot: int = 1, base: Any = None) -> np.ndarray:
    """Per-face material slots (f,) int32: slot where mask is True, else base (default 0,
    or the given (f,) array). The catalogue puts the cavity material in slot 1."""
    m = np.asarray(mask, dtype=bool).ravel()
    k = checks.integer(slot, "slot", 0, 32766)
    if base is None:
        out = np.zeros(len(m), np.int32)
    else:
        out = np.asarray(base, dtype=np.int32).ravel().copy()
        if out.shape != m.shape:
            raise InvalidInput("base", f"needs {len(m)} values (one per face), got {out.size}")
    out[m] = k
    return out
