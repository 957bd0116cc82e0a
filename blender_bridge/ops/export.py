"""export_scene: glb, obj, stl, ply and blend files, confined to the output directory."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import bpy

from .. import protocol
from ..dispatch import OpError, Request, operation
from ..scene import objects_named

FORMATS = {"glb": ".glb", "obj": ".obj", "stl": ".stl", "ply": ".ply", "blend": ".blend"}


def confined_path(out_dir: Path, relative: Any, suffix: str, field: str = "path") -> Path:
    """out_dir / relative, refused when it leaves out_dir ('..', absolute, or via symlinks).

    The check resolves symlinks of every existing component, so a link inside out_dir that
    points elsewhere is refused too.
    """
    if not isinstance(relative, str) or not relative.strip():
        raise OpError(protocol.INVALID_INPUT, "must be a non-empty relative file path", field)
    rel = Path(relative)
    if rel.is_absolute():
        raise OpError(protocol.INVALID_INPUT, "must be relative to the output directory", field)
    if rel.suffix.lower() != suffix:
        if rel.suffix:
            raise OpError(protocol.INVALID_INPUT, f"must end in {suffix} for this format", field)
        rel = rel.with_suffix(suffix)
    root = out_dir.resolve()
    target = (root / rel).resolve()
    if target != root and root not in target.parents:
        raise OpError(protocol.INVALID_INPUT, f"escapes the output directory {root}", field)
    return target


@operation("export_scene")
def export_scene(req: Request) -> dict[str, Any]:
    """Write the scene (or the named objects) to a file under the output directory."""
    a = req.args
    fmt = a.get("format", "glb")
    if fmt not in FORMATS:
        raise OpError(protocol.INVALID_INPUT, f"must be one of {sorted(FORMATS)}", "format")
    names = a.get("objects")
    objs = objects_named(names, "objects") if names is not None else None
    if objs is not None and fmt == "blend":
        raise OpError(
            protocol.INVALID_INPUT, "a .blend export saves the whole scene; omit objects", "objects"
        )
    path = confined_path(
        req.settings.out_dir, a.get("path") or f"scene{FORMATS[fmt]}", FORMATS[fmt]
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{FORMATS[fmt]}")
    view_layer = bpy.context.view_layer
    selected = [o for o in view_layer.objects if o.select_get()]
    try:
        if objs is not None:
            for o in view_layer.objects:
                o.select_set(False)
            for o in objs:
                o.select_set(True)
        only = objs is not None
        if fmt == "glb":
            bpy.ops.export_scene.gltf(filepath=str(tmp), export_format="GLB", use_selection=only)
        elif fmt == "obj":
            bpy.ops.wm.obj_export(
                filepath=str(tmp), export_selected_objects=only, export_materials=False
            )
        elif fmt == "stl":
            bpy.ops.wm.stl_export(filepath=str(tmp), export_selected_objects=only)
        elif fmt == "ply":
            bpy.ops.wm.ply_export(filepath=str(tmp), export_selected_objects=only)
        else:
            bpy.ops.wm.save_as_mainfile(filepath=str(tmp), copy=True, check_existing=False)
        if not tmp.exists():
            raise OpError(protocol.BLENDER_ERROR, f"the {fmt} exporter wrote no file")
        os.replace(tmp, path)  # atomic: a reader never sees a half-written file
    finally:
        if tmp.exists():
            tmp.unlink()
        if objs is not None:
            for o in view_layer.objects:
                o.select_set(o in selected)
    return {
        "path": str(path),
        "relative_path": str(path.relative_to(req.settings.out_dir.resolve())),
        "format": fmt,
        "bytes": path.stat().st_size,
        "objects": [o.name for o in objs]
        if objs is not None
        else [o.name for o in bpy.context.scene.objects],
    }
