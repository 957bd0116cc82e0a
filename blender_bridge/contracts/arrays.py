"""Array fields: point lists and per-point values that travel as binary, never as JSON rows.

An array field (`Points3`, `Values` …) accepts
- a JSON list (rows of numbers, or numbers), as an agent writes it;
- a numpy array (what the bridge receives: the server sends every array as a binary
  attachment of the request frame, `{"$attachment": name}` in the JSON header);
- the name of a file (`.npy`, `.csv`, `.ply`) under the output or an import directory;
- a recorded reference `{"file", "shape", "sha256"}` (how a recipe keeps a large array).
Sizes are checked before anything is allocated: a list's length before it becomes an array, a
file's declared row count before it is read.

Where a file is opened depends on the validation context: the bridge validates with
`{"roots": [out_dir, import_dir...]}` and loads it; the server validates without roots and
passes the name on (a `FileRef`), so a 25 MB table never passes through the MCP process.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import GetCoreSchemaHandler, GetJsonSchemaHandler, ValidationInfo
from pydantic_core import PydanticCustomError, core_schema

from recipes.checks import first_nonfinite_row, first_row_beyond
from recipes.errors import InvalidInput
from recipes.files import TABLE_SUFFIXES, confined, path_problem, read_table, under

#: Recorded recipes keep arrays up to this many numbers inline; larger ones go to a file.
INLINE_MAX = 192
#: Where recorded arrays are kept, under the output directory.
STORE = "arrays"
#: The JSON placeholder for an array sent as a binary attachment.
ATTACHMENT = "$attachment"


class FileRef(str):
    """A table file named by the caller, not yet read (server side)."""

    sha256: str | None = None


def _fail(message: str, **ctx: Any) -> PydanticCustomError:
    return PydanticCustomError("array", message, ctx or None)


@dataclass(frozen=True)
class ArraySpec:
    """Shape and value rules of one array field.

    cols: values per row (3 for points, 2 for 2D points), None for a flat list.
    min_len, max_len: rows allowed. positive: every value > 0. max_abs: |value| bound
    (coordinates in metres: far beyond any model, near enough to keep sums finite).
    """

    cols: int | None = 3
    min_len: int = 1
    max_len: int = 1_000_000
    positive: bool = False
    max_abs: float = 1e6

    # -- pydantic hooks ---------------------------------------------------------------------

    def __get_pydantic_core_schema__(
        self, source: Any, handler: GetCoreSchemaHandler
    ) -> core_schema.CoreSchema:
        return core_schema.with_info_plain_validator_function(
            self.validate,
            serialization=core_schema.plain_serializer_function_ser_schema(
                self.serialize, info_arg=True
            ),
        )

    def __get_pydantic_json_schema__(
        self, schema: core_schema.CoreSchema, handler: GetJsonSchemaHandler
    ) -> dict[str, Any]:
        number: dict[str, Any] = {"type": "number"}
        if self.positive:
            number["exclusiveMinimum"] = 0
        items = (
            number
            if self.cols is None
            else {"type": "array", "items": number, "minItems": self.cols, "maxItems": self.cols}
        )
        # One schema for both forms: the item rules apply to a list, a string is a file name.
        return {
            "type": ["array", "string"],
            "items": items,
            "minItems": self.min_len,
            "maxItems": self.max_len,
        }

    # -- validation -------------------------------------------------------------------------

    def validate(self, value: Any, info: ValidationInfo) -> np.ndarray | FileRef:
        return self._validate(value, info.context or {}, info.field_name)

    def _validate(self, value: Any, context: dict[str, Any], name: str | None) -> Any:
        roots = context.get("roots")
        if isinstance(value, FileRef) and roots is None:
            return value
        if isinstance(value, dict) and "file" in value:
            return self._from_file(value["file"], roots, value.get("sha256"), name)
        if isinstance(value, str) and value.lstrip().startswith("["):
            # A list written as JSON text: what clients send for a field whose schema also
            # admits a string (the MCP Inspector CLI does); never a file name (no suffix).
            try:
                value = json.loads(value)
            except ValueError:
                raise _fail(self._what() + " (the text is not valid JSON)") from None
        if isinstance(value, str):
            return self._from_file(value, roots, None, name)
        if isinstance(value, (list, tuple)):
            self._check_count(len(value))
            try:
                arr = np.asarray(value, dtype=np.float64)
            except (TypeError, ValueError):
                raise _fail(self._what() + " (numbers only, rows of equal length)") from None
            return self._check(arr, name)
        if isinstance(value, np.ndarray):
            if value.dtype.kind not in "fiub":
                raise _fail(f"{self._what()}, got an array of {value.dtype}")
            self._check_count(len(value) if value.ndim else 0)
            return self._check(np.asarray(value, dtype=np.float64), name)
        raise _fail(f"{self._what()} or a file name ({', '.join(TABLE_SUFFIXES)})")

    def _what(self) -> str:
        return (
            "must be a list of numbers"
            if self.cols is None
            else (f"must be a list of [{', '.join('xyz'[: self.cols])}] rows")
        )

    def _check_count(self, n: int) -> None:
        if n > self.max_len:
            raise _fail(f"has {n:,} rows; at most {self.max_len:,}")
        if n < self.min_len:
            raise _fail(f"needs at least {self.min_len} rows, got {n}")

    def _row_error(self, name: str | None, row: int, message: str) -> Exception:
        """A bad row, named as the caller indexes it (`spine[3]`) when the field is known."""
        if name is None:
            return _fail(f"row {row} {message}")
        return InvalidInput(f"{name}[{row}]", message)

    def _check(self, arr: np.ndarray, name: str | None) -> np.ndarray:
        if self.cols is None:
            if arr.ndim != 1:
                raise _fail(f"{self._what()}, got shape {arr.shape}")
        elif arr.ndim != 2 or arr.shape[1] != self.cols:
            raise _fail(f"{self._what()}, got shape {arr.shape}")
        self._check_count(len(arr))
        rows = arr if arr.ndim == 1 else arr.reshape(len(arr), -1)
        # (each rule over the whole array first: recipes.checks)
        i = first_nonfinite_row(rows)
        if i is not None:
            raise self._row_error(name, i, "must be finite numbers")
        i = first_row_beyond(rows, self.max_abs)
        if i is not None:
            raise self._row_error(name, i, f"must not exceed {self.max_abs:g} in magnitude")
        if self.positive and rows.size and rows.min() <= 0:
            low = rows <= 0 if rows.ndim == 1 else (rows <= 0).any(axis=1)
            raise self._row_error(name, int(np.argmax(low)), "must be > 0")
        return arr

    def _from_file(
        self, name: Any, roots: list[Path] | None, sha256: str | None, field: str | None
    ) -> Any:
        if not isinstance(name, str):
            raise _fail("file must be a file name")
        if roots is None:  # the server: check the name's form, leave reading to the bridge
            problem = path_problem(name) if name.strip() else "is empty"
            if problem or Path(name).is_absolute():
                raise _fail(f"a file name that {problem or 'is absolute'}; give one relative "
                            "to the output or import directory")  # fmt: skip
            if Path(name).suffix.lower() not in TABLE_SUFFIXES:
                raise _fail(f"a file must end in one of {', '.join(TABLE_SUFFIXES)}")
            ref = FileRef(name)
            ref.sha256 = sha256
            return ref
        try:
            path = confined(roots, name, TABLE_SUFFIXES, "file")
            arr = read_table(path, "file", self.max_len, self.cols)
        except InvalidInput as exc:
            raise _fail(f"{name}: {exc.message}") from None
        if sha256 is not None and digest(arr) != sha256:
            raise _fail(f"{name} changed since it was recorded (digest differs)")
        return self._check(arr, field)

    # -- serialization ----------------------------------------------------------------------

    def serialize(self, value: Any, info: Any) -> Any:
        """JSON form: a list; on the wire ({"attachments": {}} context) a placeholder and the
        array in the context; for a recipe ({"store": out_dir}) a reference to a kept file
        when the array is large."""
        if isinstance(value, FileRef):
            return (
                str(value) if value.sha256 is None else {"file": str(value), "sha256": value.sha256}
            )
        if not isinstance(value, np.ndarray) or info.mode != "json":
            return value
        ctx = info.context or {}
        if "attachments" in ctx:
            out = ctx["attachments"]
            name = f"a{len(out)}"
            out[name] = value
            return {ATTACHMENT: name}
        if "store" in ctx and value.size > INLINE_MAX:
            return keep(value, ctx["store"])
        return value.tolist()


def digest(arr: np.ndarray) -> str:
    """SHA-256 of an array's shape and float64 bytes (how a recorded array is recognized)."""
    a = np.ascontiguousarray(arr, dtype=np.float64)
    h = hashlib.sha256(repr(a.shape).encode())
    h.update(a.tobytes())
    return h.hexdigest()


