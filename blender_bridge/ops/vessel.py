"""build_vessel: a tube along a 3D spine with taper and custom sections."""

from __future__ import annotations

from typing import Any

import numpy as np

from recipes import checks, sections
from recipes.errors import InvalidInput
from recipes.frames import rotation_minimizing_frames
from recipes.sweep import scale_pairs, sweep

from ..dispatch import Request, operation
from ..meshes import create_object, mesh_object, read_curve_points, tube_mesh
from ..scene import new_name, object_named, object_report


def spine_points(req: Request, field: str = "spine") -> np.ndarray:
    """The spine from the args (list of [x, y, z]) or from an attachment of that name."""
    if field in req.attachments:
        return checks.points(req.attachments[field], field, min_count=2)
    return checks.points(req.args.get(field), field, min_count=2)


def curve_spine(req: Request, field: str = "spine_object") -> np.ndarray:
    """The world-space points of the curve object named by args[field] (read_curve_points)."""
    obj = object_named(req.args.get(field), field)
    if obj.type != "CURVE":
        raise InvalidInput(field, f"{obj.name!r} is a {obj.type}, not a curve object")
    pts = read_curve_points(obj)
    if len(pts) < 2:
        raise InvalidInput(field, f"curve {obj.name!r} has {len(pts)} point(s); needs 2")
    return checks.points(pts, field, min_count=2)


def max_vertices(req: Request) -> int:
    """The call's vertex cap: what it asks, never above the host's setting."""
    asked = req.args.get("max_vertices")
    if asked is None:
        return req.settings.max_vertices
    return checks.integer(asked, "max_vertices", 1, req.settings.max_vertices)


@operation("build_vessel", mutating=True)
def build_vessel(req: Request) -> dict[str, Any]:
    """Sweep a circle or a custom section along the spine with rotation-minimizing frames.

    builder "geometry_nodes" (default) has Blender's C++ lay out the tube from our frames;
    "numpy" writes the core's own sweep arrays. Both give the same mesh (tests check it).
    """
    a = req.args
    closed = bool(a.get("closed", False))
    caps = a.get("caps")
    if caps is None:
        caps = not closed
    if closed and caps:
        raise InvalidInput(
            "caps", "a closed spine has no ends to cap: use caps=false with closed=true"
        )
    builder = a.get("builder", "geometry_nodes")
    if builder not in ("geometry_nodes", "numpy"):
        raise InvalidInput("builder", f"must be 'geometry_nodes' or 'numpy', got {builder!r}")
    has_points = a.get("spine") is not None or "spine" in req.attachments
    has_object = a.get("spine_object") is not None
    if has_points == has_object:
        raise InvalidInput(
            "spine", "give exactly one of spine (a list of points) or spine_object (a curve)"
        )
    pts = curve_spine(req) if has_object else spine_points(req)
    if isinstance(a.get("radii"), list) and len(a["radii"]) != len(pts):
        raise InvalidInput(
            "radii", f"needs one value per spine point ({len(pts)}), got {len(a['radii'])}"
        )
    if a.get("section") is not None:
        section = sections.polygon(a["section"], "section")
    else:
        section = sections.circle(a.get("segments", 16))
    checks.vertex_cap(len(pts) * len(section), max_vertices(req))
    frames = rotation_minimizing_frames(
        pts, closed=closed, tangent_mode=a.get("tangent_mode", "spline")
    )
    radius = a.get("radii") if a.get("radii") is not None else a.get("radius", 0.1)
    name = new_name(a.get("name"), "Vessel")
    smooth = bool(a.get("smooth", True))
    if builder == "numpy":
        mesh = sweep(
            frames,
            section=section,
            radius=radius,
            scale=a.get("scale"),
            closed=closed,
            caps=bool(caps),
        )
        obj = create_object(name, mesh, recipe=req.recipe(), smooth=smooth)
    else:
        r = checks.positive_array(radius, "radius", len(pts))
        sxy = scale_pairs(a.get("scale"), len(pts))
        me = tube_mesh(
            name,
            frames.points,
            frames.normals,
            frames.binormals,
            r * sxy[:, 0],
            r * sxy[:, 1],
            section,
            closed,
            bool(caps),
        )
        obj = mesh_object(name, me, recipe=req.recipe(), smooth=smooth)
    return object_report(obj)
