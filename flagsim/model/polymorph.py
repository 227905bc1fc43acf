"""Polymorphic forms of the flagellar filament (paper Table I)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Form:
    """A helical form: pitch P and radius R (um), handedness H (-1 left, +1 right).

    R = 0 is a straight filament; its P is the period of its intrinsic twist (infinite:
    none)."""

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
        if math.isinf(self.pitch):
            return 0.0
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


@dataclass(frozen=True)
class PolymorphSchedule:
    """Prescribed polymorphic transformations of one filament (paper Sec. II B, Fig. 3).

    ``transitions``: (start time s, target form), in time order.  A kink leaves the motor at
    each start time and runs along the flagellum at ``kink_speed`` (um/s): the material at
    arc length s has switched to a transition's form once t - s / kink_speed passes its
    start time.  The intrinsic curvature and twist of the new form are the rest form's
    profiles kappa^n(s), tau^n(s) scaled by kappa0^form / kappa0^n and tau0^form / tau0^n.
    """

    transitions: tuple[tuple[float, Form], ...]
    kink_speed: float = 90.0

    @property
    def times(self) -> tuple[float, ...]:
        return tuple(t for t, _ in self.transitions)

    def state(self, s, t: float):
        """Index of the form at arc lengths s (um) at time t: 0 rest form, i after transition i."""
        return np.searchsorted(np.asarray(self.times), t - np.asarray(s) / self.kink_speed)


def paper_cycle(start: float, interval: float = 0.1) -> tuple[tuple[float, Form], ...]:
    """Paper cycle: normal -> semicoiled at ``start`` -> curly 1 -> normal, ``interval`` apart."""
    names = ("semicoiled", "curly1", "normal")
    return tuple((start + i * interval, TABLE_I[n]) for i, n in enumerate(names))
