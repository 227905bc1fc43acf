"""The time loop.  It knows nothing about files or plots: callbacks do that on schedules.

A callback is any object with an integer ``every`` (run every that many steps, and at step
0) and ``__call__(sim)``; it may also have ``finish(sim)``, called once when the loop ends,
normally or not, and may end the run early with ``sim.stop(reason)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from flagsim.dynamics.rhs import Model, State
from flagsim.dynamics.steppers import BlowupError, Stepper


class Callback(Protocol):
    every: int

    def __call__(self, sim: Simulation) -> None: ...


def steps_between(interval: float, dt: float) -> int:
    """Whole number of steps closest to ``interval`` seconds (at least one)."""
    return max(1, round(interval / dt))


class Simulation:
    """Advance ``model`` from ``state`` at step ``step0`` to step ``n_steps`` (dt in s).

    Time is step x dt, so a run resumed at step k sees exactly the times of an uninterrupted one.
    """

    def __init__(
        self,
        model: Model,
        stepper: Stepper,
        dt: float,
        n_steps: int,
        state: State,
        step0: int = 0,
        callbacks: Sequence[Callback] = (),
    ):
        self.model = model
        self.stepper = stepper
        self.dt = dt
        self.n_steps = n_steps
        self.step = step0
        self.state = state
        self.callbacks = list(callbacks)
        # why the run stopped early ("hook folded", "blew up", "bundled"); set by whoever
        # stops it
        self.stop_reason = ""
        self._stopped = False

    @property
    def t(self) -> float:
        """Simulated time (s); computed from the step count so it does not drift."""
        return self.step * self.dt

    def stop(self, reason: str) -> None:
        """End the run after this step, before ``n_steps``, for ``reason`` (a callback's
        verdict that the run has answered its question)."""
        self.stop_reason = reason
        self._stopped = True

    def _notify(self) -> None:
        for cb in self.callbacks:
            if self.step % cb.every == 0 or self.step == self.n_steps:
                cb(self)

    def run(self) -> Simulation:
        try:
            self._notify()
            while self.step < self.n_steps and not self._stopped:
                self.state = self.stepper(self.model, self.state, self.t, self.dt)
                self.step += 1
                self._notify()
        except BlowupError:
            self.stop_reason = self.stop_reason or "blew up"
            raise
        finally:
            for cb in self.callbacks:
                finish = getattr(cb, "finish", None)
                if finish is not None:
                    finish(self)
        return self
