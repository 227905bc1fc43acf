"""Every integrator by its config name (``solver.integrator``)."""

from __future__ import annotations

from flagsim.dynamics.implicit import LinearlyImplicit
from flagsim.dynamics.steppers import STEPPERS, Adaptive, Stepper

INTEGRATORS = (*STEPPERS, "adaptive", "implicit")


def make_stepper(
    integrator: str,
    eps: float,
    tolerance: float,
    first_step: float,
    block: int = 32,
    refresh: int = 50,
    merge: int = 16,
) -> Stepper:
    """The stepper named ``integrator``.

    ``adaptive`` starts at ``first_step`` (s) with local error ``tolerance`` (um, eps the blob);
    ``implicit`` keeps the mobility within clusters of blocks of ``block`` nodes, grown up
    to ``merge`` blocks where needed, and refreshes its Jacobian every ``refresh`` steps.
    """
    if integrator == "adaptive":
        return Adaptive(tolerance, first_step, eps)
    if integrator == "implicit":
        return LinearlyImplicit(block=block, refresh=refresh, merge=merge)
    return STEPPERS[integrator]
