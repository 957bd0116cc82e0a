"""build_vessel: a tube along a 3D spine with taper and custom sections."""

from __future__ import annotations

from typing import Any

import numpy as np

from recipes import checks
from recipes.errors import InvalidInput
from recipes.frames import rotation_minimizing_frames
from recipes.sweep import sweep

from ..dispatch import Request, operation
from ..meshes import create_object
from ..scene import new_name, object_report


def spine_points(req: Request, field: str = "spine") -> np.ndarray:
    """The spine from the args (list of [x, y, z]) or from an attachment of that name."""
    if field in req.attachments:
        return checks.points(req.attachments[field], field, min_count=2)
    return checks.points(req.args.get(field), field, min_count=2)


def max_vertices(req: Request) -> int:
    """The call's vertex cap: what it asks, never above the host's setting."""
    asked = req.args.get("max_vertices")
    if asked is None:
        return req.settings.max_vertices
    return checks.integer(asked, "max_vertices", 1, req.settings.max_vertices)


@operation("build_vessel", mutating=True)
def build_vessel(req: Request) -> dict[str, Any]:
    """Sweep a circle or a custom section along the spine with rotation-minimizing frames."""
    a = req.args
    closed = bool(a.get("closed", False))
    caps = a.get("caps")
    if caps is None:
        caps = not closed
    if closed and caps:
        raise InvalidInput(
            "caps", "a closed spine has no ends to cap: use caps=false with closed=true"
        )
    pts = spine_points(req)
    frames = rotation_minimizing_frames(
        pts, closed=closed, tangent_mode=a.get("tangent_mode", "spline")
    )
    radius = a.get("radii") if a.get("radii") is not None else a.get("radius", 0.1)
    mesh = sweep(
        frames,
        section=a.get("section"),
        segments=checks.integer(a.get("segments", 16), "segments", 3, 512),
        radius=radius,
        scale=a.get("scale"),
        closed=closed,
        caps=bool(caps),
        max_vertices=max_vertices(req),
    )
    name = new_name(a.get("name"), "Vessel")
    obj = create_object(name, mesh, recipe=req.recipe(), smooth=bool(a.get("smooth", True)))
    return object_report(obj)
