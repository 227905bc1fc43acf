"""Progress bar over simulated time (tqdm), shown on interactive terminals only."""

from __future__ import annotations

import os
import sys

from tqdm import tqdm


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
