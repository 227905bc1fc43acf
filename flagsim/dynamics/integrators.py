"""Every integrator by its config name (``solver.integrator``)."""

from __future__ import annotations

from flagsim.dynamics.implicit import implicit_stepper
from flagsim.dynamics.steppers import STEPPERS, Adaptive, Stepper

INTEGRATORS = (*STEPPERS, "adaptive", "implicit")


def make_stepper(
    integrator: str, eps: float, tolerance: float, first_step: float, **settings
) -> Stepper:
    """The stepper named ``integrator``.

    ``adaptive`` starts at ``first_step`` (s) with local error ``tolerance`` (um, eps the
    blob); ``implicit`` has the ``settings`` named (fields of its frozen settings, the rest
    at their defaults: :func:`~flagsim.dynamics.implicit.implicit_stepper`).
    :func:`flagsim.config.solver.stepper_from` builds a stepper from a config.
    """
    if integrator == "adaptive":
        return Adaptive(tolerance, first_step, eps)
    if integrator == "implicit":
        return implicit_stepper(**settings)
    return STEPPERS[integrator]
