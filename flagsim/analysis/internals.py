"""The one place outside flagsim/dynamics/ that reads or sets the implicit stepper's
private state, for the probes (:mod:`flagsim.analysis.probes`).

Everything here goes through attributes the implicit stepper keeps for itself; each
function is what a public interface of its would offer:

- :func:`implicit_step_map`: ``LinearlyImplicit._prepare``, ``._factor`` and
  ``._apply_inverse``, and ``flagsim.dynamics.implicit._moved`` (one step with a held
  factorization);
- :func:`set_limits`: ``setattr`` of the implicit stepper's limits by name, and its
  ``first_merge``, ``merge`` and ``cluster_blocks`` (its settings no config key sets).
"""

from __future__ import annotations

import numpy as np

from flagsim.dynamics.rhs import State


def implicit_step_map(model, X: np.ndarray, D: np.ndarray, t: float, dt: float, **kw):
    """One implicit step of dt from time t with the factorization made at (X, D) and held, as
    between refreshes (``kw``: LinearlyImplicit's settings): State -> State."""
    from flagsim.dynamics.implicit import LinearlyImplicit, _moved

    kw.setdefault("first_merge", kw.get("merge", 16))  # clusters as asked, not grown
    stepper = LinearlyImplicit(**kw)
    stepper._prepare(model)
    start = State(X, D, np.zeros((0, 3)))
    model.rates(start, t)
    stepper._factor(model, start, dt)

    def step(y):
        V, W, U = model.rates(y, t)
        rhs = dt * np.hstack([V, W])
        nodes, motor = model.motor_increments(t, t + dt)
        rhs[nodes] = motor
        dq = stepper._apply_inverse(model, y, rhs)
        return _moved(model, y, dq, dt, U, t + dt)

    return step


def set_limits(stepper, settings: dict) -> None:
    """Set the implicit stepper's own limits by name (values as strings or numbers), its
    clusters then as it starts; a name it does not have is refused."""
    for key, value in settings.items():
        if key.startswith("_") or not isinstance(getattr(stepper, key, None), int | float):
            raise ValueError(f"the implicit stepper has no setting {key!r}")
        setattr(stepper, key, type(getattr(stepper, key))(float(value)))
    stepper.cluster_blocks = min(stepper.first_merge, stepper.merge)
