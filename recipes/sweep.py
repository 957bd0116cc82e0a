"""Sweep a closed 2D section along rotation-minimizing frames into a tube mesh.

The generalized cylinder of the catalogue: section point (x, y) of ring i sits at
p_i + r_i (s_x,i x N_i + s_y,i y B_i). Rings are joined by quads whose winding gives outward
normals for a counter-clockwise section; optional n-gon caps close an open tube, and a closed
spine joins the last ring to the first. All index arithmetic is whole-array numpy.
"""

from __future__ import annotations

import numpy as np

from . import checks, sections
from .errors import InvalidInput
from .frames import Frames
from .mesh import MeshArrays


def tube_faces(n_rings: int, k: int, closed: bool, caps: bool) -> MeshArrays:
    """Topology of a tube of n_rings rings of k points (vertices left empty).

    Quad (i, j): ring i corner j, ring i corner j+1, ring i+1 corner j+1, ring i+1 corner j —
    counter-clockwise seen from outside when the section is counter-clockwise in (N, B) and
    B = T x N. Caps: ring 0 reversed (facing -T), last ring as is (facing +T).
    """
    n_bands = n_rings if closed else n_rings - 1
    i = np.arange(n_bands)[:, None]
    j = np.arange(k)[None, :]
    i1 = (i + 1) % n_rings
    j1 = (j + 1) % k
    quads = np.stack([i * k + j, i * k + j1, i1 * k + j1, i1 * k + j], axis=-1).reshape(-1, 4)
    corner_verts = [quads.ravel()]
    sizes = [np.full(len(quads), 4)]
    if caps and not closed:
        last = (n_rings - 1) * k
        corner_verts += [np.arange(k)[::-1], last + np.arange(k)]
        sizes += [np.array([k]), np.array([k])]
    sizes_all = np.concatenate(sizes)
    starts = np.concatenate([[0], np.cumsum(sizes_all)[:-1]])
    return MeshArrays(
        vertices=np.zeros((0, 3), np.float32),
        corner_verts=np.concatenate(corner_verts),
        face_starts=starts,
        face_sizes=sizes_all,
    )


def sweep(
    frames: Frames,
    section: np.ndarray | None = None,
    segments: int = 16,
    radius: float | np.ndarray = 1.0,
    scale: np.ndarray | None = None,
    closed: bool = False,
    caps: bool = True,
    max_vertices: int | None = None,
) -> MeshArrays:
    """Tube mesh along `frames`.

    frames:   rotation-minimizing frames of the spine, n points.
    section:  (k, 2) closed simple polygon in the (N, B) plane (any orientation; validated),
              or None for a unit circle of `segments` points. Multiplied by radius and scale.
    segments: circle resolution when section is None, 3..512.
    radius:   scalar or (n,) per-point radius (taper), same unit as the spine, > 0.
    scale:    optional (n, 2) per-point (x, y) scale of the section, > 0 (anisotropic taper).
    closed:   the spine is a loop: the last ring joins the first and caps do not apply.
    caps:     close both ends with n-gon faces, making the tube a closed manifold.
    Returns MeshArrays with n * k vertices (float32), quads (and two caps).
    """
    n = len(frames.points)
    sec = sections.circle(segments) if section is None else sections.polygon(section, "section")
    k = len(sec)
    checks.vertex_cap(n * k, max_vertices)
    r = checks.positive_array(radius, "radius", n)
    if scale is None:
        sxy = np.ones((n, 2))
    else:
        sxy = np.asarray(scale, dtype=np.float64)
        if sxy.shape != (n, 2):
            raise InvalidInput("scale", f"needs {n} (x, y) pairs, got shape {sxy.shape}")
        bad = ~(np.isfinite(sxy) & (sxy > 0)).all(axis=1)
        if bad.any():
            raise InvalidInput(f"scale[{int(np.argmax(bad))}]", "must be finite numbers > 0")
    if closed and caps:
        caps = False  # a loop has no ends; the caller's validation reports the combination
    # (n, 1) factors times (1, k) section coordinates: every vertex in two broadcasts.
    x = (r * sxy[:, 0])[:, None] * sec[None, :, 0]
    y = (r * sxy[:, 1])[:, None] * sec[None, :, 1]
    verts = (
        frames.points[:, None, :]
        + x[:, :, None] * frames.normals[:, None, :]
        + y[:, :, None] * frames.binormals[:, None, :]
    )
    topo = tube_faces(n, k, closed, caps)
    topo.vertices = verts.reshape(-1, 3).astype(np.float32)
    return topo
