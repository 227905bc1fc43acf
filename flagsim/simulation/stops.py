"""Callbacks that end a run once it has answered its question."""

from __future__ import annotations

import itertools

import numpy as np

# um: a bundle is complete when every pair of free ends is this close (about a helix
# diameter plus D_m; docs/reference/metrics.md)
BUNDLE_UM = 0.5


def pair_distances(tips: np.ndarray) -> np.ndarray:
    """(frames, pair) distances between the tips (frames, flagella, 3) of every pair of
    flagella, in itertools.combinations order (um)."""
    pairs = list(itertools.combinations(range(tips.shape[1]), 2))
    if not pairs:
        return np.zeros((tips.shape[0], 0))
    return np.stack([np.linalg.norm(tips[:, a] - tips[:, b], axis=-1) for a, b in pairs], axis=1)


def tips_within(tips: np.ndarray, distance: float) -> np.ndarray:
    """(frames,) whether every pair of the tips (frames, flagella, 3), um, is within
    ``distance`` um; False for fewer than two flagella."""
    d = pair_distances(tips)
    return np.all(d <= distance, axis=1) & (d.shape[1] > 0)


def bundled_since(t: np.ndarray, tips: np.ndarray, distance: float) -> float | None:
    """Start (s) of the trailing run of frames (times ``t``, tips (frames, flagella, 3)) whose
    tips are all within ``distance``; None if the last frame's are not."""
    inside = tips_within(tips, distance)
    if not inside.size or not inside[-1]:
        return None
    out = np.flatnonzero(~inside)
    return float(t[out[-1] + 1] if out.size else t[0])


class BundleStop:
    """Stop the run (``stop_reason`` "bundled") once every pair of tips has stayed within
    ``distance`` um for ``hold`` s, checked every ``every`` steps (the output frames, so that
    a resumed run, given the ``since`` of its frames on file, stops where the uninterrupted
    one does)."""

    def __init__(self, every: int, tips: np.ndarray, distance: float, hold: float, since=None):
        self.every = every
        self.tips = tips  # the tip node of each flagellum
        self.distance = distance
        self.hold = hold
        self.since = since  # s: when the tips last came together

    def __call__(self, sim) -> None:
        if not tips_within(sim.state.X[self.tips][None], self.distance)[0]:
            self.since = None
            return
        if self.since is None:
            self.since = sim.t
        if sim.t - self.since >= self.hold - 1e-9 * sim.dt:
            sim.stop("bundled")
