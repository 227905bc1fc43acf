"""The one place outside flagsim/dynamics/ that reads or sets a stepper's or a model's
private state, for the probes (flagsim.analysis.probes) and the benchmarks (benchmarks/).

Everything here goes through attributes the implicit stepper and the model keep for
themselves; each function is what a public interface of theirs would offer:

- :func:`implicit_step_map`: ``LinearlyImplicit._prepare``, ``._factor`` and
  ``._apply_inverse``, and ``flagsim.dynamics.implicit._moved`` (one step with a held
  factorization);
- :func:`set_limits`: ``setattr`` of the implicit stepper's limits by name, and its
  ``first_merge``, ``merge`` and ``cluster_blocks`` (its settings no config key sets);
- :func:`bare_step`: ``Model._uw`` and ``Model._slip`` (the model's work buffer and its
  drag slip, for a yardstick step without the model's extras).
"""

from __future__ import annotations

import numpy as np

from flagsim.dynamics.rhs import State
from flagsim.kernels.rod import loads, rotate_frames
from flagsim.kernels.stokes import rs_uw_soa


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


def bare_step(model, state: State, t: float, dt: float) -> State:
    """The least a step can do: elastic loads, one kernel call, Euler, motor constraint.

    No contact, polymorph or tracer code at all: the yardstick for what the full
    right-hand side costs a scene that does not use them.
    """
    sc = model.scene
    g, m = model.g, model.m
    loads(state.X, state.D, sc.seg, sc.ds, sc.a, sc.b, sc.omega0, g, m, model.omega, model.sigma)
    x = np.ascontiguousarray(state.X.T)
    uw = model._uw
    rs_uw_soa(
        x, x, np.ascontiguousarray(g.T), np.ascontiguousarray(m.T), sc.eps, sc.fluid.viscosity, uw
    )
    V = uw[:3].T + g * model._slip
    D = np.empty_like(state.D)
    rotate_frames(state.D, np.ascontiguousarray(uw[3:].T), dt, D)
    new = State(state.X + dt * V, D, state.P)
    model.constrain(new, t + dt)
    return new
