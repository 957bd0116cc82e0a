"""build_vessel: a tube along a 3D curve (vessels, cables, handles) with taper and sections."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from .arrays import ArraySpec, is_array
from .base import Contract, FieldError, ObjectName, Point2

#: Most spine points one call takes (a 1,000,000 x 16 tube is 16 M vertices: the vertex cap
#: refuses it, naming the result, before anything is built).
MAX_SPINE = 1_000_000


class BuildVesselArgs(Contract):
    spine: Annotated[np.ndarray, ArraySpec(cols=3, min_len=2, max_len=MAX_SPINE)] | None = Field(
        None,
        description="Centre line [[x,y,z],...] (m) in order, or a .npy/.csv/.ply file. Or "
        "spine_object.",
    )
    spine_object: ObjectName | None = Field(
        None, description="A curve object's name (e.g. from grow_path) as the centre line."
    )
    radius: float = Field(0.1, gt=0, le=1e4, allow_inf_nan=False, description="m")
    radii: Annotated[np.ndarray, ArraySpec(cols=None, max_len=MAX_SPINE, positive=True)] | None = (
        Field(None, description="Per-point radius (m): a taper. Overrides radius.")
    )
    segments: int = Field(16, ge=3, le=512, description="Points around a circular section.")
    section: list[Point2] | None = Field(
        None,
        min_length=3,
        max_length=512,
        description="Closed simple section polygon [[x,y],...], scaled by radius.",
    )
    closed: bool = Field(False, description="The spine is a loop.")
    caps: bool | None = Field(None, description="Close the ends (default: unless closed).")
    smooth: bool = Field(True, description="Smooth shading.")
    tangent_mode: Literal["spline", "chord"] = Field(
        "spline", description="chord: polylines with sharp corners."
    )
    builder: Literal["geometry_nodes", "numpy"] = Field(
        "geometry_nodes", description="Blender's C++ layout (fast) or the core's arrays; same mesh."
    )
    name: ObjectName = "Vessel"

    @model_validator(mode="after")
    def _check(self) -> BuildVesselArgs:
        if (self.spine is None) == (self.spine_object is None):
            raise FieldError(
                "spine",
                "give exactly one of spine (a list of points) or spine_object (a curve's name)",
            )
        n = len(self.spine) if is_array(self.spine) else None
        if n is not None and is_array(self.radii) and len(self.radii) != n:
            raise FieldError(
                "radii", f"needs one value per spine point ({n}), got {len(self.radii)}"
            )
        if self.closed and self.caps:
            raise FieldError(
                "caps", "a closed spine has no ends to cap; use caps=false with closed=true"
            )
        if self.closed and n is not None and n < 3:
            raise FieldError("spine", "a closed spine needs at least 3 points")
        return self

    @property
    def capped(self) -> bool:
        """Whether the open ends are closed: caps, or by default unless the spine is closed."""
        return (not self.closed) if self.caps is None else self.caps
