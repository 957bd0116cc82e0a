"""Sweep a closed 2D section along rotation-minimizing frames into a tube mesh.

The generalized cylinder of the catalogue: section point (x, y) of ring i sits at
p_i + r_i (s_x,i x N_i + s_y,i y B_i). Rings are joined by quads whose winding gives outward
normals for a counter-clockwise section; optional n-gon caps close an open tube, and a closed
spine joins the last ring to the first. All index arithmetic is whole-array numpy.

The techniques: server/catalogue/techniques/generalized-cylinder.toml (tube along a curve) and
server/catalogue/techniques/custom-section-sweep.toml (custom sections, e.g. the oval handle).
"""

from __future__ import annotations

import numpy as np

from . import checks, sections
from .errors import InvalidInput
from .frames import Frames
from .mesh import MeshArrays


def tube_faces(n_rings: int, k: int, closed: bool, caps: bool) -> MeshArrays:
    """Topology of a tube of n_rings rings of k points (vertices left empty), all int32.

    Quad q = (i, j), vertex index a = i*k + j: corners a, a1 = i*k + (j+1) % k, then the same
    two on ring i+1 in reverse — counter-clockwise seen from outside when the section is
    counter-clockwise in (N, B) and B = T x N. Caps: ring 0 reversed (facing -T), the last
    ring as is (facing +T). The edge table comes by index arithmetic too: ring edge a joins
    a-a1 and has index a; rail edge a joins a-(a + k) and has index n_rings*k + a.
    """
    i32 = np.int32
    nv = n_rings * k
    n_bands = n_rings if closed else n_rings - 1
    a = np.arange(n_bands * k, dtype=i32)
    j = a % k
    a1 = a + 1
    a1[j == k - 1] -= k
    b = (a + k) % nv
    b1 = (a1 + k) % nv
    quads = np.empty((len(a), 4), i32)
    quads[:, 0], quads[:, 1], quads[:, 2], quads[:, 3] = a, a1, b1, b
    qedges = np.empty((len(a), 4), i32)
    qedges[:, 0], qedges[:, 1], qedges[:, 2], qedges[:, 3] = a, nv + a1, b, nv + a
    ring_all = np.arange(nv, dtype=i32)
    ring_next = ring_all + 1
    ring_next[ring_all % k == k - 1] -= k
    edges = np.empty((nv + len(a), 2), i32)
    edges[:nv, 0], edges[:nv, 1] = ring_all, ring_next
    edges[nv:, 0], edges[nv:, 1] = a, b
    n_quads = len(a)
    if caps and not closed:
        last = (n_rings - 1) * k
        rev = np.arange(k - 1, -1, -1, dtype=i32)
        corner_verts = np.concatenate([quads.ravel(), rev, last + np.arange(k, dtype=i32)])
        corner_edges = np.concatenate(
            [qedges.ravel(), (rev - 1) % k, last + np.arange(k, dtype=i32)]
        ).astype(i32)
        sizes = np.concatenate([np.full(n_quads, 4, i32), np.array([k, k], i32)])
    else:
        corner_verts, corner_edges = quads.ravel(), qedges.ravel()
        sizes = np.full(n_quads, 4, i32)
    starts = np.arange(len(sizes), dtype=i32) * 4
    if len(sizes) > n_quads:
        starts[n_quads + 1] = 4 * n_quads + k
    return MeshArrays(
        vertices=np.zeros((0, 3), np.float32),
        corner_verts=corner_verts,
        face_starts=starts,
        face_sizes=sizes,
        face_edges=edges,
        corner_edges=corner_edges.astype(i32, copy=False),
    )


def scale_pairs(scale: np.ndarray | None, n: int) -> np.ndarray:
    """Per-point (x, y) section scale, (n, 2) float64 > 0; ones when scale is None."""
    if scale is None:
        return np.ones((n, 2))
    sxy = np.asarray(scale, dtype=np.float64)
    if sxy.shape != (n, 2):
        raise InvalidInput("scale", f"needs {n} (x, y) pairs, got shape {sxy.shape}")
    bad = ~(np.isfinite(sxy) & (sxy > 0)).all(axis=1)
    if bad.any():
        raise InvalidInput(f"scale[{int(np.argmax(bad))}]", "must be finite numbers > 0")
    return sxy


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
    sxy = scale_pairs(scale, n)
    if closed and caps:
        caps = False  # a loop has no ends; the caller's validation reports the combination
    # (n, 1) factors times (1, k) section coordinates: every vertex in two broadcasts, in
    # float32 (the output precision) so the large arrays are written once.
    f32 = np.float32
    x = ((r * sxy[:, 0])[:, None] * sec[None, :, 0]).astype(f32)
    y = ((r * sxy[:, 1])[:, None] * sec[None, :, 1]).astype(f32)
    verts = x[:, :, None] * frames.normals.astype(f32)[:, None, :]
    verts += y[:, :, None] * frames.binormals.astype(f32)[:, None, :]
    verts += frames.points.astype(f32)[:, None, :]
    topo = tube_faces(n, k, closed, caps)
    topo.vertices = verts.reshape(-1, 3)
    return topo
