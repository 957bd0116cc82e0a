"""The errors a caller may see, as values {type, message, field}: one hierarchy, one order.

Every refusal anywhere in the product (the core, the bridge's operations, the server's bridge
client) is a ToolError built as (field, message): the field the caller should fix (dotted or
indexed for nested values, e.g. ``"spine[3]"``; None when no one field is at fault) and what is
wrong, with the limit ("must be in 3..512, got 2"). Its type is its class's `etype`, or, for an
error of a kind without a class of its own (not_found, unsupported, cancelled, an error the
bridge sent), given as the third argument. The type names are those of
blender_bridge/protocol.py (a test checks they agree).
"""

from __future__ import annotations


class ToolError(Exception):
    """A refusal the caller can act on: field, message, and the type (etype)."""

    etype: str = "internal_error"

    def __init__(self, field: str | None, message: str, etype: str | None = None) -> None:
        super().__init__(f"{field}: {message}" if field else message)
        self.field: str | None = field
        self.message = message
        if etype is not None:
            self.etype = etype


class InvalidInput(ToolError, ValueError):
    """Bad input: names the field, what was given and what is allowed."""

    etype = "invalid_input"
    field: str

    def __init__(self, field: str, message: str) -> None:
        super().__init__(field, message)


class LimitExceeded(InvalidInput):
    """A request that would build more than a configured cap (vertices, points, iterations)."""

    etype = "limit_exceeded"
