"""The graph tools against a real headless Blender: point clouds, graphs, trees, thick graphs.

Every check compares what Blender holds (read back with mesh_arrays) with an independent
answer: a brute-force pair scan, an O(n^2) Prim MST, Euler's formula for a triangulation, the
clip box's volume, scipy's convex hull, the core run again in this process, and Murray's law
recomputed here from the radii and parent links the tool used.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull
from scipy.spatial.distance import cdist, pdist, squareform

from recipes.colonize import space_colonization
from recipes.graph import dedupe_edges, tree_depths
from recipes.mesh import MeshArrays
from recipes.meshops import point_mesh_distance, triangulate
from recipes.mst import euclidean_mst
from recipes.scatter import inside_mesh
from server.bridge_client import BridgeError
from tests.bridge import test_code
from tests.bridge.test_code import run

# The code-enabled bridge (to call union_parts inside Blender), shared with test_code.
code_bridge = test_code.code_bridge
code_clean = test_code.code_clean

pytestmark = pytest.mark.blender


def arrays(bridge, name: str) -> MeshArrays:
    _, att = bridge.call("mesh_arrays", {"name": name})
    return MeshArrays(
        vertices=att["vertices"],
        corner_verts=att["corner_verts"],
        face_starts=att["face_starts"],
        face_sizes=att["face_sizes"],
        edges=att["edges"],
        material_indices=att["material_indices"] if len(att["material_indices"]) else None,
    )


def edge_set(edges: np.ndarray, n: int) -> set[tuple[int, int]]:
    return {tuple(e) for e in dedupe_edges(np.asarray(edges, np.int64), n).tolist()}


def scatter(bridge, **args) -> tuple[dict, np.ndarray]:
    res, _ = bridge.call("scatter_points", args)
    return res, arrays(bridge, res["name"]).vertices.astype(np.float64)


def prim_mst_length(pts: np.ndarray) -> float:
    """O(n^2) Prim over the complete graph: the reference EMST length."""
    d = squareform(pdist(pts))
    n = len(pts)
    best = d[0].copy()
    done = np.zeros(n, bool)
    done[0] = True
    total = 0.0
    for _ in range(n - 1):
        best[done] = np.inf
        j = int(np.argmin(best))
        total += best[j]
        done[j] = True
        best = np.minimum(best, d[j])
    return total


# ----------------------------------------------------------------------------- scatter_points


def test_scatter_points_fill_their_regions_as_asked(clean) -> None:
    res, pts = scatter(
        clean, mode="box", count=300, seed=3, center=[1, 2, 3], size=[2, 1, 0.5], name="Box"
    )
    assert res["stats"]["vertices"] == 300 and res["stats"]["faces"] == 0
    assert (np.abs(pts - [1, 2, 3]) <= np.array([1, 0.5, 0.25]) + 1e-6).all()
    _, again = scatter(clean, mode="box", count=300, seed=3, center=[1, 2, 3], size=[2, 1, 0.5])
    assert np.array_equal(pts, again)  # seeded: the same call gives the same points

    res, pts = scatter(clean, mode="box", count=200, min_spacing=0.05, size=[1, 1, 1], seed=1)
    assert pdist(pts).min() >= 0.05 * (1 - 1e-6)
    assert res["points"]["min_distance"] == pytest.approx(pdist(pts).min(), rel=1e-6)

    _, flat = scatter(clean, mode="box", count=100, size=[1, 1, 0], center=[0, 0, 0.7])
    assert np.all(flat[:, 2] == np.float32(0.7))

    _, ball = scatter(clean, mode="sphere", count=300, radii=[0.3, 0.2, 0.1], seed=2)
    assert (((ball / [0.3, 0.2, 0.1]) ** 2).sum(axis=1) <= 1 + 1e-5).all()
    _, shell = scatter(clean, mode="sphere_surface", count=200, radius=0.4, center=[1, 0, 0])
    assert np.abs(np.linalg.norm(shell - [1, 0, 0], axis=1) - 0.4).max() < 1e-6


def test_scatter_points_inside_and_on_a_closed_object(clean) -> None:
    clean.call("add_ellipsoid", {"semi_axes": [0.5, 0.3, 0.2], "subdivisions": 3, "name": "E"})
    mesh = arrays(clean, "E")
    _, inner = scatter(clean, mode="inside_object", object="E", count=300, seed=4)
    assert inside_mesh(mesh, inner).all()
    _, outer = scatter(clean, mode="on_surface", object="E", count=300, offset=0.01, seed=5)
    tris, _ = triangulate(mesh)
    d = point_mesh_distance(outer, mesh.vertices.astype(np.float64), tris)
    assert np.abs(d - 0.01).max() < 1e-4  # 1 cm out along the face normal
    assert not inside_mesh(mesh, outer).any()


# ----------------------------------------------------------------------------- connect_points


def test_emst_equals_the_core_and_a_brute_force_prim(clean) -> None:
    _, pts = scatter(clean, count=80, seed=11, name="Cloud")
    res, _ = clean.call("connect_points", {"points_object": "Cloud", "mode": "mst", "name": "T"})
    got = arrays(clean, "T")
    assert np.array_equal(got.vertices.astype(np.float64), pts)
    core = euclidean_mst(pts)
    assert edge_set(got.edges, len(pts)) == edge_set(core.edges, len(pts))
    length = prim_mst_length(pts)
    assert res["graph"]["total_length"] == pytest.approx(length, rel=1e-12)
    g = res["graph"]
    assert (g["nodes"], g["edges"], g["components"], g["is_tree"]) == (80, 79, 1, True)
    assert sum(g["degree_histogram"].values()) == 80
    assert sum(int(d) * c for d, c in g["degree_histogram"].items()) == 2 * 79


@pytest.mark.parametrize("k", [None, 3])
def test_plexus_links_exactly_the_pairs_closer_than_d_max(clean, k) -> None:
    _, pts = scatter(clean, count=150, seed=7, name="Cloud")
    args = {"points_object": "Cloud", "mode": "plexus", "d_max": 0.18, "name": "Plexus"}
    if k is not None:
        args["max_neighbors"] = k
    res, _ = clean.call("connect_points", args)
    got = edge_set(arrays(clean, res["name"]).edges, len(pts))
    d = squareform(pdist(pts))
    ii, jj = np.nonzero(np.triu(d < 0.18, 1))
    brute = set(zip(ii.tolist(), jj.tolist(), strict=True))
    if k is None:
        assert got == brute
    else:
        assert got <= brute
        deg = np.bincount(np.array(sorted(got)).ravel(), minlength=len(pts))
        assert deg.max() <= k
    assert res["graph"]["edges"] == len(got)
    assert res["graph"]["total_length"] == pytest.approx(sum(d[i, j] for i, j in got), rel=1e-9)


def test_delaunay_surface_edges_and_hull(clean) -> None:
    _, pts = scatter(clean, count=120, size=[1, 1, 0.2], seed=5, name="H")
    res, _ = clean.call("connect_points", {"points_object": "H", "mode": "delaunay"})
    h = len(ConvexHull(pts[:, :2]).vertices)
    # Euler: a triangulation of n points with h on the hull has 2n - h - 2 triangles.
    assert res["stats"]["faces"] == 2 * 120 - h - 2 and res["connect"]["output"] == "triangles"
    assert res["stats"]["boundary_edges"] == h and res["stats"]["is_manifold"]
    tri = arrays(clean, res["name"])
    v = tri.vertices.astype(np.float64)
    f = tri.corner_verts.reshape(-1, 3)
    up = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])[:, 2]
    assert (up > 0).all()  # every triangle faces +Z

    res, _ = clean.call(
        "connect_points", {"points_object": "H", "mode": "delaunay", "delaunay_dim": 3, "name": "E"}
    )
    assert res["graph"]["components"] == 1 and res["graph"]["cycle_rank"] > 0
    res, _ = clean.call(
        "connect_points",
        {"points_object": "H", "mode": "delaunay", "delaunay_dim": 3, "hull": True, "name": "X"},
    )
    s = res["stats"]
    assert s["watertight"] and s["closed_shells"] == 1
    assert s["volume"] == pytest.approx(ConvexHull(pts).volume, rel=1e-5)


def test_voronoi_cells_are_closed_and_fill_the_clip_box(clean) -> None:
    _, pts = scatter(clean, count=40, seed=9, name="Seeds")
    lo, hi = [-0.55, -0.55, -0.55], [0.55, 0.6, 0.65]
    res, _ = clean.call(
        "connect_points",
        {"points_object": "Seeds", "mode": "voronoi", "clip_min": lo, "clip_max": hi},
    )
    s, c = res["stats"], res["connect"]
    assert c["cells"] == 40 and s["closed_shells"] == 40 and s["parts"] == 40
    assert s["boundary_edges"] == 0 and s["non_manifold_edges"] == 0
    # With no gap, neighbouring cells share their corners' positions: a reader that merges
    # vertices by position (any STL reader) sees walls with four faces, so the whole is not
    # watertight, though each of the 40 cells is a closed shell.
    assert not s["watertight"] and s["coincident_vertices"] > 0
    box = float(np.prod(np.subtract(hi, lo)))
    assert c["clip_volume"] == pytest.approx(box, rel=1e-12)
    assert c["cell_volume_total"] == pytest.approx(box, rel=1e-5)
    assert s["volume"] == pytest.approx(box, rel=1e-5)
    # Each cell holds its own seed and only points nearer to it than to any other seed.
    mesh = arrays(clean, res["name"])
    probe = np.random.default_rng(0).uniform(lo, hi, (400, 3))
    owner = np.argmin(cdist(probe, pts), axis=1)
    for cell in range(0, 40, 7):
        faces = mesh.material_indices == cell
        sub = MeshArrays.from_faces(mesh.vertices, mesh.corner_verts.reshape(-1, 3)[faces])
        assert inside_mesh(sub, pts[cell : cell + 1], check=False).all()
        assert (inside_mesh(sub, probe, check=False) == (owner == cell)).all()

    res, _ = clean.call(
        "connect_points", {"points_object": "Seeds", "mode": "voronoi", "gap": 0.02, "name": "G"}
    )
    assert res["stats"]["watertight"] and res["connect"]["cells"] == res["stats"]["closed_shells"]
    assert res["connect"]["cell_volume_total"] < res["connect"]["clip_volume"]

    # Clipped to a sphere (the circumscribed polyhedron of 128 tangent planes), seeds as a list.
    res, _ = clean.call(
        "connect_points",
        {"points": pts.tolist(), "mode": "voronoi", "clip": "sphere", "clip_radius": 1.0,
         "clip_center": [0, 0, 0], "name": "Ball"},
    )  # fmt: skip
    c = res["connect"]
    # No gap: the cells share corner positions, so the whole is not watertight for a reader.
    assert res["stats"]["closed_shells"] == c["cells"] == 40 and not res["stats"]["watertight"]
    assert c["cell_volume_total"] == pytest.approx(c["clip_volume"], rel=1e-5)
    assert c["clip"]["sphere_volume"] < c["clip_volume"] < 1.03 * c["clip"]["sphere_volume"]


# ----------------------------------------------------------------------------- colonization

ROOT = {"position": [0.0, 0.0, -1.6], "direction": [0.0, 0.0, 1.0]}
GROW = {"step": 0.1, "influence_radius": 0.6, "kill_distance": 0.2}


def grow(bridge, n: int = 200, seed: int = 1, name: str = "Tree") -> tuple[dict, np.ndarray]:
    _, att = scatter(bridge, mode="sphere", count=n, radii=[1, 1, 1.5], seed=seed, name="Att")
    res, _ = bridge.call(
        "space_colonization", {"attractors_object": "Att", "roots": [ROOT], **GROW, "name": name}
    )
    return res, att


def test_space_colonization_is_the_core_tree_with_consistent_statistics(clean) -> None:
    res, att = grow(clean)
    core = space_colonization(att, [ROOT["position"]], directions=[ROOT["direction"]], **GROW)
    c = res["colonization"]
    assert {k: c[k] for k in core.stats if k in c and k != "total_length"} == {
        k: v for k, v in core.stats.items() if k in c and k != "total_length"
    }
    tree = arrays(clean, "Tree")
    assert np.abs(tree.vertices - core.nodes).max() < 1e-6
    assert edge_set(tree.edges, c["nodes"]) == edge_set(core.edges(), c["nodes"])
    # Statistics consistent with the tree itself.
    n = c["nodes"]
    assert res["stats"]["vertices"] == n and res["graph"]["edges"] == n - 1
    assert res["graph"]["is_tree"] and c["roots"] == 1
    kids = np.bincount(core.parent[core.parent >= 0], minlength=n)
    assert c["leaves"] == int((kids == 0).sum()) and c["branch_points"] == int((kids >= 2).sum())
    assert c["depth"] == int(tree_depths(core.parent).max())
    assert c["attractors_total"] == 200 and 0 <= c["attractors_left"] < 200
    assert c["stop_reason"] in {"attractors_exhausted", "no_progress", "no_growth"}
    assert c["total_length"] == pytest.approx(res["graph"]["total_length"], rel=1e-5)
    assert set(res["attributes"]) == {"bp_parent", "bp_root", "bp_born"}


def test_space_colonization_with_generated_attractors_and_point_roots(clean) -> None:
    res, _ = clean.call(
        "space_colonization",
        {
            "attractor_count": 150,
            "attractor_radii": [0.5, 0.5, 0.5],
            "roots": [[0, 0, -0.7], {"position": [0, 0, 0.7]}],
            "step": 0.05,
            "influence_radius": 0.3,
            "kill_distance": 0.1,
            "max_iterations": 5,
        },
    )
    c = res["colonization"]
    assert c["roots"] == 2 and c["iterations"] <= 5 and res["graph"]["components"] == 2
    assert c["stop_reason"] == "max_iterations" or c["attractors_left"] == 0


# ----------------------------------------------------------------------------- sweep_graph


def murray_check(parent: np.ndarray, radii: np.ndarray, n: float) -> float:
    """max over forks of |r_p^n - sum r_c^n| / r_p^n, recomputed here."""
    child = np.flatnonzero(parent >= 0)
    sums = np.zeros(len(parent))
    np.add.at(sums, parent[child], radii[child] ** n)
    kids = np.bincount(parent[child], minlength=len(parent))
    forks = kids >= 2
    return float(np.max(np.abs(radii[forks] ** n - sums[forks]) / radii[forks] ** n))


def test_sweep_graph_joins_a_tree_into_one_watertight_mesh_obeying_murray(clean) -> None:
    grow(clean, n=120)
    res, att = clean.call(
        "sweep_graph", {"graph_object": "Tree", "root_radius": 0.08, "segments": 8, "name": "T"}
    )
    s, w = res["stats"], res["sweep"]
    assert w["joined"] and w["solver_used"] == "MANIFOLD"
    assert s["watertight"] and s["boundary_edges"] == 0 and s["non_manifold_edges"] == 0
    assert s["parts"] == 1 and s["closed_shells"] == 1 and s["volume"] > 0
    assert s["volume"] < w["parts_volume_sum"]  # overlaps counted once: a real union
    parent, radii = att["parent"], att["radii"]
    assert radii[parent < 0].tolist() == [pytest.approx(0.08)]
    assert w["bifurcations"] == int((np.bincount(parent[parent >= 0]) >= 2).sum()) > 3
    assert murray_check(parent, radii, 3.0) < 1e-12 and w["murray_residual_max"] < 1e-12
    # The solid encloses the tree: every node but the leaves (on the end caps) lies inside.
    mesh = arrays(clean, "T")
    inner = np.bincount(parent[parent >= 0], minlength=len(parent)) > 0
    assert inside_mesh(mesh, att["nodes"][inner]).all()
    # Plants: Murray with n = 2 (area preserving), tubes not joined: one closed shell each.
    res, att = clean.call(
        "sweep_graph",
        {"graph_object": "Tree", "murray_exponent": 2.0, "leaf_radius": 0.01, "join": False},
    )
    w = res["sweep"]
    assert not w["joined"] and res["stats"]["closed_shells"] == w["tubes"] + w["junction_spheres"]
    parent, radii = att["parent"], att["radii"]
    assert murray_check(parent, radii, 2.0) < 1e-12
    leaves = int((np.bincount(parent[parent >= 0], minlength=len(parent)) == 0).sum())
    # Area preserved at every fork: the root's cross-section is the leaves' together.
    assert radii[parent < 0][0] == pytest.approx(0.01 * np.sqrt(leaves), rel=1e-9)


def test_sweep_graph_of_an_mst_by_edges_and_of_a_cyclic_graph_uniformly(clean) -> None:
    scatter(clean, count=30, seed=2, name="Cloud")
    clean.call("connect_points", {"points_object": "Cloud", "mode": "mst", "name": "M"})
    res, att = clean.call(
        "sweep_graph", {"graph_object": "M", "pieces": "edge", "leaf_radius": 0.01, "segments": 6}
    )
    assert res["stats"]["watertight"] and res["stats"]["parts"] == 1
    assert res["sweep"]["tubes"] == 29 and "lowest z" in res["sweep"]["parent_links"]
    assert att["parent"][int(np.argmin(att["nodes"][:, 2]))] == -1  # rooted at its lowest point
    clean.call(
        "connect_points", {"points_object": "Cloud", "mode": "plexus", "d_max": 0.35, "name": "P"}
    )
    res, _ = clean.call(
        "sweep_graph",
        # 12 sides: with 6 or 8 the tubes of this cyclic graph meet at a point somewhere, and
        # the union is refused as not closed for an outside reader (it was wrongly called
        # watertight before positions were checked).
        {"graph_object": "P", "radius_mode": "uniform", "radius": 0.01, "segments": 12},
    )
    s = res["stats"]
    assert s["watertight"] and res["sweep"]["joined"]
    assert s["parts"] <= res["sweep"]["components"]


def test_a_graph_from_a_point_list_is_rebuilt_from_its_recipe(clean) -> None:
    """The recipe holds the validated arguments, the cloud kept by reference (file, shape,
    digest); edit_object re-runs it with one argument changed."""
    pts = np.random.default_rng(4).random((300, 3))
    res, _ = clean.call(
        "connect_points", {"points": pts.tolist(), "mode": "plexus", "d_max": 0.1, "name": "P"}
    )
    recipe = clean.call("object_info", {"name": "P"})[0]["recipe"]
    args = recipe["args"]
    assert args["points"]["shape"] == [300, 3] and args["neighbor_rule"] == "both"
    edited, _ = clean.call(
        "edit_object", {"name": "P", "args": {**args, "d_max": 0.15}, "changed": ["d_max"]}
    )
    d = squareform(pdist(pts))
    assert edited["after"]["stats"]["edges"] == int(np.triu(d < 0.15, 1).sum())
    assert res["stats"]["edges"] == int(np.triu(d < 0.1, 1).sum())


# ----------------------------------------------------------------------------- bad input


def _points_box(clean) -> None:
    scatter(clean, count=20, seed=1, name="Cloud")


BAD = [
    ("scatter_points", {"mode": "box", "count": 0}, "invalid_input", "count"),
    ("scatter_points", {"mode": "inside_object", "object": "Nope", "count": 5}, "not_found", "object"),
    ("scatter_points", {"mode": "on_surface", "object": "Cloud", "count": 5}, "invalid_input", "object"),
    ("scatter_points", {"mode": "box", "count": 1000, "min_spacing": 0.5}, "invalid_input", "count"),
    ("connect_points", {"points": [], "mode": "mst"}, "invalid_input", "points"),
    ("connect_points", {"points_object": "Nope", "mode": "mst"}, "not_found", "points_object"),
    ("connect_points", {"points_object": "Cloud", "mode": "plexus", "d_max": 0}, "invalid_input", "d_max"),
    ("connect_points", {"points_object": "Cloud", "mode": "plexus", "d_max": -1}, "invalid_input", "d_max"),
    ("connect_points", {"points_object": "Cloud", "mode": "plexus"}, "invalid_input", "d_max"),
    (
        "connect_points",
        {"points": [[0, 0, 0], [1, 1, 1], [2, 2, 2]], "mode": "delaunay"},
        "invalid_input",
        "points",
    ),
    (
        "connect_points",
        {"points_object": "Cloud", "mode": "voronoi", "clip_min": [0, 0, 0], "clip_max": [0.1, 0.1, 0.1]},
        "invalid_input",
        "points_object",
    ),
    (
        "space_colonization",
        {"attractors_object": "Cloud", "roots": [[0, 0, 0]], "influence_radius": 0.1, "kill_distance": 0.1},
        "invalid_input",
        "kill_distance",
    ),
    (
        "space_colonization",
        {"attractors_object": "Cloud", "roots": [[0, 0, 0]], "influence_radius": 0.1, "kill_distance": 0.3},
        "invalid_input",
        "kill_distance",
    ),
    ("space_colonization", {"attractors": [], "roots": [[0, 0, 0]]}, "invalid_input", "attractors"),
    ("space_colonization", {"attractors_object": "Nope", "roots": [[0, 0, 0]]}, "not_found", "attractors_object"),
    ("space_colonization", {"attractors_object": "Cloud", "roots": []}, "invalid_input", "roots"),
    ("sweep_graph", {"graph_object": "Nope"}, "not_found", "graph_object"),
    ("sweep_graph", {"graph_object": "Cloud"}, "invalid_input", "graph_object"),
]  # fmt: skip


@pytest.mark.parametrize(("op", "args", "etype", "field"), BAD)
def test_bad_input_is_refused_by_name_and_changes_nothing(clean, op, args, etype, field) -> None:
    _points_box(clean)
    before, _ = clean.call("scene_info")
    memory, _ = clean.call("memory_stats")
    with pytest.raises(BridgeError) as exc:
        clean.call(op, args)
    assert (exc.value.etype, exc.value.field) == (etype, field), exc.value.message
    after, _ = clean.call("scene_info")
    assert after["objects"] == before["objects"]
    assert clean.call("memory_stats")[0]["datablocks"] == memory["datablocks"]


def test_murray_on_a_graph_with_cycles_is_refused_and_changes_nothing(clean) -> None:
    _points_box(clean)
    clean.call(
        "connect_points",
        {"points_object": "Cloud", "mode": "delaunay", "delaunay_dim": 3, "name": "D"},
    )
    before, _ = clean.call("scene_info")
    with pytest.raises(BridgeError) as exc:
        clean.call("sweep_graph", {"graph_object": "D"})
    assert exc.value.field == "graph_object" and "cycles" in exc.value.message
    assert clean.call("scene_info")[0]["objects"] == before["objects"]


UNION_CHECK = """
import bpy
from recipes.errors import ToolError
from blender_bridge.booleans import union_parts
from recipes.mesh import MeshArrays
from recipes.primitives import icosphere

