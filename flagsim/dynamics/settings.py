"""Range checks for the steppers' frozen settings (run in their ``__post_init__``).

A setting out of range raises :class:`SettingError` naming the field; the config layer turns
it into an error naming the full key (``solver.implicit.hold``) at start-up.
"""

from __future__ import annotations

import dataclasses
import math


class SettingError(ValueError):
    """A stepper setting out of its valid range; ``field`` names it."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field} {message}")
        self.field = field


def check(settings, **ranges: tuple[float, float]) -> None:
    """Each named field of ``settings`` within its (low, high) range, both ends included."""
    for name, (low, high) in ranges.items():
        value = getattr(settings, name)
        if not (isinstance(value, int | float) and not math.isnan(value) and low <= value <= high):
            raise SettingError(name, f"must be within [{low:g}, {high:g}], got {value!r}")


def fields_of(cls) -> dict[str, object]:
    """A settings dataclass's fields and their defaults."""
    return {f.name: f.default for f in dataclasses.fields(cls)}
