"""render_views: real renders of chosen objects from automatically framed cameras.

Headless Blender cannot do viewport renders (docs/facts.md: render.opengl and GPUOffScreen fail in
background mode), so a preview is a real render to a temporary PNG that is read back and sent
as an attachment. The render happens in a temporary scene that links only the chosen objects
and owns its camera, lights and world: the user's scene is not touched, and everything
temporary is removed afterwards, also when the render fails.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import bpy
import numpy as np
from mathutils import Matrix

from recipes.cameras import PERSPECTIVE_FOV, frame_view, look_at
from recipes.errors import ToolError

from .. import protocol
from ..contracts.render import RenderViewsArgs
from ..contracts.scene import listed
from ..dispatch import Request, operation
from ..scene import objects_named
from ..tempfiles import written_bytes

ENGINES = {"workbench": "BLENDER_WORKBENCH", "cycles": "CYCLES"}


def _bounds(objs: list[bpy.types.Object]) -> tuple[np.ndarray, float]:
    """Centre and bounding-sphere radius of the objects' world-space bounding boxes."""
    corners = []
    for obj in objs:
        m = np.array(obj.matrix_world)
        bb = np.array([tuple(c) for c in obj.bound_box], dtype=np.float64)
        corners.append(bb @ m[:3, :3].T + m[:3, 3])
    pts = np.concatenate(corners) if corners else np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    return centre, radius


