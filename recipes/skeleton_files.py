"""Skeleton files: centre-lines with radii (SWC, CSV, JSON) read into nodes, links and radii.

Formats (coordinates and radii in the file's unit; `unit_scale` turns them into metres):

- SWC (Cannon et al., J. Neurosci. Methods 84, 1998; the NeuroMorpho.org convention): one
  sample per line, ``id type x y z radius parent``, whitespace-separated, ``#`` starts a
  comment; parent -1 marks a root, and every parent is listed before its children. Type 1 is
  the soma (2 axon, 3 basal dendrite, 4 apical dendrite). NeuroMorpho.org files are in
  micrometres, hence SWC's default scale of 1e-6 m per unit.
- CSV: a header naming the columns x, y, z, radius, parent (in any order; other columns are
  ignored), then one node per row; parent is -1 for a root, else the 0-based row index of the
  parent among the data rows (any order, cycles refused).
- JSON: ``{"nodes": [[x, y, z], ...], "edges": [[i, j], ...] | "parent": [...],
  "radii": [...]}`` with 0-based indices; exactly one of edges (any graph) and parent (a
  forest); radii optional.

Errors name the file and the line (SWC, CSV) or the key and index (JSON) at fault. Sizes are
checked before anything large is allocated: the file's bytes first, then at most
`max_nodes` + 1 rows are parsed (a longer file is refused), a JSON list's length before it
becomes an array.
"""

from __future__ import annotations

import io
import json
import warnings
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from . import checks
from .errors import InvalidInput, LimitExceeded

#: Skeleton formats and the suffix of each.
SKELETON_SUFFIXES = {"swc": ".swc", "csv": ".csv", "json": ".json"}
#: Metres per file unit when the call gives none: SWC is in micrometres (NeuroMorpho.org).
DEFAULT_UNIT_SCALE = {"swc": 1e-6, "csv": 1.0, "json": 1.0}
#: Largest SWC or CSV file read (bytes): ~5 million SWC lines.
MAX_SKELETON_BYTES = 256 << 20
#: Largest JSON file read (bytes): json.loads builds Python lists, ~20x the text in memory.
MAX_JSON_BYTES = 64 << 20
#: A JSON graph's edges may number this many times its node cap.
EDGES_PER_NODE = 8
#: Largest coordinate (m) after scaling, as for point lists (contracts.arrays.ArraySpec).
MAX_ABS = 1e6

_SWC_COLS = ("id", "type", "x", "y", "z", "radius", "parent")
_CSV_COLS = ("x", "y", "z", "radius", "parent")


class Skeleton(NamedTuple):
    """A skeleton read from a file, in metres."""

    nodes: np.ndarray  #: (n, 3) float64, m
    edges: np.ndarray  #: (e, 2) int64, (parent, child) rows where parent links are known
    parent: np.ndarray | None  #: (n,) int64 row index of each node's parent, -1 roots
    radii: np.ndarray | None  #: (n,) float64, m
    types: np.ndarray | None  #: (n,) int64 SWC structure type (1 soma), SWC only


def read_skeleton(
    path: Path, fmt: str, unit_scale: float | None, max_nodes: int, field: str = "path"
) -> Skeleton:
    """The skeleton in `path` (format `fmt`: swc, csv or json), scaled to metres.

    unit_scale: metres per file unit (None: DEFAULT_UNIT_SCALE[fmt]). Refused with
    InvalidInput / LimitExceeded on `field`: a missing file, one over MAX_SKELETON_BYTES
    (MAX_JSON_BYTES for JSON) before it is read, more than max_nodes nodes, and every rule of
    the format (the message names the line or key)."""
    if fmt not in SKELETON_SUFFIXES:
        raise InvalidInput("format", f"must be one of {', '.join(SKELETON_SUFFIXES)}")
    scale = DEFAULT_UNIT_SCALE[fmt] if unit_scale is None else float(unit_scale)
    if not (np.isfinite(scale) and scale > 0):
        raise InvalidInput("unit_scale", f"must be a finite number > 0, got {unit_scale!r}")
    if not path.is_file():
        raise InvalidInput(field, f"no such file {path.name!r} under the allowed directories")
    size = path.stat().st_size
    cap = MAX_JSON_BYTES if fmt == "json" else MAX_SKELETON_BYTES
    if size > cap:
        raise LimitExceeded(
            field, f"{path.name!r} has {size:,} bytes; a {fmt} file at most {cap:,}"
        )
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInput(field, f"cannot read {path.name!r}: {exc}") from None
    reader = {"swc": parse_swc, "csv": parse_csv, "json": parse_json}[fmt]
    sk = reader(text, path.name, max_nodes, field)
    nodes = sk.nodes * scale
    big = np.abs(nodes).max(axis=1) > MAX_ABS
    if big.any():
        raise InvalidInput(
            field,
            f"{path.name!r}: node {int(np.argmax(big))} lies {np.abs(nodes).max():.3g} m from "
            f"the origin at unit_scale {scale:g}; at most {MAX_ABS:g} m",
        )
    radii = None if sk.radii is None else sk.radii * scale
    return Skeleton(nodes, sk.edges, sk.parent, radii, sk.types)


