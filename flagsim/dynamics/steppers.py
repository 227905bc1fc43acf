"""Time steppers.  A stepper maps (model, state, t, dt) to the state at t + dt.

Positions advance with the velocity; triads turn rigidly by W dt (Rodrigues), so they stay
orthonormal to round-off whatever the scheme.  Motor nodes are re-imposed after every stage.
What the state carries beside its nodes (a cell body's pose, constant-torque motors) advances
with :attr:`Rates.carried`, by the same scheme as the nodes.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flagsim.dynamics.rhs import Model, Rates, State
from flagsim.kernels.rod import rotate_frames

Stepper = Callable[[Model, State, float, float], State]


class BlowupError(RuntimeError):
    """The state became non-finite, a strain passed its bound, or no step could be taken."""


def _advance(model: Model, state: State, rates: Rates, t_new: float, dt: float) -> State:
    """``state`` moved by ``rates`` over dt, with the motors set for t_new."""
    D = np.empty_like(state.D)
    rotate_frames(state.D, rates.W, dt, D)
    carried = model.advanced(state, rates.carried, dt)
    new = State(state.X + dt * rates.V, D, state.P + dt * rates.U, **carried)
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
    return _advance(model, state, k1.mean(k2), t + dt, dt)


STEPPERS: dict[str, Stepper] = {"euler": euler, "heun": heun}


class Adaptive:
    """Heun with an embedded Euler error estimate, error control and rollback.

    One call advances the loop's step dt in substeps h <= dt.  Each substep computes Euler and
    Heun from the same two right-hand sides; their difference (h/2)|k2 - k1| estimates
    Euler's local error and bounds Heun's, which is kept (local extrapolation).  The error is
    the largest change of a position or of a triad vector times eps (so both are in um);
    a substep whose error passes ``tolerance`` (um), or whose state is not finite, is
    rejected: the state rolls back and h shrinks.  After each substep h is scaled by
    0.9 (tolerance/error)^(1/2), within [0.2, 2].  Past the explicit stability limit the
    error estimate grows step by step, so the controller also finds that limit by itself.

    ``h`` (s) is the substep the next call starts with; it is saved in checkpoints
    (:meth:`memory`) so that a resumed run repeats the uninterrupted one.  A substep pushed
    below 1e-4 of the first one stops the run (:class:`BlowupError`) rather than crawl.
    ``accepted`` and ``rejected`` count the run's substeps (kept in checkpoints: a resumed
    run counts on).
    """

    def __init__(self, tolerance: float, first_step: float, eps: float):
        self.tolerance = tolerance
        self.h = first_step
        self.h_min = 1e-4 * first_step
        self.eps = eps
        self.accepted = 0
        self.rejected = 0

    def memory(self) -> dict[str, np.ndarray]:
        """What a checkpoint keeps so that a resumed run repeats this one."""
        return {
            "h": np.float64(self.h),
            "accepted": np.int64(self.accepted),
            "rejected": np.int64(self.rejected),
        }

    def recall(self, memory: dict[str, np.ndarray]) -> None:
        """Take up :meth:`memory` from a checkpoint."""
        if "h" in memory:
            self.h = float(memory["h"])
        self.accepted = int(memory.get("accepted", 0))
        self.rejected = int(memory.get("rejected", 0))

    def _error(self, a: State, b: State) -> float:
        dx = np.abs(a.X - b.X).max(initial=0.0)
        dd = np.abs(a.D - b.D).max(initial=0.0) * self.eps
        return max(dx, dd) / self.tolerance

    def __call__(self, model: Model, state: State, t: float, dt: float) -> State:
        t_end = t + dt
        k1 = None
        while t < t_end - 1e-9 * dt:
            h = min(self.h, t_end - t)
            if k1 is None:
                k1 = model.rates(state, t)
            predictor = _advance(model, state, k1, t + h, h)
            k2 = model.rates(predictor, t + h)
            new = _advance(model, state, k1.mean(k2), t + h, h)
            error = self._error(new, predictor)
            ok = bool(np.isfinite(error)) and error <= 1.0
            factor = 0.2 if not np.isfinite(error) else 0.9 / max(error, 1e-12) ** 0.5
            factor = min(2.0, max(0.2, factor))
            if ok:
                state, t, k1 = new, t + h, None
                self.accepted += 1
                if h == self.h or factor < 1.0:  # a substep cut short to land on t_end
                    self.h = h * factor  # says nothing about a longer one
            else:
                self.rejected += 1
                self.h = h * factor
                if self.h < self.h_min:
                    raise BlowupError(
                        f"the adaptive step fell below {self.h_min:.3g} s at t = {t:.6g} s "
                        f"(error {error:.3g} x solver.tolerance = {self.tolerance:.3g} um): the "
                        "rod is folding or blowing up there; check the scene, or loosen "
                        "solver.tolerance"
                    )
        return state
