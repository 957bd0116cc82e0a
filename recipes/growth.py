"""Differential growth of triangle surfaces and closed curves (pure numpy/scipy, vectorized).

This module holds the model and its guarantees and re-exports the public names; the code:
:mod:`recipes.growth_surface` (grow_surface, its splits and flips), :mod:`recipes.growth_curve`
(grow_curve) and :mod:`recipes.growth_forces` (parameters, forces and motion rules both share).
The technique ("CRESCITA DIFFERENZIALE"): server/catalogue/techniques/differential-growth.toml.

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

from .growth_curve import CurveGrowth, grow_curve
from .growth_forces import DEFAULT_MAX_VERTICES, MAX_ITERATIONS, Progress
from .growth_surface import SurfaceGrowth, grow_surface

__all__ = [
    "DEFAULT_MAX_VERTICES",
    "MAX_ITERATIONS",
    "CurveGrowth",
    "Progress",
    "SurfaceGrowth",
    "grow_curve",
    "grow_surface",
]