# -- SWC ---------------------------------------------------------------------------------------


def parse_swc(text: str, name: str, max_nodes: int, field: str = "path") -> Skeleton:
    """An SWC text (file units, unscaled). Parent links are row indices; see the module."""
    rows = _load_rows(text, name, max_nodes, field, len(_SWC_COLS), None, None)
    n = len(rows)

    def fail(row: int, message: str) -> InvalidInput:
        return InvalidInput(field, f"{name!r} line {_line_of(text, row)}: {message}")

    ints = rows[:, [0, 1, 6]]
    bad = ints != np.round(ints)
    if bad.any():
        r, c = (int(i) for i in np.argwhere(bad)[0])
        raise fail(r, f"{('id', 'type', 'parent')[c]} must be an integer, got {ints[r, c]:g}")
    ids = rows[:, 0].astype(np.int64)
    types = rows[:, 1].astype(np.int64)
    parent_id = rows[:, 6].astype(np.int64)
    _check_values(rows[:, 2:6], fail)
    if (ids < 0).any():
        r = int(np.argmax(ids < 0))
        raise fail(r, f"id must be >= 0, got {ids[r]}")
    order = np.argsort(ids, kind="stable")
    sid = ids[order]
    dup = np.flatnonzero(sid[1:] == sid[:-1])
    if len(dup):
        # The later of each equal pair is the redefinition; report the first such line.
        later = np.maximum(order[dup], order[dup + 1])
        k = int(np.argmin(later))
        first = int(min(order[dup[k]], order[dup[k] + 1]))
        raise fail(int(later[k]), f"id {ids[first]} is defined twice (first on line "
                   f"{_line_of(text, first)})")  # fmt: skip
    root = parent_id == -1
    if (parent_id < -1).any():
        r = int(np.argmax(parent_id < -1))
        raise fail(r, f"parent must be -1 (a root) or an id, got {parent_id[r]}")
    pos = np.clip(np.searchsorted(sid, parent_id), 0, n - 1)
    found = sid[pos] == parent_id
    prow = np.where(found, order[pos], -1)
    late = ~root & (~found | (prow >= np.arange(n)))
    if late.any():
        r = int(np.argmax(late))
        where = (
            f"; it is defined on line {_line_of(text, int(prow[r]))} (SWC lists parents "
            "before children)"
            if found[r]
            else ""
        )
        raise fail(r, f"parent {parent_id[r]} is not defined before{where}")
    parent = np.where(root, -1, prow).astype(np.int64)
    return Skeleton(rows[:, 2:5].copy(), _edges(parent), parent, rows[:, 5].copy(), types)


# -- CSV ---------------------------------------------------------------------------------------


def parse_csv(text: str, name: str, max_nodes: int, field: str = "path") -> Skeleton:
    """A CSV text with a header line naming x, y, z, radius, parent (file units, unscaled)."""
    header_at, header = _first_data_line(text, "#")
    if header is None:
        raise InvalidInput(field, f"{name!r} is empty; it needs a header x,y,z,radius,parent")
    names = [h.strip().lower() for h in header.split(",")]
    missing = [c for c in _CSV_COLS if c not in names]
    if missing:
        raise InvalidInput(field, f"{name!r} line {header_at + 1}: the header must name "
                           f"x, y, z, radius, parent; {', '.join(missing)} missing")  # fmt: skip
    cols = tuple(names.index(c) for c in _CSV_COLS)
    rows = _load_rows(text, name, max_nodes, field, len(names), ",", cols, skip=header_at + 1)
    n = len(rows)

    def fail(row: int, message: str) -> InvalidInput:
        line = _line_of(text, row, skip=header_at + 1)
        return InvalidInput(field, f"{name!r} line {line} (row {row}): {message}")

    _check_values(rows[:, :4], fail)
    p = rows[:, 4]
    bad = (p != np.round(p)) | (p < -1) | (p >= n) | (p == np.arange(n))
    if bad.any():
        r = int(np.argmax(bad))
        raise fail(r, f"parent must be -1 (a root) or another row's index in 0..{n - 1}, "
                   f"got {p[r]:g}")  # fmt: skip
    parent = p.astype(np.int64)
    from .graph import tree_depths  # (see parse_json)

    try:
        tree_depths(parent, "row")
    except InvalidInput as exc:  # a cycle: its field is row[i]
        r = int(exc.field[4:-1])
        raise fail(r, "the parent links form a cycle (a skeleton is a forest)") from None
    return Skeleton(rows[:, :3].copy(), _edges(parent), parent, rows[:, 3].copy(), None)


