"""Time steppers.  A stepper maps (model, state, t, dt) to the state at t + dt.

Positions advance with the velocity; triads turn rigidly by W dt (Rodrigues), so they stay
orthonormal to round-off whatever the scheme.  Motor nodes are re-imposed after every stage.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flagsim.dynamics.rhs import Model, State
from flagsim.kernels.rod import rotate_frames

Stepper = Callable[[Model, State, float, float], State]


def _advance(model: Model, state: State, rates, t_new: float, dt: float) -> State:
    """``state`` moved by ``rates`` = (V, W, U) over dt, with the motors set for t_new."""
    V, W, U = rates
    D = np.empty_like(state.D)
    rotate_frames(state.D, W, dt, D)
    new = State(state.X + dt * V, D, state.P + dt * U)
    model.constrain(new, t_new)
    return new


def euler(model: Model, state: State, t: float, dt: float) -> State:
    """Forward Euler, as in the paper (Eqs. 17-18): first order."""
    return _advance(model, state, model.rates(state, t), t + dt, dt)


def heun(model: Model, state: State, t: float, dt: float) -> State:
    """Heun's method (explicit trapezoid, RK2): second order, two right-hand sides a step.

    The triads turn by the mean of the two angular velocities, which keeps second order on
    the rotation group (the commutator error is O(dt^3)).  Its stability interval on the
    negative real axis is Euler's, so it buys accuracy, not a larger step.
    """
    k1 = model.rates(state, t)
    k2 = model.rates(_advance(model, state, k1, t + dt, dt), t + dt)
    mean = tuple(0.5 * (a + b) for a, b in zip(k1, k2, strict=True))
    return _advance(model, state, mean, t + dt, dt)


STEPPERS: dict[str, Stepper] = {"euler": euler, "heun": heun}
