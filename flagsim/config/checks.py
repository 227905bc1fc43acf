"""Small value checks the schema's sections share: each returns the problems it finds, as
messages naming the key (empty when the value is fine)."""

from __future__ import annotations

import math
from collections.abc import Sequence


def positive(key: str, value: object) -> list[str]:
    """A finite number > 0."""
    if isinstance(value, int | float) and math.isfinite(value) and value > 0:
        return []
    return [f"{key} must be a positive number, got {value!r}"]


def vector(key: str, v: Sequence[float] | None) -> list[str]:
    """None, or three finite components."""
    if v is None or (len(v) == 3 and all(math.isfinite(x) for x in v)):
        return []
    return [f"{key} must have 3 finite components, got {list(v)}"]


def nonzero_vector(key: str, v: Sequence[float] | None) -> list[str]:
    """None, or three finite components not all zero (a direction)."""
    problems = vector(key, v)
    if not problems and v is not None and not any(v):
        problems.append(f"{key} must be a non-zero vector")
    return problems
