"""export_scene: write the scene to glb, obj, stl, ply or blend under the output directory."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field

from ..models import ObjectName
from .base import Output, ToolEnv, tool

GROUP = "scene"


class ExportArgs(BaseModel):
    format: Literal["glb", "obj", "stl", "ply", "blend"] = Field("glb", description="File format.")
    path: str | None = Field(
        None,
        max_length=1024,
        description="File path relative to the output directory (default scene.<format>); "
        "paths that leave the output directory are refused.",
    )
    objects: list[ObjectName] | None = Field(
        None, description="Only these objects (not for blend)."
    )


class ExportResult(BaseModel):
    path: str
    relative_path: str
    format: str
    bytes: int
    objects: list[str]


@tool("export_scene", ExportArgs, ExportResult, idempotent=True)
def export_scene(env: ToolEnv, args: ExportArgs) -> Output:
    """Export the scene (or chosen objects) to a file inside the configured output directory."""
    res, _ = env.call("export_scene", args.model_dump())
    out = ExportResult.model_validate(res)
    return Output(
        out, f"wrote {out.relative_path} ({out.bytes:,} bytes, {len(out.objects)} object(s))"
    )
