"""build_vessel: a tube along a 3D spine with taper and custom sections."""

from __future__ import annotations

from typing import Any

import numpy as np

from recipes import checks, sections
from recipes.errors import InvalidInput
from recipes.frames import rotation_minimizing_frames
from recipes.sweep import sweep

from ..contracts.vessel import BuildVesselArgs
from ..dispatch import Request, operation
from ..meshes import create_object, mesh_object, read_curve_points, tube_mesh
from ..scene import new_name, object_named, object_report


def curve_spine(name: str, field: str = "spine_object") -> np.ndarray:
    """The world-space points of the named curve object (read_curve_points)."""
    obj = object_named(name, field)
    if obj.type != "CURVE":
        raise InvalidInput(field, f"{obj.name!r} is a {obj.type}, not a curve object")
    pts = read_curve_points(obj)
    if len(pts) < 2:
        raise InvalidInput(field, f"curve {obj.name!r} has {len(pts)} point(s); needs 2")
    return checks.points(pts, field, min_count=2)


@operation("build_vessel", mutating=True, args=BuildVesselArgs)
def build_vessel(req: Request) -> dict[str, Any]:
    """Sweep a circle or a custom section along the spine with rotation-minimizing frames.

    builder "geometry_nodes" (default) gives Blender's Curve to Mesh layout from our frames
    (meshes.tube_mesh: written in one pass by the compiled kernel where it is built, else laid
    out by a node tree); "numpy" writes the core's own sweep arrays. Both give the same faces,
    corners and positions (tests check it).
    """
    a: BuildVesselArgs = req.params
    if a.spine_object is not None:
        pts = curve_spine(a.spine_object)
        if a.radii is not None and len(a.radii) != len(pts):
            raise InvalidInput(
                "radii", f"needs one value per spine point ({len(pts)}), got {len(a.radii)}"
            )
    else:
        assert a.spine is not None  # the contract gives spine or spine_object
        pts = a.spine
    section = (
        sections.polygon(a.section, "section")
        if a.section is not None
        else sections.circle(a.segments)
    )
    checks.vertex_cap(len(pts) * len(section), req.vertex_cap)
    frames = rotation_minimizing_frames(pts, closed=a.closed, tangent_mode=a.tangent_mode)
    radius = a.radii if a.radii is not None else a.radius
    name = new_name(a.name, "Vessel")
    if a.builder == "numpy":
        mesh = sweep(frames, section=section, radius=radius, closed=a.closed, caps=a.capped)
        obj = create_object(name, mesh, recipe=req.recipe(), smooth=a.smooth)
    else:
        r = np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(pts),))
        me = tube_mesh(
            name, frames.points, frames.normals, frames.binormals, r, r, section, a.closed,
            a.capped,
        )  # fmt: skip
        obj = mesh_object(name, me, recipe=req.recipe(), smooth=a.smooth)
    return object_report(obj)