a = icosphere(0.5, 2, (0, 0, 0))
far = icosphere(0.5, 2, (3, 0, 0))
near = icosphere(0.5, 2, (0.6, 0.1, 0.05))
out = {}
for key, parts in (("apart", [a, far]), ("one_mesh", [MeshArrays.concatenate([a, near])])):
    try:
        me, info = union_parts(parts, expected_pieces=1)
        out[key] = ["joined", info["solver_used"]]
        bpy.data.meshes.remove(me)
    except ToolError as exc:
        out[key] = ["refused", exc.message]
me, info = union_parts([a, near], expected_pieces=1)
out["overlap"] = ["joined", info["solver_used"], info["parts_volume_sum"]]
bpy.data.meshes.remove(me)
result = out
"""


def test_a_union_that_did_not_merge_is_refused_never_reported_joined(code_clean) -> None:
    """union_parts itself, inside Blender: two spheres that do not touch cannot become one
    piece (both solvers are tried, then the call is refused); one mesh holding two
    overlapping shells comes back from MANIFOLD unchanged (2 shells, "watertight"), which the
    piece count catches; two overlapping parts join."""
    out = run(code_clean, UNION_CHECK)["result"]
    assert out["apart"][0] == "refused" and "not merged" in out["apart"][1]
    assert "MANIFOLD" in out["apart"][1] and "EXACT" in out["apart"][1]
    assert out["one_mesh"][0] == "refused" or out["one_mesh"][1] == "EXACT"
    assert out["overlap"][:2] == ["joined", "MANIFOLD"]