# -- JSON --------------------------------------------------------------------------------------


def parse_json(text: str, name: str, max_nodes: int, field: str = "path") -> Skeleton:
    """A JSON text {nodes, edges | parent, radii?} (file units, unscaled)."""
    # recipes.graph (and scipy with it) is imported by the parsers, not with the module: the
    # MCP server imports this module for its suffixes and never reads a skeleton itself.
    from .graph import dedupe_edges, tree_depths

    try:
        doc = json.loads(text)
    except ValueError as exc:
        raise InvalidInput(field, f"{name!r} is not valid JSON: {exc}") from None

    def fail(key: str, message: str) -> InvalidInput:
        return InvalidInput(field, f"{name!r} {key}: {message}")

    if not isinstance(doc, dict):
        raise fail("(top level)", "must be an object {nodes, edges or parent, radii}")
    unknown = sorted(set(doc) - {"nodes", "edges", "parent", "radii"})
    if unknown:
        raise fail(unknown[0], "unknown key (a typo?); keys: nodes, edges or parent, radii")
    nodes = _json_array(doc.get("nodes"), "nodes", max_nodes, 3, fail, field)
    n = len(nodes)
    if n == 0:
        raise fail("nodes", "holds no nodes")
    i = checks.first_nonfinite_row(nodes)
    if i is not None:
        raise fail(f"nodes[{i}]", "must be finite numbers")
    if ("edges" in doc) == ("parent" in doc):
        raise fail("edges", "give exactly one of edges (any graph) and parent (a forest)")
    radii = None
    if "radii" in doc:
        radii = _json_array(doc["radii"], "radii", max_nodes, None, fail, field)
        if len(radii) != n:
            raise fail("radii", f"needs one value per node ({n}), got {len(radii)}")
        low = ~(np.isfinite(radii) & (radii > 0))
        if low.any():
            raise fail(f"radii[{int(np.argmax(low))}]", "must be a finite number > 0")
    if "parent" in doc:
        p = _json_array(doc["parent"], "parent", max_nodes, None, fail, field)
        if len(p) != n:
            raise fail("parent", f"needs one value per node ({n}), got {len(p)}")
        nonint = p != np.round(p)
        if nonint.any():
            raise fail(f"parent[{int(np.argmax(nonint))}]", "must be an integer")
        try:
            tree_depths(p.astype(np.int64), "parent")
        except InvalidInput as exc:
            raise fail(exc.field, exc.message) from None
        parent = p.astype(np.int64)
        return Skeleton(nodes, _edges(parent), parent, radii, None)
    e = _json_array(doc["edges"], "edges", EDGES_PER_NODE * max_nodes, 2, fail, field)
    bad = ((e != np.round(e)) | (e < 0) | (e >= n)).any(axis=1) if len(e) else np.zeros(0, bool)
    if bad.any():
        raise fail(f"edges[{int(np.argmax(bad))}]", f"must be two node indices in 0..{n - 1}")
    edges = e.astype(np.int64).reshape(-1, 2)
    loop = edges[:, 0] == edges[:, 1]
    if loop.any():
        raise fail(f"edges[{int(np.argmax(loop))}]", "joins a node to itself")
    # An edge listed twice (or as [j, i] too) is one edge of the mesh.
    return Skeleton(nodes, dedupe_edges(edges, n), None, radii, None)


