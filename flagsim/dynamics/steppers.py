"""Time steppers.  A stepper maps (model, state, t, dt) to the state at t + dt.

Positions advance with the velocity; triads turn rigidly by W dt (Rodrigues), so they stay
orthonormal to round-off whatever the scheme.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flagsim.dynamics.rhs import Model, State
from flagsim.kernels.rod import rotate_frames

Stepper = Callable[[Model, State, float, float], State]


def euler(model: Model, state: State, t: float, dt: float) -> State:
    """Forward Euler, as in the paper (Eqs. 17-18)."""
    V, W, U = model.rates(state, t)
    D = np.empty_like(state.D)
    rotate_frames(state.D, W, dt, D)
    new = State(state.X + dt * V, D, state.P + dt * U)
    model.constrain(new, t + dt)
    return new


STEPPERS: dict[str, Stepper] = {"euler": euler}
