"""Checkpoints: the state at a frame the writer has flushed, and what a resumed run needs
besides it to repeat the uninterrupted one.

:class:`Checkpoint` is what a checkpoint holds; :class:`Checkpointer` writes one after each
batch of frames reaches the result file (the writer calls it: a checkpoint is never ahead of
the frames on disk).  A result ``result.h5`` keeps its checkpoint in ``result.ckpt.npz``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


def checkpoint_path(output: str | Path) -> Path:
    """Where the checkpoint of the result ``output`` lives."""
    return Path(output).with_suffix(".ckpt.npz")


@dataclass(frozen=True)
class Checkpoint:
    """The state after ``step`` steps: positions X (N, 3) um, triads D (N, 3, 3), tracers P
    (T, 3) um; ``stepper``: what the stepper remembers between steps (its ``memory()``: an
    adaptive stepper's next substep, say); ``frame``: what the frame's diagnostics need to
    be recomputed (:meth:`~flagsim.simulation.diagnostics.FluxAverage.memory`); ``body``: a
    cell body's pose, the fields of :class:`~flagsim.dynamics.body.BodyState` by name
    (empty without a body); ``drive``: the constant-torque motors' angles and rates (M, 2)
    (None without one); ``dt``: the step (s) that ``step`` counts, shorter than the configured
    one where the run went back and on at a shorter step (``solver.retries``; None in
    checkpoints written before a run could change its step: the configured one)."""

    step: int
    X: np.ndarray
    D: np.ndarray
    P: np.ndarray
    stepper: dict[str, np.ndarray] = field(default_factory=dict)
    frame: dict[str, np.ndarray] = field(default_factory=dict)
    body: dict[str, np.ndarray] = field(default_factory=dict)
    drive: np.ndarray | None = None
    dt: float | None = None

    def save(self, path: str | Path) -> None:
        """Write to ``path`` atomically: a kill while writing leaves the previous one."""
        path = Path(path)
        tmp = path.with_suffix(".tmp.npz")
        stepper = {f"stepper_{k}": v for k, v in self.stepper.items()}
        kept = {f"frame_{k}": v for k, v in self.frame.items()}
        kept |= {f"body_{k}": v for k, v in self.body.items()}
        kept |= {} if self.drive is None else {"drive": self.drive}
        kept |= {} if self.dt is None else {"dt": self.dt}
        np.savez(tmp, step=self.step, X=self.X, D=self.D, P=self.P, **stepper, **kept)
        tmp.replace(path)

    @classmethod
    def load(cls, path: str | Path) -> Checkpoint:
        """A checkpoint written by :meth:`save` (or by flagsim before steppers had a memory:
        its substep ``h``)."""
        with np.load(path) as z:
            stepper = {
                k.removeprefix("stepper_"): z[k] for k in z.files if k.startswith("stepper_")
            }
            if "h" in z.files and np.isfinite(z["h"]):
                stepper["h"] = z["h"]
            frame = {k.removeprefix("frame_"): z[k] for k in z.files if k.startswith("frame_")}
            body = {k.removeprefix("body_"): z[k] for k in z.files if k.startswith("body_")}
            drive = z["drive"] if "drive" in z.files else None
            dt = float(z["dt"]) if "dt" in z.files else None
            return cls(int(z["step"]), z["X"], z["D"], z["P"], stepper, frame, body, drive, dt)


def save_checkpoint(path: Path, sim, t_frame: float, frame: dict | None = None) -> bool:
    """Save the simulation's state as :class:`Checkpoint` at ``path`` if it is the frame's
    at ``t_frame`` (s), with the stepper's ``memory()`` and the frame's diagnostics'
    ``frame``, and say whether it did; else keep the checkpoint there."""
    if t_frame != sim.t:
        return False  # the state in hand is not the frame's
    memory = sim.stepper.memory() if hasattr(sim.stepper, "memory") else {}
    st = sim.state
    body = {} if st.body is None else dataclasses.asdict(st.body)
    point = Checkpoint(sim.step, st.X, st.D, st.P, memory, frame or {}, body, st.drive, sim.dt)
    point.save(path)
    return True


class Checkpointer:
    """Saves a :class:`Checkpoint` at ``path`` after each batch the writer flushes (the
    writer calls it with the batch's last frame time), with ``frame_memory()``: what the
    frame's diagnostics need (a flux average's sums).  ``saved``: whether it has saved one
    (a checkpoint already at ``path`` may be another run's, one this run replaces)."""

    def __init__(self, path: str | Path, frame_memory: Callable[[], dict] | None = None):
        self.path = Path(path)
        self.frame_memory = frame_memory
        self.saved = False

    def __call__(self, sim, t_frame: float) -> None:
        frame = self.frame_memory() if self.frame_memory is not None else {}
        self.saved = save_checkpoint(self.path, sim, t_frame, frame) or self.saved