def _json_array(
    value: Any, key: str, cap: int, cols: int | None, fail: Any, field: str
) -> np.ndarray:
    """A JSON list as float64 (rows of `cols`, or flat), its length checked before converting."""
    what = "a list of numbers" if cols is None else f"a list of [{cols} numbers] rows"
    if not isinstance(value, list):
        raise fail(key, f"must be {what}")
    if len(value) > cap:
        raise LimitExceeded(field, f"{key} holds {len(value):,} entries; at most {cap:,}")
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    shape_ok = arr is not None and (
        arr.shape == (len(value),) if cols is None else arr.shape == (len(value), cols)
    )
    if not shape_ok:
        if not value:
            return np.zeros((0,) if cols is None else (0, cols))
        for i, v in enumerate(value):  # the error path only: find the entry at fault
            try:
                ok = np.asarray(v, dtype=np.float64).shape == (() if cols is None else (cols,))
            except (TypeError, ValueError):
                ok = False
            if not ok:
                one = "a number" if cols is None else f"{cols} numbers"
                raise fail(f"{key}[{i}]", f"must be {one}")
        raise fail(key, f"must be {what}")
    assert arr is not None
    return arr


# -- shared ------------------------------------------------------------------------------------


def _edges(parent: np.ndarray) -> np.ndarray:
    """(parent, child) rows of a forest's links, (e, 2) int64."""
    child = np.flatnonzero(parent >= 0)
    return np.stack([parent[child], child], axis=1).astype(np.int64)


def _check_values(xyzr: np.ndarray, fail: Any) -> None:
    """x, y, z finite and radius finite > 0 on every row of (n, 4), else fail(row, message)."""
    i = checks.first_nonfinite_row(xyzr[:, :3])
    if i is not None:
        raise fail(i, "x, y, z must be finite numbers")
    r = xyzr[:, 3]
    low = ~(np.isfinite(r) & (r > 0))
    if low.any():
        i = int(np.argmax(low))
        raise fail(i, f"radius must be a finite number > 0, got {r[i]:g}")


def _load_rows(
    text: str,
    name: str,
    max_nodes: int,
    field: str,
    ncols: int,
    delimiter: str | None,
    usecols: tuple[int, ...] | None,
    skip: int = 0,
) -> np.ndarray:
    """The data rows (comments '#' and blank lines skipped) as (n, len(usecols) or ncols)
    float64. At most max_nodes + 1 rows are parsed: a file with more is refused."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "input contained no data": refused below
            rows = np.loadtxt(
                io.StringIO(text), dtype=np.float64, comments="#", delimiter=delimiter,
                skiprows=skip, usecols=usecols, ndmin=2, max_rows=max_nodes + 1,
            )  # fmt: skip
    except ValueError:
        rows = None
    if rows is not None and rows.size == 0:
        raise InvalidInput(field, f"{name!r} holds no nodes")
    if rows is None or rows.shape[1] != (len(usecols) if usecols else ncols):
        row, message = _bad_row(text, delimiter, ncols, usecols, skip)
        line = _line_of(text, row, skip)
        raise InvalidInput(field, f"{name!r} line {line}: {message}")
    if len(rows) > max_nodes:
        raise LimitExceeded(field, f"{name!r} holds more than {max_nodes:,} nodes (the cap)")
    return rows


def _data_lines(text: str, skip: int = 0) -> list[tuple[int, str]]:
    """(line number from 1, text without its comment) of every data line after `skip` lines.
    Used to name a line in an error (the parse itself is numpy's)."""
    out = []
    for i, line in enumerate(text.splitlines()):
        if i < skip:
            continue
        body = line.split("#", 1)[0].strip()
        if body:
            out.append((i + 1, body))
    return out


def _line_of(text: str, row: int, skip: int = 0) -> int:
    """The file line (from 1) of data row `row`."""
    lines = _data_lines(text, skip)
    return lines[row][0] if row < len(lines) else len(text.splitlines())


def _first_data_line(text: str, comment: str) -> tuple[int, str | None]:
    """(0-based line index, text) of the first line that is neither blank nor a comment."""
    for i, line in enumerate(io.StringIO(text)):
        body = line.split(comment, 1)[0].strip()
        if body:
            return i, body
    return 0, None


def _bad_row(
    text: str, delimiter: str | None, ncols: int, usecols: tuple[int, ...] | None, skip: int
) -> tuple[int, str]:
    """(data row, why) of the first row numpy could not parse: a wrong column count or a
    value that is not a number (in the columns read)."""
    for row, (_, body) in enumerate(_data_lines(text, skip)):
        cells = body.split(delimiter)
        if len(cells) != ncols:
            what = (
                " (id type x y z radius parent)"
                if ncols == len(_SWC_COLS) and not delimiter
                else ""
            )
            return row, f"has {len(cells)} columns; expected {ncols}{what}"
        for c in cells if usecols is None else [cells[i] for i in usecols]:
            try:
                float(c)
            except ValueError:
                return row, f"{c.strip()!r} is not a number"
    return 0, "cannot be read as numbers"
