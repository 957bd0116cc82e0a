"""Graph core vs the catalogue's own code, same process: plexus, EMST, space colonization.

The catalogue's code (Sez. 10, 12) is pure Python over mathutils.Vector (used here exactly
like the catalogue when the bpy wheel is importable; plain tuples with math.dist otherwise,
which is faster than Vector and so favours the naive side). bmesh calls are left out of the
naive side (edges are appended to a list), again in its favour.

Where a naive run would exceed ~60 s it is timed on a subset / a prefix and extrapolated:
plexus and all-pairs Kruskal by N^2 (their work is N^2/2 pair visits, sort aside: heap
Kruskal is N^2 log N, so N^2 under-estimates it); space colonization by the count of
node-attractor distance evaluations of the full run (naive per-evaluation rate x evaluations,
counted from the full vectorized run's birth/kill iterations).

Usage: python benchmarks/bench_graph.py [--quick] [--no-million]
Writes nothing; prints Markdown tables (copied into benchmarks/results_graph.md).
"""

from __future__ import annotations

import argparse
import heapq
import math
import os
import platform
import resource
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from recipes.colonize import space_colonization
from recipes.mst import euclidean_mst
from recipes.plexus import plexus
from recipes.scatter import in_ellipsoid

try:  # the catalogue's Vector, when the bpy wheel is there
    import bpy  # noqa: F401
    from mathutils import Vector

    def vec(p):
        return Vector(p)

    def dist(a, b):
        return (a - b).length

    NAIVE_KIND = "mathutils.Vector (as the catalogue)"
except ImportError:  # pragma: no cover

    def vec(p):
        return tuple(float(x) for x in p)

    dist = math.dist
    NAIVE_KIND = "tuples + math.dist"


def best(fn: Callable[[], object], repeat: int = 3) -> tuple[float, object]:
    out = None
    t_best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        t_best = min(t_best, time.perf_counter() - t)
    return t_best, out


# ---------------------------------------------------------------- the catalogue's code
def naive_plexus(verts: list, d_max: float) -> list:
    """Sez. 12.1 plexus_effect, bm.edges.new replaced by a list append."""
    edges = []
    for i, va in enumerate(verts):
        for j, vb in enumerate(verts):
            if j <= i:
                continue
            if dist(va, vb) < d_max:
                edges.append((i, j))
    return edges


def naive_kruskal(verts_list: list) -> list:
    """Sez. 12.4 kruskal_mst, verbatim but for (va - vb).length -> dist."""
    edges = []
    n = len(verts_list)
    for i in range(n):
        for j in range(i + 1, n):
            d = dist(verts_list[i], verts_list[j])
            heapq.heappush(edges, (d, i, j))
    parent = list(range(n))

    def find(x: int) -> int:
        while parent[x] != x:
            x = parent[x]
        return x

    mst = []
    while edges and len(mst) < n - 1:
        d, i, j = heapq.heappop(edges)
        ri, rj = find(i), find(j)
        if ri != rj:
            parent[ri] = rj
            mst.append((i, j))
    return mst