def camera_matrix(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> Matrix:
    """World matrix of a camera at eye looking at target (recipes.cameras.look_at)."""
    return Matrix(look_at(eye, target, up).tolist())


def _params(req: Request) -> RenderViewsArgs:
    """The request's validated arguments; validated here when the request did not pass
    through dispatch (another operation's render, such as cutaway_preview's)."""
    if isinstance(req.params, RenderViewsArgs):
        return req.params
    return req.validate(RenderViewsArgs, req.args)


@operation("render_views", args=RenderViewsArgs)
def render_views(req: Request) -> dict[str, Any]:
    """Render the named objects (default: all) from each requested view; PNGs as attachments."""
    a = _params(req)
    scene = bpy.context.scene
    if a.objects is None:
        objs = [o for o in scene.objects if o.type in {"MESH", "CURVE", "CURVES", "POINTCLOUD"}]
    else:
        objs = objects_named(a.objects, "objects")
    if not objs:
        raise ToolError(
            "objects", "nothing to render: the scene has no geometry", protocol.INVALID_INPUT
        )
    views, size, engine, samples = a.views, a.size, a.engine, a.samples

    centre, radius = _bounds(objs)
    made: list[tuple[Any, Any]] = []  # (collection, datablock) to remove afterwards
    tmp = bpy.data.scenes.new("_bp_preview")
    cameras: list[dict[str, Any]] = []
    try:
        for obj in objs:
            tmp.collection.objects.link(obj)
        _setup_scene(tmp, engine, size, samples, made)
        if engine == "cycles":
            _add_lights(tmp, centre, radius, made)
        for view in views:
            placement = frame_view(view, centre, radius)
            cam_data = bpy.data.cameras.new(f"_bp_cam_{view}")
            made.append((bpy.data.cameras, cam_data))
            cam = bpy.data.objects.new(f"_bp_cam_{view}", cam_data)
            made.append((bpy.data.objects, cam))
            tmp.collection.objects.link(cam)
            cam.matrix_world = camera_matrix(
                np.array(placement["location"]), centre, np.array(placement["up"])
            )
            cam_data.type = placement["type"]
            if placement["ortho_scale"]:
                cam_data.ortho_scale = placement["ortho_scale"]
            else:
                cam_data.angle = PERSPECTIVE_FOV
            cam_data.clip_start = max(radius * 1e-3, 1e-4)
            cam_data.clip_end = placement["clip_end"]
            tmp.camera = cam
            req.out_attachments[f"view_{view}"] = _render_view(req, tmp, len(cameras), views)
            cameras.append(placement)
    finally:
        bpy.data.scenes.remove(tmp)
        for coll, block in reversed(made):
            try:
                coll.remove(block)
            except ReferenceError:
                pass
    return {
        "views": [c["view"] for c in cameras],
        "cameras": cameras,
        "size": size,
        "engine": engine,
        "objects": listed([o.name for o in objs]),
        "count": len(objs),
        "bounds_centre": centre.tolist(),
        "bounds_radius": radius,
    }


def _setup_scene(scene: bpy.types.Scene, engine: str, size: int, samples: int, made: list) -> None:
    r = scene.render
    r.engine = ENGINES[engine]
    r.resolution_x = r.resolution_y = size
    r.resolution_percentage = 100
    r.film_transparent = False
    r.image_settings.file_format = "PNG"
    r.image_settings.color_mode = "RGB"
    world = bpy.data.worlds.new("_bp_world")
    made.append((bpy.data.worlds, world))
    world.color = (0.2, 0.21, 0.23)
    scene.world = world
    if engine == "workbench":
        shading = scene.display.shading
        shading.light = "STUDIO"
        shading.color_type = "MATERIAL"
        shading.show_cavity = False
        scene.display.render_aa = "FXAA"
    else:
        scene.cycles.samples = samples
        scene.cycles.device = "CPU"
        world.use_nodes = True
        bg = world.node_tree.nodes.get("Background")
        if bg is not None:
            bg.inputs["Color"].default_value = (0.2, 0.21, 0.23, 1.0)
            bg.inputs["Strength"].default_value = 0.6


def _add_lights(scene: bpy.types.Scene, centre: np.ndarray, radius: float, made: list) -> None:
    """A key sun and a fill area light: neutral lighting for Cycles previews."""
    sun = bpy.data.lights.new("_bp_sun", "SUN")
    sun.energy = 3.0
    made.append((bpy.data.lights, sun))
    obj = bpy.data.objects.new("_bp_sun", sun)
    made.append((bpy.data.objects, obj))
    scene.collection.objects.link(obj)
    obj.matrix_world = camera_matrix(
        centre + np.array([1.0, -2.0, 3.0]) * radius, centre, np.array([0, 0, 1.0])
    )


def _render_view(req: Request, scene: bpy.types.Scene, k: int, views: Sequence[str]) -> bytes:
    """Render view k of views, with progress per view and per Cycles sample. The render itself
    cannot be stopped midway (channel.py): its progress says stoppable=False; a cancel is
    honoured before and after it."""
    n, view = len(views), views[k]
    req.progress(k, n, f"rendering {view} ({k + 1} of {n})")
    req.report(k, n, f"rendering {view}", stoppable=False)

    def per_sample(s: int, total: int) -> None:
        req.report(k + s / total, n, f"rendering {view}: sample {s}/{total}", stoppable=False)

    with _sample_progress(per_sample):
        png = _render_png(scene)
    req.report(k + 1, n, f"rendered {view}")
    req.check_cancelled()
    return png


_SAMPLE = re.compile(r"Sample (\d+)/(\d+)")


@contextmanager
def _sample_progress(report: Callable[[int, int], None]) -> Iterator[None]:
    """Call report(sample, samples) from Cycles' render statistics while a render runs.

    Blender calls render_stats handlers from its render threads with lines such as
    "Mem: 5M | Sample 12/64" (measured with the bpy 5.2 wheel); Workbench sends none.
    """

    def handler(stats: str, *_: object) -> None:
        m = _SAMPLE.search(stats) if isinstance(stats, str) else None
        if m and int(m.group(2)) > 0:
            report(int(m.group(1)), int(m.group(2)))

    bpy.app.handlers.render_stats.append(handler)
    try:
        yield
    finally:
        bpy.app.handlers.render_stats.remove(handler)


def _render_png(scene: bpy.types.Scene) -> bytes:
    def write(path: str) -> None:
        scene.render.filepath = path
        bpy.ops.render.render(write_still=True, scene=scene.name)

    data, _ = written_bytes(write, ".png", "bp_render_")
    if not data.startswith(b"\x89PNG"):
        raise ToolError(None, "the render produced no PNG", protocol.BLENDER_ERROR)
    return data
