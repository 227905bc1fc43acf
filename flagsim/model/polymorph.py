"""Polymorphic forms of the flagellar filament (paper Table I)."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Form:
    """A helical form: pitch P and radius R (um), handedness H (-1 left, +1 right)."""

    name: str
    pitch: float
    radius: float
    handedness: int

    @property
    def kappa0(self) -> float:
        """Intrinsic curvature kappa0 = R / (R^2 + (P/2pi)^2)  [1/um]."""
        return self.radius / (self.radius**2 + (self.pitch / (2 * math.pi)) ** 2)

    @property
    def tau0(self) -> float:
        """Intrinsic twist tau0 = H P / (2pi (R^2 + (P/2pi)^2))  [1/um]; < 0 left-handed."""
        q = self.pitch / (2 * math.pi)
        return self.handedness * q / (self.radius**2 + q**2)

    @property
    def wavenumber(self) -> float:
        """Signed axial wave number alpha = 2 pi H / P [1/um] of Eq. (1)."""
        return 2 * math.pi * self.handedness / self.pitch


TABLE_I: dict[str, Form] = {
    f.name: f
    for f in (
        Form("normal", 2.1611, 0.2161, -1),
        Form("semicoiled", 1.0766, 0.3810, +1),
        Form("curly1", 1.3199, 0.1975, +1),
    )
}


def helix_from_strain(kappa: float, tau: float) -> tuple[float, float]:
    """Radius and signed pitch (um) of the helix with curvature kappa and twist tau.

    radius = kappa / (kappa^2 + tau^2), pitch = 2 pi tau / (kappa^2 + tau^2).
    """
    k2 = kappa**2 + tau**2
    return kappa / k2, 2 * math.pi * tau / k2


def get_form(name: str) -> Form:
    """The Table I form called ``name``; a clear error listing the known ones otherwise."""
    try:
        return TABLE_I[name]
    except KeyError:
        raise ValueError(
            f"unknown polymorphic form {name!r}; known forms: {', '.join(TABLE_I)}"
        ) from None
