"""Errors the core raises for bad input: values an agent can act on."""

from __future__ import annotations


class InvalidInput(ValueError):
    """Bad input to a recipe: names the field, what was given and what is allowed.

    field:   the argument's name as the caller spelled it (dotted or indexed for nested
             values, e.g. ``"spine[3]"``).
    message: what is wrong, with the limit ("must be in 3..512, got 2").
    """

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


class LimitExceeded(InvalidInput):
    """A request that would build more than a configured cap (vertices, points, iterations)."""
