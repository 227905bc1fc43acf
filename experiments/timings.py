"""Estimate each experiment's wall time on this machine from its measured step cost.

    python experiments/timings.py            # Markdown table for experiments/README.md

For every experiment and resolution preset: compose its config as ``flagsim`` would, build
the scene of each sweep point, time a few hundred steps of its integrator (the implicit
stepper's factorizations amortized as in a run; 1 Numba thread per job
when the experiment is a sweep run 2 at a time, as joblib does here; all cores otherwise),
and multiply by the number of steps.  Output writing adds a few per cent.  Two jobs sharing
this machine each run about 1.5x slower than one alone (measured on the Fig. 10 sweep:
0.66 ms against 0.45 ms per step), so sweep estimates include that factor.
"""

from __future__ import annotations

import itertools
import os
import time

import numba
from omegaconf import OmegaConf

from flagsim.config import compose
from flagsim.config.build import build_scene_from, to_config
from flagsim.config.solver import stepper_from
from flagsim.dynamics.rhs import Model

SHARING = 1.5  # slowdown of each job when the sweep runs two at a time
EXPERIMENTS = ["fig4a", "fig4b", "fig5", "fig7", "fig8", "fig10", "fig11", "fig12", "fig13"]


def sweep_points(cfg) -> list[list[str]]:
    params = OmegaConf.select(cfg, "hydra.sweeper.params") or {}
    axes = [[f"{k}={v}" for v in str(vals).split(",")] for k, vals in params.items()]
    return [list(p) for p in itertools.product(*axes)] or [[]]


def step_cost(overrides: list[str], steps: int = 200) -> tuple[float, int]:
    cfg = compose(overrides)
    c = to_config(OmegaConf.to_container(cfg, resolve=True))
    sv = c.solver
    model = Model(build_scene_from(c), sv.precision)
    step = stepper_from(sv, model.scene.eps, sv.dt)
    state = model.initial_state()
    for i in range(5):
        state = step(model, state, i * sv.dt, sv.dt)
    t0 = time.perf_counter()
    for i in range(5, 5 + steps):
        state = step(model, state, i * sv.dt, sv.dt)
    return (time.perf_counter() - t0) / steps, round(c.t_end / c.solver.dt)


def main() -> None:
    cores = os.cpu_count() or 1
    rows = []
    for name in EXPERIMENTS:
        for res in ("quick", "paper"):
            base = [f"experiment={name}", f"resolution={res}"]
            points = sweep_points(compose(base, hydra=True))
            parallel = min(cores, len(points)) if len(points) > 1 else 1
            numba.set_num_threads(1 if len(points) > 1 else cores)
            total = 0.0
            for p in points:
                cost, n = step_cost(base + p)
                total += cost * n
            rows.append(
                (name, res, len(points), total / parallel * (SHARING if parallel > 1 else 1))
            )
    print("| experiment | resolution | jobs | estimated wall time |")
    print("|---|---|---|---|")
    for name, res, jobs, wall in rows:
        print(f"| {name} | {res} | {jobs} | {_human(wall)} |")


def _human(seconds: float) -> str:
    for unit, size in (("d", 86400), ("h", 3600), ("min", 60)):
        if seconds >= size:
            return f"{seconds / size:.1f} {unit}"
    return f"{seconds:.0f} s"


if __name__ == "__main__":
    main()