def keep(arr: np.ndarray, out_dir: Path) -> dict[str, Any]:
    """Write arr to out_dir/arrays/<digest>.npy once; its recorded reference."""
    sha = digest(arr)
    path = out_dir / STORE / f"{sha[:24]}.npy"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{np.random.default_rng().integers(1 << 62):x}.tmp")
        with open(tmp, "wb") as f:
            np.save(f, np.asarray(arr, dtype=np.float64), allow_pickle=False)
        tmp.replace(path)
    return {"file": under(path, out_dir), "shape": list(arr.shape), "sha256": sha}


def join_attachments(value: Any, attachments: dict[str, Any]) -> Any:
    """The request's arguments with each {"$attachment": name} replaced by that array."""
    if isinstance(value, dict):
        if len(value) == 1 and ATTACHMENT in value:
            name = value[ATTACHMENT]
            if not isinstance(name, str) or name not in attachments:
                raise KeyError(name)
            return attachments[name]
        return {k: join_attachments(v, attachments) for k, v in value.items()}
    if isinstance(value, list):
        # Rows of numbers (a point list a direct client sent as JSON) hold no placeholder.
        head = value[0] if value else None
        if not isinstance(head, (dict, list)) or (
            isinstance(head, list) and head and not isinstance(head[0], (dict, list))
        ):
            return value
        return [join_attachments(v, attachments) for v in value]
    return value


Points3 = Annotated[np.ndarray, ArraySpec(cols=3)]
Points2 = Annotated[np.ndarray, ArraySpec(cols=2)]


def points(cols: int = 3, min_len: int = 1, max_len: int = 1_000_000) -> ArraySpec:
    """An ArraySpec for rows of `cols` coordinates (m)."""
    return ArraySpec(cols=cols, min_len=min_len, max_len=max_len)


def values(min_len: int = 1, max_len: int = 1_000_000, positive: bool = False) -> ArraySpec:
    """An ArraySpec for a flat list of numbers (one per point)."""
    return ArraySpec(cols=None, min_len=min_len, max_len=max_len, positive=positive)


def is_array(value: Any) -> bool:
    """True for a loaded array (a FileRef's length is known only once the bridge reads it)."""
    return isinstance(value, np.ndarray)
