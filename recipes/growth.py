"""Differential growth of triangle surfaces and closed curves (pure numpy/scipy, vectorized).

Model (the catalogue's spring step plus the standard spring-repulsion-split formulation of
differential growth, as in A. Hoff's "differential line" and N. Lomas's "Cellular Forms"
(AISB 2014), where adding material under repulsion, not the spring step, makes the form grow):

* springs: every edge pulls or pushes its ends toward its own rest length r_e,
  F_i += attraction * (|e| - r_e) * e_hat (accumulated with np.bincount);
* growth: rest lengths grow, r_e <- r_e * (1 + growth_rate * w_e) per iteration (w_e the mean
  growth weight of the edge's ends, so regions grow at different rates: *differential*
  growth), capped at 1.25 split_length; a split edge's halves take half its rest length;
* repulsion: every pair of vertices closer than the radius R and *not* joined by an edge
  pushes apart, F_i -= repulsion * (R - d) * d_hat (pairs from cKDTree.query_pairs);
* surfaces only: smoothing, an umbrella-operator force toward the 1-ring mean (bending
  resistance; springs alone let a growing sheet crumple);
* optional seeded smooth noise (a sum of random plane waves, smooth in space, fixed by the
  seed) and an optional constant growth direction, both scaled by L;
* motion: v <- damping * v + time_step * weight * F (boundary vertices also times
  1 - boundary_stiffness), each vertex's step clamped to max_step, x <- x + v;
* refinement: after the move, every edge longer than split_length is split at its midpoint.

Growing rest lengths stretch the surface; stretched edges split, so vertex count rises while
edge lengths stay bounded; where growth is constrained (frozen regions, a stiff boundary,
slower-growing neighbours) the excess length has to buckle, and repulsion keeps the folds from
passing through each other. A spring step alone (the catalogue's ``differential_growth_step``,
growth_rate=0 and split=False here) only relaxes. With growth_rate=0 the model is Hoff's:
growth only where repulsion from non-neighbours stretches edges past split_length.
docs/facts.md: a perfectly regular mesh gives zero spring force, so test inputs are jittered.

Edge-length guarantees (both variants), with min_length <= split_length / 2:

* upper: after every iteration all edges are <= split_length (= max_length). Splitting runs
  in rounds until no edge is longer; ``stats['over_split']`` counts edges left longer, which
  can only happen when the vertex cap stopped the growth.
* lower, on motion: a move never shortens an edge below min_length. After the tentative
  step, every edge that would end shorter than min_length *and* shorter than it was freezes
  its two vertices for this step; repeated until no such edge is left (terminates: with all
  vertices frozen nothing changes).
* lower, on splits: the two halves of a split edge are > split_length / 2 >= min_length.
  Curves: nothing else is created, so every edge is always >= min_length (if the input's
  were). Surfaces: the split also joins the midpoint to the opposite corner of each adjoining
  triangle (longest-edge bisection, Rivara 1984); that new edge is the triangle's median,
  shorter than min_length only when the triangle is flatter than that height over its longest
  edge. ``stats['short_splits']`` counts such edges (they can only lengthen afterwards,
  by the motion rule) and ``stats['min_edge']`` reports the true minimum.

Surface splitting keeps an oriented manifold: in each round an edge is split when it is
longer than split_length and is the longest edge (ties broken by index) of every triangle it
borders, so no triangle has two edges split in one round; triangle (a, b, c) split on a-b at
m becomes (a, m, c) and (m, b, c), keeping the winding. The globally longest edge always
qualifies, so every round progresses. Boundary edges split the same way.

Curve crossings (planar curves), the radius rule: R >= split_length is enforced and
R = 2 * split_length is the default. Reason: a vertex at distance h from a segment of length
l <= split_length is within sqrt(h**2 + l**2 / 4) of the segment's nearer end, so it is
repelled by that end whenever h < sqrt(R**2 - split_length**2 / 4): 0.87 split_length at the
minimum radius, 1.94 split_length at the default, many max_steps (<= min_length / 4 <=
split_length / 8) before it could reach the segment. Forces are soft, so a guard makes it a
guarantee: a step that would make the curve cross itself (exact test, :mod:`recipes.intersect`)
freezes the vertices of the offending segments and is retried (alternating with the
min-length rule until both hold); ``stats['crossing_guard']`` counts such freezes. Measured on
a jittered circle (150 iterations, noise 0 and 0.5): R = split_length needed the guard
(up to 5,700 freezes), R = 2 * split_length never did.

Results: original vertices keep their indices for surfaces (new vertices are appended); a
grown curve is reindexed along the curve and ``source_index`` maps back.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from . import checks
from .errors import InvalidInput
from .intersect import plane_frame, polyline_self_intersections
from .mesh import MeshArrays
from .meshops import check_oriented_manifold, edge_topology, triangle_areas, triangulate
from .sets import unique

MAX_ITERATIONS = 10_000
DEFAULT_MAX_VERTICES = 200_000
_MAX_SPLIT_ROUNDS = 64
_MAX_LIMIT_ROUNDS = 64
_FLIP_ROUNDS = 3
_NOISE_WAVES = 12

Progress = Callable[[int, int, int], bool]


@dataclass
class SurfaceGrowth:
    """A grown surface: mesh (triangles), weights (n,) per vertex (new vertices take the
    mean of the split edge's ends), stats (see :func:`grow_surface`)."""

    mesh: MeshArrays
    weights: np.ndarray
    stats: dict[str, Any]


@dataclass
class CurveGrowth:
    """A grown closed curve: points (m, d) float64 in the input's dimension d (2 or 3), in order
    along the curve; weights (m,); source_index (m,) int64, the input index of each point or -1
    for inserted points; stats (see :func:`grow_curve`)."""

    points: np.ndarray
    weights: np.ndarray
    source_index: np.ndarray
    stats: dict[str, Any]


# ----------------------------------------------------------------------------- shared pieces


class _Noise:
    """Seeded smooth vector field: sum of K random plane waves, ~unit RMS, wavelength scale."""

    def __init__(self, seed: int, scale: float) -> None:
        rng = np.random.default_rng(seed)
        k = rng.normal(size=(_NOISE_WAVES, 3))
        self.k = (k / np.linalg.norm(k, axis=1, keepdims=True)).T * (2.0 * np.pi / scale)
        self.phase = rng.uniform(0.0, 2.0 * np.pi, _NOISE_WAVES)
        self.amp = rng.normal(size=(_NOISE_WAVES, 3)) * np.sqrt(2.0 / _NOISE_WAVES)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return np.sin(x @ self.k + self.phase) @ self.amp


def _params(
    *,
    lengths: np.ndarray,
    rest_length: Any,
    split_length: Any,
    min_length: Any,
    repulsion_radius: Any,
    default_radius: float,
    max_step: Any,
) -> tuple[float, float, float, float, float]:
    mean = float(lengths.mean())
    if not mean > 0:
        raise InvalidInput("vertices", "edges have zero length")
    L = mean if rest_length is None else checks.number(rest_length, "rest_length", 0, lo_open=True)
    s = (
        1.5 * L
        if split_length is None
        else checks.number(split_length, "split_length", 0, lo_open=True)
    )
    lo = 0.4 * s if min_length is None else checks.number(min_length, "min_length", 0, lo_open=True)
    if lo > s / 2:
        raise InvalidInput("min_length", f"must be <= split_length / 2 = {s / 2:g}, got {lo:g}")
    if not lo <= L <= s:
        raise InvalidInput(
            "rest_length", f"must be in min_length..split_length = {lo:g}..{s:g}, got {L:g}"
        )
    R = (
        default_radius * s
        if repulsion_radius is None
        else checks.number(repulsion_radius, "repulsion_radius", 0, lo_open=True)
    )
    step = 0.25 * lo if max_step is None else checks.number(max_step, "max_step", 0, lo_open=True)
    return L, s, lo, R, step


def _grow_rest(rest: np.ndarray, g: float, w_edge: np.ndarray, cap: float) -> np.ndarray:
    """Rest lengths after one iteration of growth: rest * (1 + g * w_edge), at most cap."""
    if g == 0:
        return rest
    return np.minimum(rest * (1.0 + g * w_edge), np.maximum(rest, cap))


def _weights(weights: Any, n: int) -> np.ndarray:
    if weights is None:
        return np.ones(n)
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim == 0:
        w = np.full(n, float(w))
    if w.shape != (n,):
        raise InvalidInput("weights", f"needs {n} values (one per vertex), got {w.size}")
    bad = ~(np.isfinite(w) & (w >= 0) & (w <= 1))
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidInput(f"weights[{i}]", f"must be in 0..1, got {w[i]:g}")
    return w


def _direction(direction: Any) -> np.ndarray | None:
    if direction is None:
        return None
    d = checks.points([direction], "direction")[0]
    ln = np.linalg.norm(d)
    if ln < 1e-12:
        raise InvalidInput("direction", "must be a non-zero vector")
    return d / ln


def _common(
    iterations: Any,
    attraction: Any,
    repulsion: Any,
    noise: Any,
    direction_strength: Any,
    time_step: Any,
    damping: Any,
    rebuild_every: Any,
    max_vertices: Any,
    seed: Any,
    progress: Any,
) -> dict[str, Any]:
    out = {
        "iterations": checks.integer(iterations, "iterations", 0, MAX_ITERATIONS),
        "attraction": checks.number(attraction, "attraction", 0, 10),
        "repulsion": checks.number(repulsion, "repulsion", 0, 10),
        "noise": checks.number(noise, "noise", 0, 10),
        "direction_strength": checks.number(direction_strength, "direction_strength", -10, 10),
        "time_step": checks.number(time_step, "time_step", 0, 1, lo_open=True),
        "damping": checks.number(damping, "damping", 0, 1, hi_open=True),
        "rebuild_every": checks.integer(rebuild_every, "rebuild_every", 1, 100),
        "max_vertices": checks.integer(
            DEFAULT_MAX_VERTICES if max_vertices is None else max_vertices,
            "max_vertices",
            3,
            checks.DEFAULT_MAX_VERTICES,
        ),
        "seed": checks.integer(seed, "seed", 0, 2**63 - 1),
    }
    if progress is not None and not callable(progress):
        raise InvalidInput("progress", "must be callable(iteration, n_iterations, n_vertices)")
    return out


def _spring_forces(X: np.ndarray, E: np.ndarray, rest: np.ndarray, k: float) -> np.ndarray:
    """Spring force on every vertex (n, 3): edges E (e, 2) toward their rest lengths (e,)."""
    d = X[E[:, 1]] - X[E[:, 0]]
    ln = np.sqrt(np.einsum("ij,ij->i", d, d))
    f = d * (k * (ln - rest) / np.maximum(ln, 1e-300))[:, None]
    n = len(X)
    out = np.empty_like(X)
    for c in range(3):
        out[:, c] = np.bincount(E[:, 0], f[:, c], n) - np.bincount(E[:, 1], f[:, c], n)
    return out


def _smoothing_forces(X: np.ndarray, E: np.ndarray, k: float) -> np.ndarray:
    """Umbrella (Laplacian) force k * (mean of the 1-ring - x): a bending resistance that keeps
    growing surfaces smooth (springs alone do not resist folding)."""
    n = len(X)
    deg = np.bincount(E.ravel(), minlength=n).astype(np.float64)
    acc = np.empty_like(X)
    for c in range(3):
        acc[:, c] = np.bincount(E[:, 0], X[E[:, 1], c], n) + np.bincount(E[:, 1], X[E[:, 0], c], n)
    return k * (acc / np.maximum(deg, 1)[:, None] - X) * (deg > 0)[:, None]


def _linked(pairs: np.ndarray, edge_keys: np.ndarray, n: int) -> np.ndarray:
    """Which pairs (p, 2), p[:, 0] < p[:, 1], are edges (edge_keys sorted, min * n + max)."""
    keys = pairs[:, 0] * np.int64(n) + pairs[:, 1]
    pos = np.searchsorted(edge_keys, keys)
    pos = np.minimum(pos, len(edge_keys) - 1)
    return edge_keys[pos] == keys


def _repulsion_forces(X: np.ndarray, pairs: np.ndarray, R: float, k: float) -> np.ndarray:
    n = len(X)
    out = np.zeros_like(X)
    if len(pairs) == 0 or k == 0:
        return out
    d = X[pairs[:, 1]] - X[pairs[:, 0]]
    ln = np.linalg.norm(d, axis=1)
    near = (ln < R) & (ln > 1e-300)
    if not near.any():
        return out
    p, d, ln = pairs[near], d[near], ln[near]
    f = d * (k * (R - ln) / ln)[:, None]  # pushes 1 away from 0 along d
    for c in range(3):
        out[:, c] = np.bincount(p[:, 1], f[:, c], n) - np.bincount(p[:, 0], f[:, c], n)
    return out


def _lengths(X: np.ndarray, E: np.ndarray) -> np.ndarray:
    d = X[E[:, 1]] - X[E[:, 0]]
    return np.sqrt(np.einsum("ij,ij->i", d, d))


def _limit_short(X: np.ndarray, V: np.ndarray, E: np.ndarray, lo: float) -> tuple[np.ndarray, int]:
    """Zero the step of both ends of every edge the step would make < lo and shorter."""
    old = _lengths(X, E)
    frozen = 0
    for _ in range(_MAX_LIMIT_ROUNDS):
        new = _lengths(X + V, E)
        bad = (new < lo) & (new < old)
        if not bad.any():
            return V, frozen
        ends = unique(E[bad].ravel())
        moving = np.any(V[ends] != 0, axis=1)
        frozen += int(moving.sum())
        V[ends] = 0.0
    V[:] = 0.0  # pragma: no cover - only if the rounds run out
    return V, frozen


def _clamp(V: np.ndarray, step: float) -> np.ndarray:
    ln = np.linalg.norm(V, axis=1)
    over = ln > step
    if over.any():
        V[over] *= (step / ln[over])[:, None]
    return V


def _edge_stats(X: np.ndarray, E: np.ndarray) -> tuple[float, float]:
    ln = np.linalg.norm(X[E[:, 1]] - X[E[:, 0]], axis=1)
    return float(ln.min()), float(ln.max())


# ----------------------------------------------------------------------------- surfaces


def _surface_input(mesh_or_vertices: Any, triangles: Any) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(mesh_or_vertices, MeshArrays):
        if triangles is not None:
            raise InvalidInput("triangles", "give either a MeshArrays or vertices + triangles")
        X = mesh_or_vertices.vertices.astype(np.float64)
        F, _ = triangulate(mesh_or_vertices)
        field = "mesh"
    else:
        X = checks.points(mesh_or_vertices, "vertices", min_count=3)
        if triangles is None:
            raise InvalidInput("triangles", "needed with a vertex array")
        F = np.asarray(triangles)
        if F.ndim != 2 or F.shape[1] != 3 or not np.issubdtype(F.dtype, np.integer):
            raise InvalidInput("triangles", f"must be (f, 3) integer indices, got {F.shape}")
        F = F.astype(np.int64)
        field = "triangles"
    check_oriented_manifold(F, len(X), field)
    return X, F


def _split_surface(
    X: np.ndarray,
    F: np.ndarray,
    E: np.ndarray,
    FE: np.ndarray,
    rest: np.ndarray,
    extra: list[np.ndarray],
    s: float,
    lo: float,
    room: int,
) -> tuple[Any, ...] | None:
    """One round of independent longest-edge bisections (module docstring).

    Returns None when nothing is split, else (X, F, E, FE, faces_per_edge, rest, extra,
    splits, short, changed faces): the new edges' rest lengths are carried by key (unchanged edges keep
    theirs, halves get half, the new median gets its length clipped to min_length..s).
    """
    ln = np.linalg.norm(X[E[:, 1]] - X[E[:, 0]], axis=1)
    marked = ln > s
    if not marked.any() or room <= 0:
        return None
    ne = len(E)
    rank = np.empty(ne, np.int64)
    rank[np.lexsort((np.arange(ne), ln))] = np.arange(ne)
    rows = np.arange(len(F))
    local = np.argmax(rank[FE], axis=1)  # (f,) position of each face's longest edge
    top = FE[rows, local]
    # an edge qualifies if it is marked and the longest edge of every face around it
    not_top = np.ones(FE.shape, bool)
    not_top[rows, local] = False
    ok = marked.copy()
    ok[FE[not_top]] = False
    idx = np.flatnonzero(ok)
    if len(idx) > room:
        idx = np.sort(idx[np.argsort(-ln[idx], kind="stable")[:room]])
        ok = np.zeros(ne, bool)
        ok[idx] = True
    n = len(X)
    new_id = np.full(ne, -1, np.int64)
    new_id[idx] = n + np.arange(len(idx))
    a0, a1 = E[idx, 0], E[idx, 1]
    X = np.concatenate([X, 0.5 * (X[a0] + X[a1])])
    extra = [np.concatenate([x, 0.5 * (x[a0] + x[a1])]) for x in extra]
    faces = np.flatnonzero(ok[top])
    k = local[faces]
    r = np.arange(len(faces))
    rot = F[faces][r[:, None], (k[:, None] + np.arange(3)) % 3]  # (a, b, c), split edge a-b
    m = new_id[top[faces]]
    a, b, c = rot[:, 0], rot[:, 1], rot[:, 2]
    F = F.copy()
    F[faces] = np.stack([a, m, c], axis=1)
    changed = np.concatenate([faces, len(F) + np.arange(len(faces))])
    F = np.concatenate([F, np.stack([m, b, c], axis=1)])
    median = np.linalg.norm(X[m] - X[c], axis=1)
    short = int((median < lo).sum())
    # rest lengths of the new edge set, looked up by key (min * n_new + max)
    n2 = np.int64(len(X))
    keep = ~ok
    mid = new_id[idx]
    keys = np.concatenate(
        [
            E[keep, 0] * n2 + E[keep, 1],
            np.minimum(a0, mid) * n2 + np.maximum(a0, mid),
            np.minimum(a1, mid) * n2 + np.maximum(a1, mid),
            np.minimum(m, c) * n2 + np.maximum(m, c),
        ]
    )
    vals = np.concatenate([rest[keep], rest[idx] / 2, rest[idx] / 2, np.clip(median, lo, s)])
    E2, FE2, count2 = edge_topology(F, len(X))
    order = np.argsort(keys, kind="stable")
    keys, vals = keys[order], vals[order]
    pos = np.searchsorted(keys, E2[:, 0] * n2 + E2[:, 1])
    return X, F, E2, FE2, count2, vals[pos], extra, len(idx), short, changed


def _flip_surface(
    X: np.ndarray,
    F: np.ndarray,
    E: np.ndarray,
    FE: np.ndarray,
    count: np.ndarray,
    rest: np.ndarray,
    s: float,
    lo: float,
    consider: np.ndarray | None = None,
) -> tuple[Any, ...] | None:
    """One round of independent Delaunay edge flips (Botsch & Kobbelt 2004 remeshing).

    Interior edge u-v between triangles (u, v, p) and (v, u, q) becomes p-q when the angles
    at p and q sum to more than pi (the flipped pair is the better-shaped one), the new edge
    does not exist yet, its length is within min_length..s, and neither new triangle turns
    against the old ones (no fold). Flipped edges form an independent set (the worst edge of
    every face around it), so no triangle takes part in two flips. Winding is kept:
    (u, q, p), (q, v, p). consider: indices of the only edges to test (None: all); the
    geometric tests are the cost, and after a round only edges of the faces it changed can
    newly qualify. Returns None when nothing flips, else (F, E, FE, count, rest, flips,
    changed faces).
    """
    ne = len(E)
    interior = count == 2
    if consider is not None:
        only = np.zeros(ne, bool)
        only[consider] = True
        interior &= only
    inner = np.flatnonzero(interior)
    if len(inner) == 0:
        return None
    # the two faces of every interior edge, and the local slot of the edge in each: its
    # first and last corner slot (linear, no sort)
    flat = FE.ravel()
    slots = np.arange(len(flat), dtype=np.int64)
    first = np.full(ne, len(flat), np.int64)
    last = np.full(ne, -1, np.int64)
    np.minimum.at(first, flat, slots)
    np.maximum.at(last, flat, slots)
    f1, f2 = first[inner] // 3, last[inner] // 3
    k1, k2 = first[inner] % 3, last[inner] % 3
    u = F[f1, k1]
    v = F[f1, (k1 + 1) % 3]
    p = F[f1, (k1 + 2) % 3]
    q = F[f2, (k2 + 2) % 3]

    def angle(at: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        a, b = X[x] - X[at], X[y] - X[at]
        cosv = np.einsum("ij,ij->i", a, b) / np.maximum(
            np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-300
        )
        return np.arccos(np.clip(cosv, -1.0, 1.0))

    excess = angle(p, u, v) + angle(q, u, v) - np.pi
    new_len = np.linalg.norm(X[p] - X[q], axis=1)
    n1 = np.cross(X[v] - X[u], X[p] - X[u])
    n2 = np.cross(X[u] - X[v], X[q] - X[v])
    m1 = np.cross(X[q] - X[u], X[p] - X[u])
    m2 = np.cross(X[v] - X[q], X[p] - X[q])
    ref = n1 + n2
    cand = (
        (excess > 1e-6)
        & (p != q)
        & (new_len >= lo)
        & (new_len <= s)
        & (np.einsum("ij,ij->i", m1, ref) > 0)
        & (np.einsum("ij,ij->i", m2, ref) > 0)
    )
    n = np.int64(len(X))
    if cand.any():
        # edge keys are sorted (edge_topology): a binary search says whether p-q exists
        ekeys = E[:, 0] * n + E[:, 1]
        pq = np.minimum(p[cand], q[cand]) * n + np.maximum(p[cand], q[cand])
        at = np.minimum(np.searchsorted(ekeys, pq), ne - 1)
        exists = np.zeros(len(cand), bool)
        exists[cand] = ekeys[at] == pq
        cand &= ~exists
    if not cand.any():
        return None
    # rank the candidates by (excess, edge index); every other edge ranks below them (-1)
    c = np.flatnonzero(cand)
    e = inner[c]
    rank = np.full(ne, -1, np.int64)
    rank[e[np.lexsort((e, excess[c]))]] = np.arange(len(c))
    best = np.max(rank[FE], axis=1)  # per face
    ok = (rank[e] == best[f1[c]]) & (rank[e] == best[f2[c]])
    c = c[ok]
    if len(c) == 0:
        return None
    # two flips may still create the same new edge p-q: keep the first of each key
    key = np.minimum(p[c], q[c]) * n + np.maximum(p[c], q[c])
    _, first = np.unique(key, return_index=True)
    c = c[np.sort(first)]
    F = F.copy()
    F[f1[c]] = np.stack([u[c], q[c], p[c]], axis=1)
    F[f2[c]] = np.stack([q[c], v[c], p[c]], axis=1)
    gone = np.zeros(ne, bool)
    gone[inner[c]] = True
    keys = np.concatenate([E[~gone, 0] * n + E[~gone, 1], key[np.sort(first)]])
    vals = np.concatenate([rest[~gone], np.clip(new_len[c], lo, s)])
    E2, FE2, count2 = edge_topology(F, len(X))
    o = np.argsort(keys, kind="stable")
    pos = np.searchsorted(keys[o], E2[:, 0] * n + E2[:, 1])
    return F, E2, FE2, count2, vals[o][pos], len(c), np.concatenate([f1[c], f2[c]])


def _flips(X, F, E, FE, count, rest, s, lo, stats, faces=None):
    """Up to _FLIP_ROUNDS rounds of :func:`_flip_surface`; counts flips in stats.

    faces: the only faces whose edges the first round tests (None: every edge; after the
    vertices moved, any edge may qualify). Each later round tests only the edges of the faces
    the round before changed.
    """
    for _ in range(_FLIP_ROUNDS):
        consider = None if faces is None else unique(FE[faces].ravel())
        if consider is not None and len(consider) == 0:
            break
        fl = _flip_surface(X, F, E, FE, count, rest, s, lo, consider)
        if fl is None:
            break
        F, E, FE, count, rest, k, faces = fl
        stats["flips"] += k
        stats["_flipped"] = True
    return F, E, FE, count, rest


def grow_surface(
    mesh_or_vertices: Any,
    triangles: Any = None,
    *,
    iterations: int = 50,
    growth_rate: float = 0.02,
    rest_length: float | None = None,
    split_length: float | None = None,
    min_length: float | None = None,
    repulsion_radius: float | None = None,
    attraction: float = 0.5,
    repulsion: float = 0.5,
    smoothing: float = 0.1,
    noise: float = 0.0,
    noise_scale: float | None = None,
    direction: Any = None,
    direction_strength: float = 0.0,
    boundary_stiffness: float = 0.0,
    weights: Any = None,
    time_step: float = 0.5,
    damping: float = 0.2,
    max_step: float | None = None,
    split: bool = True,
    rebuild_every: int = 1,
    max_vertices: int | None = None,
    seed: int = 0,
    progress: Progress | None = None,
) -> SurfaceGrowth:
    """Differential growth of a triangle surface (module docstring: model and guarantees).

    mesh_or_vertices: a MeshArrays (polygons are fan-triangulated) or vertices (n, 3) with
    triangles (f, 3) int; must be an oriented manifold (boundary allowed). Lengths are in the
    mesh's units: rest_length L (every edge's initial rest length; default: mean input edge
    length, as the catalogue's target_edge_len), split_length (default 1.5 L; the upper
    bound), min_length (default 0.4 * split_length, at most split_length / 2),
    repulsion_radius (default split_length), max_step per iteration (default min_length / 4).
    growth_rate g >= 0: every edge's rest length grows by the factor 1 + g * (mean weight of
    its ends) per iteration, capped at 1.25 * split_length (0: relaxation + repulsion only).
    attraction, repulsion, noise (x L), direction_strength (x L): force gains; smoothing in
    [0, 1]: umbrella-operator bending resistance (0 = none; without it noise crumples);
    noise_scale: the noise wavelength (default 8 L); direction (3,): constant growth bias.
    boundary_stiffness in [0, 1]: 0 boundary moves freely, 1 boundary pinned (the catalogue
    multiplies boundary motion by its "stiffness"; here stiffness is resistance, motion is
    scaled by 1 - stiffness). weights (n,) in [0, 1] scale each vertex's motion (0 freezes it).
    time_step, damping: the integrator (damping in [0, 1), 0 = no momentum).
    split False: relaxation only (no growth). rebuild_every: repulsion pairs are re-found
    every k iterations (and after every split), searched with R + 2 k max_step so no pair
    within R is missed in between. max_vertices: growth stops, reason "max_vertices", when the
    next split would pass it (default 200,000). seed fixes the noise. progress(iteration,
    iterations, n_vertices) after each iteration; returning False stops ("cancelled").

    Returns SurfaceGrowth: mesh (float32 vertices, triangles; the first n input vertices keep
    their indices), weights, stats {iterations, stop_reason, vertices_initial, vertices,
    faces, splits, short_splits, over_split, min_edge, max_edge, area_initial, area,
    area_growth, limiter_freezes, rest_length, split_length, min_length, repulsion_radius,
    max_step}.
    """
    X, F = _surface_input(mesh_or_vertices, triangles)
    n0 = len(X)
    opts = _common(iterations, attraction, repulsion, noise, direction_strength, time_step,
                   damping, rebuild_every, max_vertices, seed, progress)  # fmt: skip
    checks.vertex_cap(n0, opts["max_vertices"], "mesh_or_vertices")
    E, FE, count = edge_topology(F, n0)
    L, s, lo, R, step = _params(
        lengths=np.linalg.norm(X[E[:, 1]] - X[E[:, 0]], axis=1),
        rest_length=rest_length, split_length=split_length, min_length=min_length,
        repulsion_radius=repulsion_radius, default_radius=1.0, max_step=max_step,
    )  # fmt: skip
    stiff = checks.number(boundary_stiffness, "boundary_stiffness", 0, 1)
    smooth = checks.number(smoothing, "smoothing", 0, 1)
    g = checks.number(growth_rate, "growth_rate", 0, 1)
    w = _weights(weights, n0)
    rest = np.full(len(E), L)
    dvec = _direction(direction)
    scale = (
        8.0 * L
        if noise_scale is None
        else checks.number(noise_scale, "noise_scale", 0, lo_open=True)
    )
    field = _Noise(opts["seed"], scale) if opts["noise"] > 0 else None
    vel = np.zeros_like(X)
    area0 = float(triangle_areas(X, F).sum())
    stats: dict[str, Any] = {"splits": 0, "short_splits": 0, "flips": 0, "limiter_freezes": 0}
    n_it = opts["iterations"]
    reason = "completed"
    done = 0
    pairs = np.zeros((0, 2), np.int64)
    since = opts["rebuild_every"]
    topo_changed = True
    for it in range(1, n_it + 1):
        n = len(X)
        if topo_changed:
            boundary = np.zeros(n, bool)
            boundary[E[count == 1].ravel()] = True
            factor = w * np.where(boundary, 1.0 - stiff, 1.0)
            edge_keys = E[:, 0] * np.int64(n) + E[:, 1]  # sorted by construction
        if opts["repulsion"] > 0 and (topo_changed or since >= opts["rebuild_every"]):
            reach = R + 2.0 * step * opts["rebuild_every"]
            pairs = cKDTree(X).query_pairs(reach, output_type="ndarray").astype(np.int64)
            if len(pairs):
                pairs = np.sort(pairs, axis=1)
                pairs = pairs[~_linked(pairs, edge_keys, n)]
            since = 0
        since += 1
        rest = _grow_rest(rest, g, 0.5 * (w[E[:, 0]] + w[E[:, 1]]), 1.25 * s)
        force = _spring_forces(X, E, rest, opts["attraction"])
        force += _repulsion_forces(X, pairs, R, opts["repulsion"])
        if smooth > 0:
            force += _smoothing_forces(X, E, smooth)
        if field is not None:
            force += (opts["noise"] * L) * field(X)
        if dvec is not None and opts["direction_strength"] != 0:
            force += (opts["direction_strength"] * L) * dvec
        vel = opts["damping"] * vel + opts["time_step"] * factor[:, None] * force
        vel = _clamp(vel, step)
        vel, frozen = _limit_short(X, vel, E, lo)
        stats["limiter_freezes"] += frozen
        X = X + vel
        if split:
            F, E, FE, count, rest = _flips(X, F, E, FE, count, rest, s, lo, stats)
            topo_changed = stats.pop("_flipped", False)
            split_faces = []  # face indices stay valid: splits rewrite in place and append
            for _ in range(_MAX_SPLIT_ROUNDS):
                room = opts["max_vertices"] - len(X)
                res = _split_surface(X, F, E, FE, rest, [vel, w, factor], s, lo, room)
                if res is None:
                    break
                X, F, E, FE, count, rest, (vel, w, factor), k, short, changed = res
                split_faces.append(changed)
                stats["splits"] += k
                stats["short_splits"] += short
                topo_changed = True
                if len(X) >= opts["max_vertices"]:
                    reason = "max_vertices"
                    break
            if split_faces:
                # Nothing moved since the flips above: only the split faces' edges can qualify.
                F, E, FE, count, rest = _flips(
                    X,
                    F,
                    E,
                    FE,
                    count,
                    rest,
                    s,
                    lo,
                    stats,
                    faces=unique(np.concatenate(split_faces)),
                )
                topo_changed = topo_changed or stats.pop("_flipped", False)
        done = it
        if reason == "max_vertices":
            break
        if progress is not None and progress(it, n_it, len(X)) is False:
            reason = "cancelled"
            break
    ln = np.linalg.norm(X[E[:, 1]] - X[E[:, 0]], axis=1)
    area = float(triangle_areas(X, F).sum())
    stats.update(
        iterations=done,
        stop_reason=reason,
        vertices_initial=n0,
        vertices=len(X),
        faces=len(F),
        over_split=int((ln > s).sum()),
        min_edge=float(ln.min()),
        max_edge=float(ln.max()),
        area_initial=area0,
        area=area,
        area_growth=area / area0 if area0 > 0 else float("nan"),
        rest_length=L,
        split_length=s,
        min_length=lo,
        repulsion_radius=R,
        max_step=step,
    )
    return SurfaceGrowth(MeshArrays.from_faces(X, F), w, stats)


# ----------------------------------------------------------------------------- curves


def _split_curve(
    X: np.ndarray, extra: list[np.ndarray], s: float, room: int
) -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
    """Insert a midpoint in every edge longer than s (at most room); returns the new points,
    the carried per-point arrays (midpoints take the mean) and the midpoints' positions."""
    n = len(X)
    nxt = np.roll(np.arange(n), -1)
    ln = np.linalg.norm(X[nxt] - X, axis=1)
    sel = ln > s
    if not sel.any() or room <= 0:
        return X, extra, np.zeros(0, np.int64)
    idx = np.flatnonzero(sel)
    if len(idx) > room:
        keep = np.sort(idx[np.argsort(-ln[idx], kind="stable")[:room]])
        sel = np.zeros(n, bool)
        sel[keep] = True
        idx = keep
    shift = np.concatenate([[0], np.cumsum(sel)[:-1]])
    pos_old = np.arange(n) + shift
    pos_mid = pos_old[idx] + 1
    m = n + len(idx)

    def place(a: np.ndarray, mid: np.ndarray) -> np.ndarray:
        out = np.empty((m, *a.shape[1:]), a.dtype)
        out[pos_old] = a
        out[pos_mid] = mid
        return out

    Xn = place(X, 0.5 * (X[idx] + X[nxt[idx]]))
    extra = [place(x, 0.5 * (x[idx] + x[nxt[idx]])) for x in extra]
    return Xn, extra, pos_mid


def grow_curve(
    points: Any,
    *,
    iterations: int = 100,
    growth_rate: float = 0.02,
    rest_length: float | None = None,
    split_length: float | None = None,
    min_length: float | None = None,
    repulsion_radius: float | None = None,
    attraction: float = 0.5,
    repulsion: float = 0.5,
    noise: float = 0.0,
    noise_scale: float | None = None,
    direction: Any = None,
    direction_strength: float = 0.0,
    weights: Any = None,
    plane: Any = "auto",
    prevent_crossings: bool = True,
    time_step: float = 0.5,
    damping: float = 0.2,
    max_step: float | None = None,
    split: bool = True,
    rebuild_every: int = 1,
    max_vertices: int | None = None,
    seed: int = 0,
    progress: Progress | None = None,
) -> CurveGrowth:
    """Differential growth of a closed polyline (module docstring: model and guarantees).

    points: (m, 2) or (m, 3), m >= 3, the closed curve's vertices in order (last joins first).
    Lengths in the points' units; defaults as :func:`grow_surface` except repulsion_radius
    (default 2 * split_length; must be >= split_length). plane: "auto" (2D input, or 3D input projected on
    its least-squares plane and kept there), None (free 3D motion; no crossing test: curves in
    3D generically do not meet) or a normal (3,) (plane through the centroid). With a plane and
    prevent_crossings, the input must be simple and every step keeps it simple (exact test).
    weights (m,) in [0, 1] (0 freezes a vertex).

    Returns CurveGrowth (points float64 in the input's dimension, weights, source_index,
    stats {iterations, stop_reason, vertices_initial, vertices, splits, over_split, min_edge,
    max_edge, length_initial, length, length_growth, limiter_freezes, crossing_guard,
    rest_length, split_length, min_length, repulsion_radius, max_step, planar}).
    """
    arr = np.asarray(points, dtype=np.float64) if not isinstance(points, np.ndarray) else points
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise InvalidInput("points", f"must be (m, 2) or (m, 3), got shape {np.shape(points)}")
    dim = arr.shape[1]
    P = checks.points(arr, "points", min_count=3, dims=dim)
    n0 = len(P)
    opts = _common(iterations, attraction, repulsion, noise, direction_strength, time_step,
                   damping, rebuild_every, max_vertices, seed, progress)  # fmt: skip
    checks.vertex_cap(n0, opts["max_vertices"], "points")
    if dim == 2:
        X = np.concatenate([P, np.zeros((n0, 1))], axis=1)
        origin, basis = np.zeros(3), np.eye(3)
        planar = True
    else:
        X = P.copy()
        if plane is None:
            planar = False
            origin, basis = np.zeros(3), np.eye(3)
        else:
            normal = None if (isinstance(plane, str) and plane == "auto") else plane
            if isinstance(plane, str) and plane != "auto":
                raise InvalidInput("plane", f"must be 'auto', None or a normal, got {plane!r}")
            origin, basis = plane_frame(P, normal)
            X = X - np.outer((X - origin) @ basis[2], basis[2])  # onto the plane
            planar = True
    nxt = np.roll(np.arange(n0), -1)
    L, s, lo, R, step = _params(
        lengths=np.linalg.norm(X[nxt] - X, axis=1),
        rest_length=rest_length, split_length=split_length, min_length=min_length,
        repulsion_radius=repulsion_radius, default_radius=2.0, max_step=max_step,
    )  # fmt: skip
    if s > R:
        raise InvalidInput(
            "repulsion_radius", f"must be >= split_length = {s:g} (no-crossing rule), got {R:g}"
        )
    g = checks.number(growth_rate, "growth_rate", 0, 1)
    w = _weights(weights, n0)
    rest = np.full(n0, L)  # rest[i]: edge from point i to the next
    dvec = _direction(direction)
    scale = (
        8.0 * L
        if noise_scale is None
        else checks.number(noise_scale, "noise_scale", 0, lo_open=True)
    )
    field = _Noise(opts["seed"], scale) if opts["noise"] > 0 else None
    guard = planar and prevent_crossings

    def flat(Y: np.ndarray) -> np.ndarray:
        return Y[:, :2] if dim == 2 else (Y - origin) @ basis[:2].T

    if guard:
        hits = polyline_self_intersections(flat(X), closed=True)
        if len(hits):
            i, j = hits[0]
            raise InvalidInput("points", f"the curve crosses itself (segments {i} and {j})")
    nrm = basis[2]
    src = np.arange(n0, dtype=np.float64)  # carried through splits; midpoints become -1
    vel = np.zeros_like(X)
    length0 = float(np.linalg.norm(X[nxt] - X, axis=1).sum())
    stats: dict[str, Any] = {"splits": 0, "limiter_freezes": 0, "crossing_guard": 0}
    n_it = opts["iterations"]
    reason = "completed"
    done = 0
    since = opts["rebuild_every"]
    topo_changed = True
    pairs = np.zeros((0, 2), np.int64)
    for it in range(1, n_it + 1):
        n = len(X)
        idx = np.arange(n)
        E = np.stack([idx, np.roll(idx, -1)], axis=1)
        if opts["repulsion"] > 0 and (topo_changed or since >= opts["rebuild_every"]):
            reach = R + 2.0 * step * opts["rebuild_every"]
            pairs = cKDTree(X).query_pairs(reach, output_type="ndarray").astype(np.int64)
            if len(pairs):
                pairs = np.sort(pairs, axis=1)
                gap = pairs[:, 1] - pairs[:, 0]
                pairs = pairs[(gap != 1) & (gap != n - 1)]
            since = 0
        since += 1
        rest = _grow_rest(rest, g, 0.5 * (w + w[E[:, 1]]), 1.25 * s)
        force = _spring_forces(X, E, rest, opts["attraction"])
        force += _repulsion_forces(X, pairs, R, opts["repulsion"])
        if field is not None:
            force += (opts["noise"] * L) * field(X)
        if dvec is not None and opts["direction_strength"] != 0:
            force += (opts["direction_strength"] * L) * dvec
        vel = opts["damping"] * vel + opts["time_step"] * w[:, None] * force
        if planar:
            vel = vel - np.outer(vel @ nrm, nrm)
        vel = _clamp(vel, step)
        for _ in range(_MAX_LIMIT_ROUNDS):  # both rules only freeze: alternate to a fixed point
            vel, frozen = _limit_short(X, vel, E, lo)
            stats["limiter_freezes"] += frozen
            if not guard:
                break
            hits = polyline_self_intersections(flat(X + vel), closed=True)
            if len(hits) == 0:
                break
            seg = hits.ravel()
            ends = unique(np.concatenate([seg, (seg + 1) % n]))
            stats["crossing_guard"] += int(np.any(vel[ends] != 0, axis=1).sum())
            vel[ends] = 0.0
        else:  # pragma: no cover - only if the rounds run out
            vel[:] = 0.0
        X = X + vel
        if planar and dim == 2:
            X[:, 2] = 0.0
        topo_changed = False
        if split:
            for _ in range(_MAX_SPLIT_ROUNDS):
                room = opts["max_vertices"] - len(X)
                X, (vel, w, src, rest), mids = _split_curve(X, [vel, w, src, rest], s, room)
                if len(mids) == 0:
                    break
                src[mids] = -1.0
                rest[mids - 1] *= 0.5  # the split edge's first half (its start kept its index)
                rest[mids] = rest[mids - 1]
                stats["splits"] += len(mids)
                topo_changed = True
                if len(X) >= opts["max_vertices"]:
                    reason = "max_vertices"
                    break
        done = it
        if reason == "max_vertices":
            break
        if progress is not None and progress(it, n_it, len(X)) is False:
            reason = "cancelled"
            break
    n = len(X)
    nxt = np.roll(np.arange(n), -1)
    ln = np.linalg.norm(X[nxt] - X, axis=1)
    length = float(ln.sum())
    stats.update(
        iterations=done,
        stop_reason=reason,
        vertices_initial=n0,
        vertices=n,
        over_split=int((ln > s).sum()),
        min_edge=float(ln.min()),
        max_edge=float(ln.max()),
        length_initial=length0,
        length=length,
        length_growth=length / length0,
        rest_length=L,
        split_length=s,
        min_length=lo,
        repulsion_radius=R,
        max_step=step,
        planar=planar,
    )
    out = X[:, :2].copy() if dim == 2 else X
    return CurveGrowth(out, w, src.astype(np.int64), stats)
