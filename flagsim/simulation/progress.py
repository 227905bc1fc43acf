"""Progress: a bar over simulated time (tqdm) on interactive terminals, else log lines."""

from __future__ import annotations

import logging
import os
import sys
import time

import numpy as np
from tqdm import tqdm

from flagsim.dynamics.implicit import REMEDY_CAUSES
from flagsim.simulation.diagnostics import stepper_counts


def interactive() -> bool:
    return sys.stderr.isatty() and not os.environ.get("CI")


class Progress:
    """Every ``every`` steps advance a bar in simulated seconds with steps/s and ETA."""

    def __init__(self, every: int, t_end: float):
        self.every = every
        self._bar = tqdm(
            total=t_end,
            unit="s",
            unit_scale=False,
            dynamic_ncols=True,
            bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} s [{elapsed}<{remaining}] {postfix}",
        )

    def __call__(self, sim) -> None:
        self._bar.update(sim.t - self._bar.n)
        elapsed = self._bar.format_dict["elapsed"]
        if elapsed > 0:
            self._bar.set_postfix_str(f"{sim.step / elapsed:.0f} steps/s", refresh=False)

    def finish(self, sim) -> None:
        self._bar.close()


class ProgressLog:
    """Every ``every`` steps log the simulated time reached and the wall time it took, so a
    long run in the background shows its pace (and, with an implicit stepper, its
    substeps and why its step control stepped in, LinearlyImplicit.remedies) in the
    job's log."""

    def __init__(self, every: int, t_end: float):
        self.every = every
        self.t_end = t_end
        self._log = logging.getLogger("flagsim")
        self._last = None  # (wall, simulated time, substeps, remedies)

    def __call__(self, sim) -> None:
        counts = stepper_counts(sim.stepper)
        now, substeps = time.perf_counter(), counts.get("accepted")
        remedies = counts.get("remedies")
        remedies = None if remedies is None else remedies.copy()
        if self._last is not None and sim.t > self._last[1]:
            wall, t, before, remedied = self._last
            pace = (now - wall) / (sim.t - t)
            extra = "" if substeps is None else f", {substeps - before} substeps"
            if remedies is not None and remedied is not None:
                extra += remedy_counts(remedies - remedied)
            self._log.info(
                f"t = {sim.t:.6g} s of {self.t_end:.6g} s: {now - wall:.0f} s wall for the last "
                f"{sim.t - t:.3g} s ({pace:.3g} s per simulated s{extra})"
            )
        self._last = (now, sim.t, substeps, remedies)


def remedy_counts(counts: np.ndarray) -> str:
    """'; step control: strain_jump 3, wobble 1' for the nonzero counts by REMEDY_CAUSES."""
    named = [f"{c} {n}" for c, n in zip(REMEDY_CAUSES, counts, strict=True) if n]
    return f"; step control: {', '.join(named)}" if named else ""
