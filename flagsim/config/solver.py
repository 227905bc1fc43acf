"""The stepper a configuration asks for: ``solver.*`` into the steppers' frozen settings.

The settings dataclasses check their own ranges (:mod:`flagsim.dynamics.settings`); here an
out-of-range value becomes a :class:`~flagsim.config.build.ConfigError` naming its key.
"""

from __future__ import annotations

import dataclasses

from flagsim.dynamics.implicit import ImplicitControl, LinearlyImplicit
from flagsim.dynamics.integrators import make_stepper
from flagsim.dynamics.operator import OperatorSettings
from flagsim.dynamics.settings import SettingError
from flagsim.dynamics.steppers import Stepper

# where each settings field sits in the config when not in its own section
_ABOVE = {"block": "solver.block", "refresh": "solver.refresh", "merge": "solver.merge"}


def _settings(cls, section, name: str, **above):
    """``cls`` from the config section ``section`` (solver.``name``) and the keys above it,
    an out-of-range value reported by its full key."""
    try:
        return cls(**dataclasses.asdict(section), **above)
    except SettingError as e:
        key = _ABOVE.get(e.field, f"solver.{name}.{e.field}")
        raise SettingError(key, str(e).removeprefix(e.field).strip()) from None


def operator_settings(solver) -> OperatorSettings:
    return _settings(OperatorSettings, solver.operator, "operator", block=solver.block)


def implicit_control(solver) -> ImplicitControl:
    return _settings(
        ImplicitControl, solver.implicit, "implicit", refresh=solver.refresh, merge=solver.merge
    )


def stepper_from(solver, eps: float, first_step: float) -> Stepper:
    """The stepper ``solver`` (the config's ``solver`` section) names."""
    if solver.integrator == "implicit":
        return LinearlyImplicit(operator_settings(solver), implicit_control(solver))
    return make_stepper(solver.integrator, eps, solver.tolerance, first_step)


def solver_errors(solver) -> list[str]:
    """What in ``solver``'s stepper settings is out of range, by full key."""
    errors = []
    for build in (operator_settings, implicit_control):
        try:
            build(solver)
        except SettingError as e:
            errors.append(str(e))
    return errors
