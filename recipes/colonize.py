"""Space colonization: trees that grow toward attraction points (catalogue Sez. 10.C).

The technique: server/catalogue/techniques/space-colonization.toml.

Runions, Lane & Prusinkiewicz, "Modeling Trees with a Space Colonization Algorithm",
Eurographics Workshop on Natural Phenomena 2007. Each iteration:
1. every live attractor influences only its nearest tree node, if closer than the influence
   radius d_i (unlimited when None);
2. every influenced node v grows one child at v + D * normalize(sum of the unit vectors from
   v to its attractors), optionally blended with a tropism direction g:
   dir = normalize((1 - W) dir + W g) (the catalogue's vector blending, Sez. 10.A:
   server/catalogue/techniques/tropism.toml);
3. every attractor with a node closer than the kill distance d_k (< d_i) is removed.
While no attractor is within d_i of a root's tree, the root grows straight along its
initial direction (Runions' trunk phase), at most ``trunk_steps`` steps.

Stop rules (docs/facts.md: plain growth oscillates, regrowing the same child from ~118 iterations
on): a child closer than ``min_gap`` (default D/10) to an existing node or to an earlier
child of the same iteration is not added. The state then repeats exactly, so the run stops
when an iteration adds nothing ("no_progress"), when no node is influenced and no trunk can
grow ("no_growth"), when the attractors are gone ("attractors_exhausted"), or at
max_iterations / max_nodes.

Cost: the nearest node of every live attractor is kept incrementally — each iteration builds
a cKDTree over that iteration's new nodes only and queries the live attractors against it,
O(m log k); the proximity check uses a logarithmic-method KD index over all nodes. No
all-pairs search and no per-node Python loop.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from . import checks
from .errors import InvalidInput, LimitExceeded
from .graph import GrowingKDTree

#: Most attractors one run accepts.
MAX_ATTRACTORS = 1_000_000
#: Most roots.
MAX_ROOTS = 10_000
#: Default cap on the nodes a run may create.
MAX_NODES = 1_000_000


@dataclass
class ColonizationResult:
    """A grown forest.

    nodes (n, 3) float64 positions; parent (n,) int64 (-1 for roots); root (n,) int64 index
    of each node's root in the ``roots`` given; depth (n,) int64 hops from the root;
    born (n,) int64 the iteration that added each node (0 for roots: a growth order for
    build-up animations); alive (m,) bool, attractors never reached; killed_by (m,) int64,
    the node whose arrival within the kill distance removed each attractor (-1 if alive; it
    died at iteration born[killed_by]); stats (dict, below).
    """

    nodes: np.ndarray
    parent: np.ndarray
    root: np.ndarray
    depth: np.ndarray
    born: np.ndarray
    alive: np.ndarray
    killed_by: np.ndarray
    stats: dict[str, Any] = field(default_factory=dict)

    def edges(self) -> np.ndarray:
        """(n - roots, 2) int64 (parent, child) pairs."""
        child = np.flatnonzero(self.parent >= 0)
        return np.stack([self.parent[child], child], axis=1)


def _unit_rows(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def space_colonization(
    attractors: Any,
    roots: Any,
    directions: Any = None,
    step: float = 1.0,
    influence_radius: float | None = None,
    kill_distance: float | None = None,
    tropism: Any = None,
    tropism_weight: float = 0.0,
    max_iterations: int = 1000,
    max_nodes: int = MAX_NODES,
    trunk_steps: int | None = None,
    min_gap: float | None = None,
    progress: Callable[[int, int, int], bool] | None = None,
) -> ColonizationResult:
    """Grow a forest from roots toward attractors (Runions et al. 2007).

    attractors:       (m, 3) attraction points, 1 <= m <= 1,000,000 (model units).
    roots:            (r, 3) starting nodes, 1 <= r <= 10,000.
    directions:       (r, 3) or (3,) initial directions for the trunk phase; default: from
                      each root toward the attractors' centroid (+Z where they coincide).
    step:             D, the length of every new segment, > 0.
    influence_radius: d_i > kill_distance, or None / inf for unlimited influence.
    kill_distance:    d_k, 0 < d_k < d_i; default 2 D (Runions' choice), or d_i / 2 if that
                      is not below d_i.
    tropism:          (3,) direction g (normalized here); tropism_weight W in [0, 1].
    max_iterations:   1..100,000. max_nodes: 1..5,000,000 (LimitExceeded is not raised: the
                      run stops with stop_reason "max_nodes").
    trunk_steps:      most straight steps per root before it is influenced; default
                      enough to cross the attractors' bounding box (diagonal / D + 1).
    min_gap:          a child closer than this to an existing node is not added; default
                      D / 10; 0 disables the rule (then only max_iterations stops a cycle).
    progress:         called as progress(iteration, max_iterations, nodes) after each
                      iteration; returning False stops the run (stop_reason "cancelled"), an
                      exception it raises propagates (a host's cancellation).
    Returns ColonizationResult; stats: nodes, roots, iterations, stop_reason,
    attractors_total, attractors_left, leaves, branch_points (nodes with >= 2 children),
    segments (branch segments between roots/junctions/leaves), depth (max hops),
    total_length.
    """
    att = checks.points(attractors, "attractors", min_count=1)
    if len(att) > MAX_ATTRACTORS:
        raise LimitExceeded("attractors", f"has {len(att):,} points, at most {MAX_ATTRACTORS:,}")
    rts = checks.points(roots, "roots", min_count=1)
    if len(rts) > MAX_ROOTS:
        raise LimitExceeded("roots", f"has {len(rts):,} roots, at most {MAX_ROOTS:,}")
    D = checks.number(step, "step", lo=0.0, lo_open=True)
    if influence_radius is None or (
        isinstance(influence_radius, (int, float))
        and np.isinf(influence_radius)
        and influence_radius > 0
    ):
        di = np.inf
    else:
        di = checks.number(influence_radius, "influence_radius", lo=0.0, lo_open=True)
    if kill_distance is None:
        dk = 2.0 * D if di > 2.0 * D else di / 2.0
    else:
        dk = checks.number(kill_distance, "kill_distance", lo=0.0, lo_open=True)
    if not dk < di:
        raise InvalidInput("kill_distance", f"must be < influence_radius ({di:g}), got {dk:g}")
    W = checks.number(tropism_weight, "tropism_weight", lo=0.0, hi=1.0)
    g = None
    if tropism is not None and W > 0:
        g = np.asarray(tropism, dtype=np.float64).reshape(-1)
        if g.shape != (3,) or not np.isfinite(g).all() or np.linalg.norm(g) == 0:
            raise InvalidInput("tropism", "must be a non-zero 3D vector")
        g = g / np.linalg.norm(g)
    iters = checks.integer(max_iterations, "max_iterations", 1, 100_000)
    cap = checks.integer(max_nodes, "max_nodes", 1, 5_000_000)
    gap = D / 10.0 if min_gap is None else checks.number(min_gap, "min_gap", lo=0.0)
    if progress is not None and not callable(progress):
        raise InvalidInput("progress", "must be callable(iteration, max_iterations, nodes)")
    diag = float(np.linalg.norm(np.ptp(np.vstack([att, rts]), axis=0)))
    t_max = (
        int(diag / D) + 1
        if trunk_steps is None
        else checks.integer(trunk_steps, "trunk_steps", 0, 1_000_000)
    )
    r = len(rts)
    if directions is None:
        dirs = att.mean(axis=0) - rts
        zero = np.linalg.norm(dirs, axis=1) <= 1e-12 * max(diag, 1e-300)
        dirs[zero] = (0.0, 0.0, 1.0)
    else:
        dirs = np.asarray(directions, dtype=np.float64)
        if dirs.shape == (3,):
            dirs = np.broadcast_to(dirs, (r, 3)).copy()
        dirs = checks.points(dirs, "directions", min_count=r)
        if len(dirs) != r:
            raise InvalidInput(
                "directions", f"needs {r} directions (one per root), got {len(dirs)}"
            )
        zero = np.linalg.norm(dirs, axis=1) == 0
        if zero.any():
            raise InvalidInput(f"directions[{int(np.argmax(zero))}]", "must be non-zero")
    dirs = _unit_rows(dirs)

    m = len(att)
    index = GrowingKDTree()
    parent = np.full(max(1024, 2 * r), -1, np.int64)
    root_of = np.zeros_like(parent)
    depth = np.zeros_like(parent)
    born = np.zeros_like(parent)
    near_d = np.full(m, np.inf)
    near_i = np.full(m, -1, np.int64)
    alive = np.ones(m, bool)
    killed_by = np.full(m, -1, np.int64)
    tip = np.arange(r)  # the trunk tip of every root still in its trunk phase
    in_trunk = np.ones(r, bool)
    trunk_done = np.zeros(r, np.int64)

    def add_nodes(pos: np.ndarray, par: np.ndarray, rid: np.ndarray, dep: np.ndarray) -> None:
        nonlocal parent, root_of, depth, born
        start = len(index)
        end = start + len(pos)
        if end > len(parent):
            size = max(end, 2 * len(parent))
            parent = np.concatenate([parent, np.full(size - len(parent), -1, np.int64)])
            root_of = np.concatenate([root_of, np.zeros(size - len(root_of), np.int64)])
            depth = np.concatenate([depth, np.zeros(size - len(depth), np.int64)])
            born = np.concatenate([born, np.zeros(size - len(born), np.int64)])
        parent[start:end] = par
        root_of[start:end] = rid
        depth[start:end] = dep
        born[start:end] = it
        index.add(pos)
        # Nearest node of every live attractor: only the new nodes can improve it.
        live = np.flatnonzero(alive)
        if len(live):
            d, i = cKDTree(pos).query(att[live], k=1, distance_upper_bound=di, workers=-1)
            better = d < near_d[live]
            near_d[live[better]] = d[better]
            near_i[live[better]] = i[better] + start
            kill = live[near_d[live] < dk]
            alive[kill] = False
            killed_by[kill] = near_i[kill]

    it = 0
    add_nodes(rts, np.full(r, -1), np.arange(r), np.zeros(r, np.int64))
    reason = "max_iterations"
    for it in range(1, iters + 1):
        if not alive.any():
            reason, it = "attractors_exhausted", it - 1
            break
        nodes = index.points
        act = np.flatnonzero(alive & (near_d < di))
        grow = np.zeros(0, np.int64)
        new_dir = np.zeros((0, 3))
        if len(act):
            owner = near_i[act]
            u = _unit_rows(att[act] - nodes[owner])
            grow, inv = np.unique(owner, return_inverse=True)
            inv = inv.ravel()
            s = np.stack(
                [np.bincount(inv, weights=u[:, c], minlength=len(grow)) for c in range(3)], 1
            )
            norm = np.linalg.norm(s, axis=1)
            cancel = norm <= 1e-9 * np.bincount(inv, minlength=len(grow))
            if cancel.any():  # opposite pulls cancel: follow the first attractor
                first = np.full(len(grow), -1, np.int64)
                first[inv[::-1]] = np.arange(len(inv))[::-1]
                s[cancel] = u[first[cancel]]
            new_dir = _unit_rows(s)
            if g is not None:
                new_dir = _unit_rows((1.0 - W) * new_dir + W * g)
            # A root's tree that is influenced leaves its trunk phase for good.
            in_trunk[root_of[grow]] = False
        trunk = np.flatnonzero(in_trunk & (trunk_done < t_max))
        par = np.concatenate([grow, tip[trunk]])
        dirs_all = np.concatenate([new_dir, dirs[trunk]])
        if len(par) == 0:
            reason, it = "no_growth", it - 1
            break
        cand = index.points[par] + D * dirs_all
        keep = np.ones(len(cand), bool)
        if gap > 0:
            d, _ = index.nearest(cand, upper=gap)
            keep &= d >= gap
            sub = np.flatnonzero(keep)
            if len(sub) > 1:
                pairs = cKDTree(cand[sub]).query_pairs(gap, output_type="ndarray")
                if len(pairs):
                    keep[sub[pairs.max(axis=1)]] = False
        if not keep.any():
            reason, it = "no_progress", it - 1
            break
        kept = np.flatnonzero(keep)
        room = cap - len(index)
        full = len(kept) >= room
        kept = kept[:room]
        first_new = len(index)
        add_nodes(cand[kept], par[kept], root_of[par[kept]], depth[par[kept]] + 1)
        # Trunk tips that grew move forward.
        is_trunk = kept >= len(grow)
        tr = trunk[kept[is_trunk] - len(grow)]
        tip[tr] = first_new + np.flatnonzero(is_trunk)
        trunk_done[tr] += 1
        if full:
            reason = "max_nodes"
            break
        if progress is not None and progress(it, iters, len(index)) is False:
            reason = "cancelled"
            break
    n = len(index)
    nodes = index.points.copy()
    par_out = parent[:n].copy()
    children = np.bincount(par_out[par_out >= 0], minlength=n)
    is_break = (children != 1) | (par_out < 0)
    nonroot = np.flatnonzero(par_out >= 0)
    seg_len = np.linalg.norm(nodes[nonroot] - nodes[par_out[nonroot]], axis=1)
    stats = {
        "nodes": int(n),
        "roots": int(r),
        "iterations": int(it),
        "stop_reason": reason,
        "attractors_total": int(m),
        "attractors_left": int(alive.sum()),
        "leaves": int((children == 0).sum()),
        "branch_points": int((children >= 2).sum()),
        "segments": int(is_break[par_out[nonroot]].sum()),
        "depth": int(depth[:n].max()),
        "total_length": float(seg_len.sum()),
    }
    return ColonizationResult(
        nodes=nodes,
        parent=par_out,
        root=root_of[:n].copy(),
        depth=depth[:n].copy(),
        born=born[:n].copy(),
        alive=alive,
        killed_by=killed_by,
        stats=stats,
    )