def naive_colonize(
    att: np.ndarray,
    root: np.ndarray,
    direction: np.ndarray,
    D: float,
    di: float,
    dk: float,
    gap: float,
    t_max: int,
    budget_s: float,
) -> tuple[int, int, int, float]:
    """Runions' rules as plain Python loops over every node per attractor (the Sez. 10.C
    pseudocode made to branch, with the same trunk phase and min-gap skip as
    recipes.colonize). Runs until done or budget_s. Returns (iterations, nodes, evaluations
    of the assignment scan, seconds)."""
    A = [vec(a) for a in att]
    nodes = [vec(root)]
    dirv = vec(direction)
    alive = [k for k in range(len(A)) if dist(A[k], nodes[0]) >= dk]
    in_trunk, trunk_done, tip = True, 0, 0
    evals = 0
    t0 = time.perf_counter()
    it = 0
    while alive and time.perf_counter() - t0 < budget_s:
        it += 1
        pull: dict[int, object] = {}
        for k in alive:  # nearest node of every attractor: scan every node
            a = A[k]
            bd, bi = math.inf, -1
            for i, v in enumerate(nodes):
                d = dist(a, v)
                if d < bd:
                    bd, bi = d, i
            evals += len(nodes)
            if bd < di:
                u = (a - nodes[bi]).normalized()
                pull[bi] = pull[bi] + u if bi in pull else u
        cand = []
        for i in sorted(pull):
            cand.append(nodes[i] + pull[i].normalized() * D)
        if pull:
            in_trunk = False
        if in_trunk and trunk_done < t_max:
            cand.append(nodes[tip] + dirv * D)
        if not cand:
            break
        ok = [all(dist(c, v) >= gap for v in nodes) for c in cand]
        surv = [c for c, o in zip(cand, ok, strict=True) if o]
        keep = []
        for j, c in enumerate(surv):
            if all(dist(c, surv[i]) >= gap for i in range(j)):
                keep.append(c)
        if not keep:
            break
        grew_trunk = in_trunk and trunk_done < t_max and ok[-1] and keep and keep[-1] is cand[-1]
        first = len(nodes)
        nodes.extend(keep)
        if grew_trunk:
            tip = len(nodes) - 1
            trunk_done += 1
        alive = [k for k in alive if all(dist(A[k], v) >= dk for v in nodes[first:])]
    return it, len(nodes), evals, time.perf_counter() - t0


def colonize_evaluations(res, n_att: int, iterations: int) -> int:
    """Assignment-scan evaluations a naive run would make for this result: for every
    iteration t, (attractors alive at its start) x (nodes existing at its start)."""
    t = np.arange(1, iterations + 1)
    nodes_at = np.searchsorted(np.sort(res.born), t, side="left")  # born < t
    killed_at = res.born[res.killed_by[~res.alive]]
    alive_at = n_att - np.searchsorted(np.sort(killed_at), t, side="left")
    return int((alive_at.astype(np.int64) * nodes_at).sum())


# ---------------------------------------------------------------- benchmarks
def d_for_neighbours(n: int, k: float = 10.0) -> float:
    """Radius with k expected neighbours per point for n uniform points in the unit cube."""
    return (3.0 * k / (4.0 * math.pi * n)) ** (1.0 / 3.0)


def bench_plexus(n: int, n_naive: int) -> list[str]:
    rng = np.random.default_rng(0)
    pts = rng.random((n, 3))
    d = d_for_neighbours(n)
    t_ours, g = best(lambda: plexus(pts, d))
    sub = pts[:n_naive]
    verts = [vec(p) for p in sub]
    t0 = time.perf_counter()
    e_naive = naive_plexus(verts, d)
    t_sub = time.perf_counter() - t0
    g_sub = plexus(sub, d)
    same = {tuple(x) for x in g_sub.edges.tolist()} == set(e_naive)
    t_naive = t_sub * (n / n_naive) ** 2
    return [
        f"| plexus, {n:,} pts, d_max {d:.4f} ({2 * g.n_edges / n:.1f} nbrs/pt) | "
        f"{t_naive:.1f} s (measured {t_sub:.2f} s on {n_naive:,} pts, x(N/n)^2) | "
        f"{t_ours * 1e3:.1f} ms | {t_naive / t_ours:,.0f}x | same edges on the subset: {same} |"
    ]


def bench_emst(n: int, n_naive: int) -> list[str]:
    pts = np.random.default_rng(1).random((n, 3))
    t_ours, _ = best(lambda: euclidean_mst(pts))
    sub = pts[:n_naive]
    verts = [vec(p) for p in sub]
    t0 = time.perf_counter()
    e_naive = naive_kruskal(verts)
    t_sub = time.perf_counter() - t0
    del verts
    l_naive = sum(np.linalg.norm(sub[i] - sub[j]) for i, j in e_naive)
    l_ours_sub = float(euclidean_mst(sub).lengths().sum())
    t_naive = t_sub * (n / n_naive) ** 2
    note = "measured" if n_naive == n else f"measured {t_sub:.2f} s on {n_naive:,} pts, x(N/n)^2"
    return [
        f"| EMST, {n:,} pts (3D) | {t_naive:.1f} s ({note}) | {t_ours * 1e3:.1f} ms | "
        f"{t_naive / t_ours:,.0f}x | length equal: {abs(l_naive - l_ours_sub) <= 1e-9 * l_naive} "
        f"(rel. diff {abs(l_naive - l_ours_sub) / l_naive:.1e}) |"
    ]


