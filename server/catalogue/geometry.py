"""Example geometry for the catalogue's calls, computed at load and rounded so calls stay short.

A technique file asks for a point list instead of spelling it out:

    spine = { "$generate" = "helix_spine", samples = 96, rise = 0.03, twist_deg = 11.25, radius = 1.0 }

The loader replaces the table with `GENERATORS["helix_spine"](samples=96, ...)` (the same
`{"$...": ...}` marker convention as the wire format's `{"$attachment": "a0"}`). Units are metres
and degrees, as in every tool.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

GENERATE = "$generate"


def _r(v: float) -> float:
    return round(v, 4)


def helix_spine(
    samples: int, rise: float, twist_deg: float, radius: float, phase_deg: float = 0.0
) -> list[list[float]]:
    """Points of one helix strand (catalogue helix_spine): per sample, `rise` m up and
    `twist_deg` degrees around the z axis, at `radius` m from it."""
    tw, ph = math.radians(twist_deg), math.radians(phase_deg)
    return [
        [_r(radius * math.cos(i * tw + ph)), _r(radius * math.sin(i * tw + ph)), _r(i * rise)]
        for i in range(samples)
    ]


def lad_spine(n: int = 40) -> list[list[float]]:
    """The catalogue's Left Anterior Descending coronary: an S curve (m)."""
    pts = []
    for i in range(n):
        t = i / (n - 1)
        pts.append(
            [
                _r(0.02 * math.sin(t * math.pi)),
                _r(-0.01 * math.sin(t * 2 * math.pi)),
                _r(0.09 - t * 0.06),
            ]
        )
    return pts


def lad_radii(n: int = 40) -> list[float]:
    """The LAD's radii (m): 3 mm tapering by 1 - 0.6 t, one per lad_spine point."""
    return [_r(0.003 * (1.0 - (i / (n - 1)) * 0.6)) for i in range(n)]


def tropism_spine(steps: int = 40, step: float = 0.05, weight: float = 0.08) -> list[list[float]]:
    """A gravitropic branch by the catalogue's vector blending (Sez. 10):
    D = normalize((1 - W) L + W G) with G = (0, 0, -1), starting up and outwards."""
    pos = [0.0, 0.0, 0.0]
    d = [0.8, 0.0, 0.6]
    pts = [[0.0, 0.0, 0.0]]
    for _ in range(steps):
        b = [(1 - weight) * d[0], (1 - weight) * d[1], (1 - weight) * d[2] - weight]
        n = math.sqrt(sum(c * c for c in b))
        d = [c / n for c in b]
        pos = [p + step * c for p, c in zip(pos, d)]
        pts.append([_r(c) for c in pos])
    return pts


def oval_section(k: int = 24, ratio: float = 0.4) -> list[list[float]]:
    """The catalogue's oval handle section: (cos a, ratio sin a), scaled by the call's radius."""
    return [
        [_r(math.cos(a)), _r(ratio * math.sin(a))] for a in (2 * math.pi * j / k for j in range(k))
    ]


def handle_spine(n: int = 25) -> list[list[float]]:
    """A half-ring handle (m), as in the demo."""
    return [
        [_r(0.35 * math.cos(math.pi * t)), 0.0, _r(0.5 * math.sin(math.pi * t))]
        for t in (i / (n - 1) for i in range(n))
    ]


def s_spine(n: int = 24) -> list[list[float]]:
    """An S-shaped centre line 0.6 m long (m)."""
    return [
        [_r(0.25 * math.sin(2 * math.pi * t)), _r(0.6 * t), _r(0.12 * math.sin(math.pi * t))]
        for t in (i / (n - 1) for i in range(n))
    ]


def taper(n: int, radius: float, k: float) -> list[float]:
    """n radii (m) falling linearly from `radius` to `radius` (1 - k)."""
    return [_r(radius * (1.0 - k * i / (n - 1))) for i in range(n)]


GENERATORS: dict[str, Callable[..., Any]] = {
    f.__name__: f
    for f in (
        helix_spine,
        lad_spine,
        lad_radii,
        tropism_spine,
        oval_section,
        handle_spine,
        s_spine,
        taper,
    )
}
