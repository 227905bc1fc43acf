"""Time steppers.  A stepper maps (model, X, D, t, dt) to the state at t + dt.

Positions advance with the velocity; triads turn rigidly by W dt (Rodrigues), so they stay
orthonormal to round-off whatever the scheme.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flagsim.dynamics.rhs import Model
from flagsim.kernels.rod import rotate_frames

Stepper = Callable[[Model, np.ndarray, np.ndarray, float, float], tuple[np.ndarray, np.ndarray]]


def euler(model: Model, X: np.ndarray, D: np.ndarray, t: float, dt: float):
    """Forward Euler, as in the paper (Eqs. 17-18)."""
    V, W = model.rates(X, D, t)
    Xn = X + dt * V
    Dn = np.empty_like(D)
    rotate_frames(D, W, dt, Dn)
    model.constrain(Xn, Dn, t + dt)
    return Xn, Dn


STEPPERS: dict[str, Stepper] = {"euler": euler}
