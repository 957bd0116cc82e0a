"""set_camera, add_light (scene objects for the visual loop and GUI users) and open_scene.

Cameras and lights are aimed with recipes.cameras.look_at: local -Z toward the target, world
+Z up. open_scene replaces the whole session's data with a .blend under the output directory;
being a mutating operation, the headless host then saves its journal, which so holds the
opened scene (the GUI host refuses it: see open_scene).
"""

from __future__ import annotations

import math
from typing import Any

import bpy
import numpy as np
from mathutils import Matrix

from recipes.cameras import DEFAULT_LENS_MM, SENSOR_MM, look_at
from recipes.errors import InvalidInput, ToolError
from recipes.files import confined, under

from .. import protocol
from ..contracts.scene import listed
from ..contracts.stage import AddLightArgs, OpenSceneArgs, SetCameraArgs
from ..dispatch import Request, operation
from ..meshes import set_recipe
from ..scene import new_name

#: A light's energy when the call gives none: W for point, spot and area lights (Blender's
#: defaults for point and spot), irradiance in W/m2 for a sun.
DEFAULT_ENERGY = {"POINT": 1000.0, "SPOT": 1000.0, "AREA": 500.0, "SUN": 3.0}


def _aim(obj: bpy.types.Object, position: tuple[float, ...], target: tuple[float, ...]) -> None:
    """Place obj at position with its local -Z toward target (world +Z up)."""
    m = look_at(np.array(position, np.float64), np.array(target, np.float64), np.array([0, 0, 1.0]))
    obj.matrix_world = Matrix(m.tolist())


def _rounded(values: Any) -> list[float]:
    return [round(float(v), 6) for v in values]


@operation("set_camera", mutating=True, args=SetCameraArgs)
def set_camera(req: Request) -> dict[str, Any]:
    """Create (or update, when `name` is a camera) a camera aimed at target; make it the
    scene's active camera."""
    a: SetCameraArgs = req.params
    scene = bpy.context.scene
    name = new_name(a.name, "Camera")
    obj = scene.objects.get(name)
    if obj is not None and obj.type != "CAMERA":
        raise ToolError(
            "name", f"{obj.name!r} is a {obj.type}, not a camera", protocol.INVALID_INPUT
        )
    created = obj is None
    if obj is None:
        data = bpy.data.cameras.new(name)
        obj = bpy.data.objects.new(name, data)
        scene.collection.objects.link(obj)
    data = obj.data
    _aim(obj, a.position, a.aim)
    if a.ortho_scale is not None:
        data.type = "ORTHO"
        data.ortho_scale = a.ortho_scale
    else:
        data.type = "PERSP"
        data.sensor_fit = "AUTO"
        data.sensor_width = SENSOR_MM
        data.lens = a.lens_mm if a.lens_mm is not None else DEFAULT_LENS_MM
    reach = math.dist(a.position, a.aim)
    data.clip_end = max(data.clip_end, 10.0 * reach)
    data.clip_start = min(data.clip_start, max(reach * 1e-3, 1e-4))
    scene.camera = obj
    set_recipe(obj, req.recipe())
    ortho = data.type == "ORTHO"
    return {
        "name": obj.name,
        "created": created,
        "location": _rounded(obj.matrix_world.translation),
        "target": list(a.aim),
        "rotation_deg": _rounded(math.degrees(r) for r in obj.matrix_world.to_euler("XYZ")),
        "type": data.type,
        "lens_mm": None if ortho else round(float(data.lens), 6),
        "ortho_scale": round(float(data.ortho_scale), 6) if ortho else None,
        "active": scene.camera == obj,
    }


@operation("add_light", mutating=True, args=AddLightArgs)
def add_light(req: Request) -> dict[str, Any]:
    """Add a light object at position (sun, spot and area lights aimed at target)."""
    a: AddLightArgs = req.params
    kind = a.type.upper()
    name = new_name(a.name, "Light")
    data = bpy.data.lights.new(name, kind)
    data.energy = a.energy if a.energy is not None else DEFAULT_ENERGY[kind]
    data.color = a.color if a.color is not None else (1.0, 1.0, 1.0)
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    if kind == "POINT":  # the world matrix, not .location: it reads back before an update
        obj.matrix_world = Matrix.Translation(a.position)
        direction = None
    else:
        _aim(obj, a.position, a.aim)
        direction = _rounded(-np.array(obj.matrix_world)[:3, 2])
    set_recipe(obj, req.recipe())
    return {
        "name": obj.name,
        "type": kind,
        "location": _rounded(obj.matrix_world.translation),
        "direction": direction,
        "energy": float(data.energy),
        "color": _rounded(data.color),
    }


@operation("open_scene", mutating=True, args=OpenSceneArgs, replayable=False)
def open_scene(req: Request) -> dict[str, Any]:
    """Open a .blend under the output directory in place of the current scene."""
    a: OpenSceneArgs = req.params
    if not bpy.app.background:
        # The GUI host runs requests from a bpy.app.timers callback, and a .blend opened from
        # a timer callback can crash Blender (add-on authors report it since 2.80; not
        # measured here): a GUI user opens files with File > Open.
        raise ToolError(
            None,
            "open_scene runs in the headless bridge only; in Blender's interface use File > Open",
            protocol.UNSUPPORTED,
        )
    out_dir = req.settings.out_dir
    try:
        path = confined([out_dir], a.path, (".blend",), "path")
    except (OSError, RuntimeError) as exc:  # a symlink loop, say
        raise InvalidInput("path", f"cannot be resolved: {exc}") from None
    if not path.is_file():
        raise ToolError("path", f"no file {a.path!r} in the output directory", protocol.NOT_FOUND)
    # Scripts inside the file never run (a .blend can carry auto-run Python); its UI layout
    # is not loaded (the headless bridge has no interface).
    bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False, use_scripts=False)
    scene = bpy.context.scene
    names = [o.name for o in scene.objects]
    return {
        "path": str(path),
        "relative_path": under(path, out_dir),
        "scene": scene.name,
        "count": len(names),
        "objects": listed(names),
        "camera": scene.camera.name if scene.camera is not None else None,
    }
