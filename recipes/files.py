"""Files an agent names: paths confined to allowed folders, and point tables read from them.

A tool argument that takes a point list (a spine, radii, a cloud) also takes the name of a
file under the output directory or an import directory, so that a scripted loop does not push
megabytes of JSON through MCP. Readers check the declared size before they allocate.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .errors import InvalidInput, LimitExceeded

#: Suffixes a point table may have.
TABLE_SUFFIXES = (".npy", ".csv", ".ply")
#: Largest point-table file read (bytes): 2,000,000 points x 3 float64 as CSV is ~120 MB.
MAX_TABLE_BYTES = 256 << 20


#: Longest file name (one path component) in bytes on the file systems we write to.
MAX_NAME_BYTES = 255
#: Characters Windows refuses in a file name (besides control characters) and its reserved
#: device names.
_WINDOWS_BAD = frozenset('<>:"|?*')
_WINDOWS_RESERVED = frozenset(
    ["CON", "PRN", "AUX", "NUL"] + [f"{d}{i}" for d in ("COM", "LPT") for i in range(1, 10)]
)


def path_problem(rel: str, windows: bool = os.name == "nt") -> str | None:
    """Why rel cannot name a file on this platform, or None: a NUL or another control
    character, characters the file system's encoding cannot write, a name over
    MAX_NAME_BYTES, and on Windows its refused characters and device names. Checked before
    the path reaches the OS, which raises ValueError or OSError for these."""
    if "\x00" in rel:
        return "contains a NUL character (\\x00), which no file path may hold"
    control = next((c for c in rel if ord(c) < 32), None)
    if control is not None:
        return f"contains the control character {control!r}; file paths must not"
    names = rel.replace("\\", "/").split("/") if windows else rel.split("/")
    for i, name in enumerate(names):
        try:
            size = len(os.fsencode(name))
        except UnicodeEncodeError as exc:
            return f"contains {name[exc.start : exc.end]!r}, which no file name here may hold"
        if size > MAX_NAME_BYTES:
            return f"has a name of {size} bytes; a file name is at most {MAX_NAME_BYTES} bytes"
        if not windows or (i == 0 and len(name) == 2 and name[1] == ":"):
            continue  # a drive ("C:") is an absolute path, refused by the caller
        bad = sorted({c for c in name if c in _WINDOWS_BAD})
        if bad:
            return f"contains {''.join(bad)!r}, which Windows does not allow in a file name"
        if name.split(".")[0].strip().upper() in _WINDOWS_RESERVED:
            return f"uses {name!r}, a device name Windows reserves"
    return None


def confined(roots: Sequence[Path], relative: object, suffixes: Sequence[str], field: str) -> Path:
    """`root / relative` for the first root where it exists (else under the first root).

    Refused (InvalidInput on `field`): a non-string or empty name, NUL or other control
    characters, an absolute path, '..' or a symlink leading out of the root, a suffix not in
    `suffixes`. Symlinks of every existing component are resolved before the check.
    """
    if not isinstance(relative, str) or not relative.strip():
        raise InvalidInput(field, "must be a non-empty relative file path")
    problem = path_problem(relative)
    if problem:
        raise InvalidInput(field, problem)
    rel = Path(relative)
    if rel.anchor:  # absolute, or on Windows rooted ('\\etc') or on a drive ('C:x') as well
        raise InvalidInput(field, "must be relative to the output or import directory")
    if rel.suffix.lower() not in suffixes:
        raise InvalidInput(field, f"must end in one of {', '.join(suffixes)}")
    if not roots:
        raise InvalidInput(field, "no directory is configured to read files from")
    targets = []
    for root in roots:
        base = root.resolve()
        target = (base / rel).resolve()
        if base not in target.parents:
            raise InvalidInput(field, f"leaves the allowed directory {base}")
        targets.append(target)
    return next((t for t in targets if t.exists()), targets[0])


def read_table(path: Path, field: str, max_rows: int, cols: int | None) -> np.ndarray:
    """A float64 table from .npy, .csv (comma-separated, optional header line) or .ply
    (vertex x, y, z; ASCII or binary little-endian). Shape (n, cols), or (n,) for cols None.

    The file's size and its declared row count are checked against `max_rows` first."""
    if not path.is_file():
        raise InvalidInput(field, f"no such file {path.name!r} under the allowed directories")
    size = path.stat().st_size
    if size > MAX_TABLE_BYTES:
        raise LimitExceeded(field, f"file of {size:,} bytes exceeds {MAX_TABLE_BYTES:,}")
    suffix = path.suffix.lower()
    try:
        if suffix == ".npy":
            arr = _read_npy(path, field, max_rows)
        elif suffix == ".csv":
            arr = _read_csv(path)
        else:
            arr = _read_ply_vertices(path, field, max_rows)
    except (OSError, ValueError) as exc:
        if isinstance(exc, InvalidInput):
            raise
        raise InvalidInput(field, f"cannot read {path.name!r}: {exc}") from None
    if cols is None and arr.ndim == 2 and arr.shape[1] == 1:
        arr = arr[:, 0]
    if len(arr) > max_rows:
        raise LimitExceeded(field, f"{path.name!r} holds {len(arr):,} rows; at most {max_rows:,}")
    return arr