def bench_colonize(m: int, budget_s: float) -> list[str]:
    att = in_ellipsoid(m, radii=(1.0, 1.0, 1.5), seed=2)
    root = np.array([0.0, 0.0, -1.6])
    up = np.array([0.0, 0.0, 1.0])
    kw = dict(directions=up, step=0.02, influence_radius=0.2, kill_distance=0.04)
    t_ours, res = best(lambda: space_colonization(att, [root], **kw), repeat=2)
    t_max = int(np.linalg.norm(np.ptp(np.vstack([att, root]), axis=0)) / 0.02) + 1
    it, n_naive, evals, t_naive = naive_colonize(
        att, root, up, 0.02, 0.2, 0.04, 0.002, t_max, budget_s
    )
    t_prefix, pre = best(lambda: space_colonization(att, [root], max_iterations=it, **kw), 2)
    full_evals = colonize_evaluations(res, m, res.stats["iterations"])
    prefix_evals = colonize_evaluations(pre, m, it)
    rate = t_naive / evals
    t_full_naive = rate * full_evals
    return [
        f"| space colonization, {m:,} attractors, first {it} iterations | {t_naive:.1f} s "
        f"(measured; {n_naive:,} nodes) | {t_prefix * 1e3:.0f} ms ({pre.stats['nodes']:,} "
        f"nodes) | {t_naive / t_prefix:,.0f}x | scan count naive {evals:,} vs from ours "
        f"{prefix_evals:,} |",
        f"| space colonization, {m:,} attractors, full run ({res.stats['iterations']} it., "
        f"{res.stats['nodes']:,} nodes, stop: {res.stats['stop_reason']}) | "
        f"{t_full_naive / 60:.0f} min (extrapolated: {full_evals:.3g} evaluations x "
        f"{rate * 1e9:.0f} ns) | {t_ours:.2f} s | {t_full_naive / t_ours:,.0f}x | |",
    ]


def scaling(sizes: list[int]) -> list[str]:
    rows = []
    for n in sizes:
        pts = np.random.default_rng(n).random((n, 3))
        d = d_for_neighbours(n)
        t0 = time.perf_counter()
        g = plexus(pts, d)
        t_p = time.perf_counter() - t0
        del g
        t0 = time.perf_counter()
        m = euclidean_mst(pts)
        t_m = time.perf_counter() - t0
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2
        rows.append(
            f"| {n:,} | {t_p:.3f} s | {t_m:.2f} s | {m.lengths().sum():.2f} | {rss:.1f} GB |"
        )
        print(rows[-1], flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="small naive subsets (smoke test)")
    ap.add_argument("--no-million", action="store_true")
    args = ap.parse_args()
    q = args.quick
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, numpy {np.__version__}, naive: {NAIVE_KIND}"
    )
    print("| job | catalogue's code | ours | ratio | check |")
    print("|---|---|---|---|---|")
    for row in bench_plexus(20_000, 600 if q else 4_000):
        print(row, flush=True)
    for row in bench_emst(5_000, 600 if q else 5_000):
        print(row, flush=True)
    for row in bench_colonize(20_000, 5.0 if q else 45.0):
        print(row, flush=True)
    print(
        "\n| points (3D uniform) | plexus (~10 nbrs/pt) | EMST (Delaunay + csgraph) | "
        "EMST length | peak RSS so far |"
    )
    print("|---|---|---|---|---|")
    sizes = [10_000, 100_000] + ([] if args.no_million or q else [1_000_000])
    scaling(sizes)


if __name__ == "__main__":
    main()
