"""execute_blender_code (the bridge's execute_code): a Python snippet run inside Blender.

Its result stays small: the printed output's tail, a `result` of a few kB of JSON, and the
first names of the objects it added or removed (with their counts). Bulky data belongs in a
file the snippet writes under the output directory.
"""

from __future__ import annotations

from typing import Any

from pydantic import Field, field_validator

from .base import Contract, FieldError, Record

#: Characters of printed output returned (the tail is kept).
MAX_STDOUT = 6_000
#: JSON bytes `result` may take.
MAX_RESULT_BYTES = 8_000
#: Object names listed in created / removed (the counts say how many in all).
MAX_NAMES = 50


class ExecuteCodeArgs(Contract):
    code: str = Field(
        min_length=1,
        max_length=200_000,
        description="Python run in Blender with bpy; set `result` to return data.",
    )

    @field_validator("code")
    @classmethod
    def _source(cls, code: str) -> str:
        if not code.strip():
            raise FieldError("code", "must be non-empty Python source")
        return code


class CodeResult(Record):
    stdout: str = Field(description=f"what it printed (the last {MAX_STDOUT:,} characters)")
    # Every JSON type spelled out: the listing's output schema lists a field's types, and a
    # bare Any would read as string|number|object there (a list result would then fail the
    # client's validation).
    result: str | int | float | bool | list[Any] | dict[str, Any] | None = Field(
        None, description="the snippet's `result` variable"
    )
    result_is_repr: bool = Field(
        False, description="true when `result` was not JSON-serializable and is its repr()"
    )
    created: list[str] = Field(
        default_factory=list, description=f"objects it added (the first {MAX_NAMES})"
    )
    removed: list[str] = Field(
        default_factory=list, description=f"objects it removed (the first {MAX_NAMES})"
    )
    created_count: int = 0
    removed_count: int = 0
