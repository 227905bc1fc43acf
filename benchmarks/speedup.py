"""Wall time per simulated second at the paper's physics, the default stepper against the
paper's forward Euler, timed alternately from the same states: the speedup.

The paper's forward Euler (1e-7 s, float64 sums) against ``resolution=paper``'s default,
the implicit stepper at 5e-6 s with float32 sums (``steps`` steps, so its factorizations,
every 50 steps, are amortized as in a run, and a substep it shortens counts), for 1 and 4
flagella from a spun-up state, and for the four in contact (Fig. 8's ring at t = 0.1566 s
and its tight bundle at 0.316 s, states in tests/data/); medians over ``repeats``.  Each of
``variants`` ("merge=4", "refresh=100": settings of the implicit stepper) adds a column and
its speedup; a variant may set the step too ("turn_segments=true,dt=4e-5")."""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np

from flagsim.config.build import build_scene_from, to_config
from flagsim.dynamics.implicit import implicit_stepper, with_settings
from flagsim.dynamics.rhs import Model, State
from flagsim.dynamics.steppers import euler

DATA = Path(__file__).resolve().parents[1] / "tests" / "data"
BUNDLES = (DATA / "fig8_bundle.npz", DATA / "fig8_tight_bundle.npz")


def add_arguments(p) -> None:
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument(
        "--variants",
        nargs="*",
        default=[],
        help="implicit settings (and dt, s) to time too, e.g. merge=4 turn_segments=true,dt=4e-5",
    )


def run_steps(stepper, model, state, t0: float, dt: float, steps: int):
    """``state`` after ``steps`` steps of ``dt`` from time t0."""
    for i in range(steps):
        state = stepper(model, state, t0 + i * dt, dt)
    return state


def run(repeats: int = 3, steps: int = 200, variants=()):
    ring = {"scene": {"layout": "ring"}}
    scenes = [("1 flagellum", {}, None), ("4 flagella, ring", ring, None)]
    for path in BUNDLES:
        t = float(np.load(path)["t"])
        scenes.append((f"4 flagella in contact, t = {t:.4g} s", ring, path))
    settings = {"": ({}, 5e-6)}  # label: (implicit settings, step in s)
    for v in variants:
        kw = dict(pair.split("=") for pair in v.split(","))
        dt = float(kw.pop("dt", 5e-6))
        settings["".join(f"_{k}={x}" for k, x in kw.items()) + f"_{dt:g}"] = (kw, dt)
    rows = []
    for name, cfg, start in scenes:
        scene = build_scene_from(to_config(cfg))
        models = {p: Model(scene, p) for p in ("float64", "float32")}
        if start is None:
            t_start, state = 1e-3, Model(scene).initial_state()
            state = run_steps(implicit_stepper(), models["float64"], state, 0.0, 1e-5, 100)
        else:
            data = np.load(start)
            t_start, state = float(data["t"]), State(data["X"], data["D"], np.zeros((0, 3)))
        cases = [("euler", lambda: euler, 1e-7, "float64")]
        cases += [
            (k, lambda kw=kw: with_settings(implicit_stepper(), kw), dt, "float32")
            for k, (kw, dt) in settings.items()
        ]
        times: dict = {key: [] for key, *_ in cases}
        for _ in range(repeats):
            for key, make, dt, p in cases:
                t0 = time.perf_counter()
                run_steps(make(), models[p], state, t_start, dt, steps)
                times[key].append((time.perf_counter() - t0) / steps / dt)
        e = statistics.median(times["euler"])
        row = {"scene": name, "nodes": scene.n_nodes, "euler_1e-7_wall_s_per_sim_s": e}
        for key in settings:
            i = statistics.median(times[key])
            row[f"implicit_float32{key or '_5e-06'}_wall_s_per_sim_s"] = i
            row[f"speedup{key}"] = e / i
        rows.append(row)
    return rows
