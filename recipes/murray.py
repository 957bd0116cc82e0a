"""Branch radii by Murray's law (catalogue Sez. 13): r_parent^n = sum of r_child^n.

Murray, "The physiological principle of minimum work: I. The vascular system and the cost of
blood volume", PNAS 12(3), 1926: n = 3 for blood vessels (the catalogue's coronary tree).
Plants follow n ~ 2 to 2.5 (n = 2 is Leonardo da Vinci's rule: cross-section area is
conserved at a fork). The technique (Sez. 13, graph + Murray radii):
server/catalogue/techniques/graph-loft.toml.

Computed from the leaves up: every leaf gets r_leaf^n, and each node's r^n is the sum of its
children's (a node with one child keeps its child's radius, so a chain has constant radius
between forks). Processing runs level by level from the deepest (one np.add.at per level, so
each node's value is final before its parent reads it), never a per-node recursion. The law
is homogeneous, so scaling every radius by one factor keeps it: ``root_radius`` rescales each
tree so that its root gets that radius.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import checks
from .errors import InvalidInput
from .graph import tree_depths


def murray_radii(
    parent: Any,
    root_radius: Any = None,
    leaf_radius: Any = None,
    exponent: float = 3.0,
) -> np.ndarray:
    """Radius (n,) float64 of every node of a forest by Murray's law.

    parent:      (n,) int, -1 for roots (e.g. ColonizationResult.parent).
    root_radius: scalar or one value per root (in order of the roots' node indices), > 0:
                 each tree is scaled so its root has this radius. Exclusive with leaf_radius.
    leaf_radius: scalar or (n,) (only leaves' entries are read), > 0: the leaves' radii, the
                 rest follows. Default (neither given): leaves 1.0.
    exponent:    Murray exponent n in [1, 4] (3 vessels, ~2-2.5 plants).
    Units: the radii are in the unit of the given radius.
    """
    p = np.asarray(parent)
    depth = tree_depths(p, "parent")
    p = p.astype(np.int64)
    n = len(p)
    if n == 0:
        raise InvalidInput("parent", "needs at least 1 node")
    k = checks.number(exponent, "exponent", lo=1.0, hi=4.0)
    if root_radius is not None and leaf_radius is not None:
        raise InvalidInput("leaf_radius", "give root_radius or leaf_radius, not both")
    children = np.bincount(p[p >= 0], minlength=n)
    leaf = children == 0
    lr = np.ones(n)
    if leaf_radius is not None:
        given = np.asarray(leaf_radius, dtype=np.float64)
        if given.ndim == 0:
            given = np.full(n, float(given))
        if given.shape != (n,):
            raise InvalidInput("leaf_radius", f"needs 1 or {n} values, got {given.size}")
        lr[leaf] = checks.positive_array(given[leaf], "leaf_radius", int(leaf.sum()))
    power = np.where(leaf, lr**k, 0.0)
    order = np.argsort(-depth, kind="stable")
    levels = np.split(order, np.flatnonzero(np.diff(-depth[order])) + 1)
    for level in levels:
        if depth[level[0]] == 0:
            break
        np.add.at(power, p[level], power[level])
    radius = power ** (1.0 / k)
    if root_radius is not None:
        roots = np.flatnonzero(p < 0)
        target = checks.positive_array(root_radius, "root_radius", len(roots))
        # Root of every node: follow the levels downward (parents before children).
        root_of = np.full(n, -1, np.int64)
        root_of[roots] = np.arange(len(roots))
        for level in levels[::-1]:
            if depth[level[0]] == 0:
                continue
            root_of[level] = root_of[p[level]]
        radius = radius * (target / radius[roots])[root_of]
    return radius


def murray_residual(parent: Any, radius: Any, exponent: float = 3.0) -> np.ndarray:
    """Relative residual (n,) |r^n - sum children r^n| / r^n at every node with children
    (0 elsewhere): a check of Murray's law on any radii."""
    p = np.asarray(parent, dtype=np.int64)
    r = np.asarray(radius, dtype=np.float64)
    k = float(exponent)
    sums = np.zeros(len(p))
    np.add.at(sums, p[p >= 0], r[p >= 0] ** k)
    has = np.bincount(p[p >= 0], minlength=len(p)) > 0
    return np.where(has, np.abs(r**k - sums) / r**k, 0.0)