def _read_npy(path: Path, field: str, max_rows: int) -> np.ndarray:
    with open(path, "rb") as f:
        fmt = np.lib.format
        version = fmt.read_magic(f)
        read = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
        shape, _, dtype = read(f)
    if dtype.kind not in "fiu" or dtype.hasobject:
        raise InvalidInput(field, f"{path.name!r} holds {dtype}, not numbers")
    if shape and shape[0] > max_rows:
        raise LimitExceeded(field, f"{path.name!r} holds {shape[0]:,} rows; at most {max_rows:,}")
    return np.asarray(np.load(path, allow_pickle=False), dtype=np.float64)


def _read_csv(path: Path) -> np.ndarray:
    with open(path, encoding="utf-8") as f:
        first = f.readline()
    header = any(c.isalpha() and c not in "eE" for c in first)
    arr = np.loadtxt(path, delimiter=",", skiprows=1 if header else 0, dtype=np.float64, ndmin=2)
    return arr


def _read_ply_vertices(path: Path, field: str, max_rows: int) -> np.ndarray:
    """x, y, z of every vertex of a PLY file (other elements and properties skipped)."""
    sizes = {"char": "i1", "uchar": "u1", "short": "i2", "ushort": "u2", "int": "i4",
             "uint": "u4", "float": "f4", "double": "f8", "int8": "i1", "uint8": "u1",
             "int16": "i2", "uint16": "u2", "int32": "i4", "uint32": "u4", "float32": "f4",
             "float64": "f8"}  # fmt: skip
    with open(path, "rb") as f:
        if f.readline().strip() != b"ply":
            raise InvalidInput(field, f"{path.name!r} is not a PLY file")
        fmt, count, props, in_vertex, before_vertex = "", 0, [], False, True
        while True:
            line = f.readline()
            if not line:
                raise InvalidInput(field, f"{path.name!r}: PLY header has no end_header")
            words = line.decode("ascii", "replace").split()
            if not words:
                continue
            if words[0] == "format":
                fmt = words[1]
            elif words[0] == "element":
                in_vertex = words[1] == "vertex"
                if in_vertex:
                    count = int(words[2])
                    before_vertex = False
                elif before_vertex:
                    raise InvalidInput(field, f"{path.name!r}: vertices must come first")
            elif words[0] == "property" and in_vertex:
                if words[1] == "list" or words[1] not in sizes:
                    raise InvalidInput(field, f"{path.name!r}: unsupported vertex property")
                props.append((words[2], sizes[words[1]]))
            elif words[0] == "end_header":
                break
        if count > max_rows:
            raise LimitExceeded(
                field, f"{path.name!r} holds {count:,} vertices; at most {max_rows:,}"
            )
        names = [p[0] for p in props]
        if not {"x", "y", "z"} <= set(names):
            raise InvalidInput(field, f"{path.name!r}: vertices lack x, y, z")
        if fmt == "ascii":
            rows = np.loadtxt(f, dtype=np.float64, max_rows=count, ndmin=2)
            cols = [names.index(c) for c in "xyz"]
            return rows[:count][:, cols]
        if fmt not in ("binary_little_endian", "binary_big_endian"):
            raise InvalidInput(field, f"{path.name!r}: unsupported PLY format {fmt!r}")
        order = "<" if fmt == "binary_little_endian" else ">"
        dtype = np.dtype([(n, order + t) for n, t in props])
        data = np.fromfile(f, dtype=dtype, count=count)
    if len(data) < count:
        raise InvalidInput(field, f"{path.name!r}: file ends after {len(data)} of {count} vertices")
    return np.stack([data["x"], data["y"], data["z"]], axis=1).astype(np.float64)


def under(path: Path, root: Path) -> str:
    """path relative to root, as a POSIX string (for results and recorded recipes)."""
    return Path(os.path.relpath(path, root.resolve())).as_posix()
