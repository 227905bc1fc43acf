"""One flagellum: a compliant hook and a helical filament driven by a motor (Table II)."""

from __future__ import annotations

from dataclasses import dataclass, field

from flagsim.model.motor import Motor
from flagsim.model.polymorph import TABLE_I, Form, PolymorphSchedule


@dataclass(frozen=True)
class Flagellum:
    """Plain description of a flagellum; lengths um, moduli as in Table II.

    bend/twist in g um^3/s^2 (a_{1,2} and a_3), shear/stretch in g um/s^2 (b_{1,2}, b_3).
    ``ramp`` is c of Eq. (2) [1/um^2].  ``motor`` None leaves both ends free; ``polymorph``
    None keeps the filament in its rest ``form``.
    """

    form: Form = TABLE_I["normal"]
    filament_length: float = 9.0
    hook_length: float = 0.06
    bend: float = 0.0035
    twist: float = 0.0035
    shear: float = 0.8
    stretch: float = 0.8
    hook_bend: float = 0.0035 / 20
    hook_twist: float = 0.0035
    ramp: float = 2.0
    motor: Motor | None = field(default_factory=Motor)
    polymorph: PolymorphSchedule | None = None
