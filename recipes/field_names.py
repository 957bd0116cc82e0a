"""Error fields as the caller spelled them: a core function's field renamed to the tool's."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from .errors import InvalidInput


@contextmanager
def renamed(mapping: dict[str, str]) -> Iterator[None]:
    """Re-raise a core InvalidInput (or LimitExceeded: the same type is raised) with its field
    renamed to the tool's own argument: {'seeds': 'points'} turns 'seeds[3]' into
    'points[3]'; a target ending in '!' drops the rest ('seeds[3]' -> 'points_object' for
    {'seeds': 'points_object!'}). Fields whose root is not in mapping pass unchanged."""
    try:
        yield
    except InvalidInput as exc:
        f = exc.field or ""
        cut = min([i for i in (f.find("["), f.find(".")) if i >= 0], default=len(f))
        root, rest = f[:cut], f[cut:]
        if root in mapping:
            target = mapping[root]
            new = target[:-1] if target.endswith("!") else target + rest
            raise type(exc)(new, exc.message) from None
        raise
