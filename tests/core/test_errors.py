"""One error hierarchy: (field, message) everywhere, the type by class, names as on the wire."""

from __future__ import annotations

import pytest
from pydantic import ValidationError, model_validator

from blender_bridge import protocol
from blender_bridge.contracts.base import Contract, FieldError, describe_validation_error
from recipes.errors import InvalidInput, LimitExceeded, ToolError


def test_every_error_is_field_then_message_and_typed_as_the_wire_says() -> None:
    e = InvalidInput("spine[3]", "must be finite")
    assert (e.field, e.message, e.etype) == ("spine[3]", "must be finite", protocol.INVALID_INPUT)
    assert isinstance(e, ToolError) and isinstance(e, ValueError)
    assert LimitExceeded("result", "too big").etype == protocol.LIMIT_EXCEEDED
    assert ToolError(None, "oops").etype == protocol.INTERNAL
    assert ToolError("name", "gone", protocol.NOT_FOUND).etype == protocol.NOT_FOUND
    assert FieldError is InvalidInput


class Leg(Contract):
    a: float = 0
    b: float = 0

    @model_validator(mode="after")
    def _check(self) -> Leg:
        if self.a > self.b:
            raise FieldError("b", "must be >= a")
        return self


class Trip(Contract):
    legs: list[Leg]


def test_a_rule_of_a_nested_model_is_named_at_its_place() -> None:
    with pytest.raises(ValidationError) as exc:
        Trip.model_validate({"legs": [{"a": 0, "b": 1}, {"a": 2, "b": 1}]})
    message, field = describe_validation_error(exc.value)
    assert field == "legs.1.b" and "must be >= a" in message
