"""export_scene: glb, obj, stl, ply and blend files, confined to the output directory."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import bpy

from recipes.errors import InvalidInput, ToolError
from recipes.files import confined, under

from .. import protocol
from ..contracts.scene import FORMATS, ExportArgs, listed
from ..dispatch import Request, operation
from ..scene import objects_named
from ..tempfiles import publish, staged


def confined_path(out_dir: Path, relative: Any, suffix: str, field: str = "path") -> Path:
    """out_dir / relative, refused (InvalidInput naming field) when it leaves out_dir ('..',
    absolute, or via symlinks of any existing component), holds NUL or other control
    characters, or does not end in suffix (recipes.files.confined)."""
    try:
        return confined([out_dir], relative, (suffix,), field)
    except (OSError, RuntimeError) as exc:  # a symlink loop, say
        raise InvalidInput(field, f"cannot be resolved: {exc}") from None


def _write(fmt: str, tmp: Path, objs: list[Any] | None) -> None:
    """Run fmt's exporter into tmp (only objs, when given, selected meanwhile)."""
    view_layer = bpy.context.view_layer
    # Objects added or removed since the last evaluation are not in the layer's list until
    # it is synced (calls no longer evaluate the depsgraph when they need not: meshes.py).
    view_layer.update()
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
        # The staged file exists from the start: an exporter that wrote nothing left it empty.
        if not tmp.exists() or not tmp.stat().st_size:
            raise ToolError(None, f"the {fmt} exporter wrote no file", protocol.BLENDER_ERROR)
    finally:
        if objs is not None:
            for o in view_layer.objects:
                o.select_set(o in selected)


@operation("export_scene", args=ExportArgs)
def export_scene(req: Request) -> dict[str, Any]:
    """Write the scene (or the named objects) to a file under the output directory."""
    a: ExportArgs = req.params
    fmt = a.format
    objs = objects_named(a.objects, "objects") if a.objects is not None else None
    path = confined_path(req.settings.out_dir, a.target, FORMATS[fmt])
    path.parent.mkdir(parents=True, exist_ok=True)
    # Written under an unpredictable name in a private folder of the target directory, then
    # checked and renamed: a file or symlink planted at a guessable name is never followed.
    with staged(path) as tmp:
        _write(fmt, tmp, objs)
        try:
            publish(tmp, path)  # atomic: a reader never sees a half-written file
        except OSError as exc:
            raise ToolError(
                "path", f"cannot write {path.name}: {exc}", protocol.BLENDER_ERROR
            ) from None
    names = [o.name for o in (objs if objs is not None else bpy.context.scene.objects)]
    return {
        "path": str(path),
        "relative_path": under(path, req.settings.out_dir),
        "format": fmt,
        "bytes": path.stat().st_size,
        "objects": listed(names),
        "count": len(names),
    }
