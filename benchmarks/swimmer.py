"""Wall per simulated second of a free-swimming cell against the same flagella tethered.

    python benchmarks/run.py swimmer                      # swimmer, quick resolution
    python benchmarks/run.py swimmer --experiment ecoli   # four flagella on a spherocylinder

Each scene is built from the experiment's config at the ``--resolution`` preset and stepped
by its integrator: "free" as configured, "held" with the body held fixed (body.free=false),
"tethered" without a body, the motors where the body held them and their reactions on a
tethered cell body of the same radius behind them (motor.body_radius), and "point" the
paper's point motor.  Each runs ``--warm`` simulated seconds first (compiles, first
factorizations), then ``--span`` timed, the four in turn ``--repeats`` times (medians):
side by side, so that a machine's load weighs on all alike.  The body adds its surface's
sums (u at its points from the nodes, (u, w) at the nodes from its points: for ecoli's 314
points against 608 nodes at quick, each half the pairs of the nodes' own sums) and one
product with its inverse mobility a step; the rest is the flagella's.  Like the flagsim command
(flagsim/__init__.py), the benchmarks run with one BLAS thread unless the user sets one.
"""

from __future__ import annotations

import statistics
import time

from flagsim.config import compose
from flagsim.config.build import build_scene_from, to_config
from flagsim.config.solver import stepper_from
from flagsim.dynamics.rhs import Model


def _variants(experiment: str, resolution: str) -> dict[str, list[str]]:
    base = [f"experiment={experiment}", f"resolution={resolution}"]
    config = to_config(compose(base))
    radius = config.body.radius if config.body.shape == "sphere" else 0.5 * config.body.width
    scene = build_scene_from(config)
    slots = ",".join(
        f"{{position:{list(fl.motor.position)},axis:{list(fl.motor.axis)}}}"
        for fl in scene.flagella
    )
    tethered = [*base, "body.shape=none", "scene.layout=list", f"scene.flagella=[{slots}]"]
    return {
        "free": base,
        "held": [*base, "body.free=false"],
        "tethered": [*tethered, f"motor.body_radius={radius}"],
        "point": tethered,
    }


def wall_per_simulated_second(overrides: list[str], warm: float, span: float) -> float:
    """Wall seconds per simulated second of the scene ``overrides`` compose."""
    config = to_config(compose(overrides))
    scene = build_scene_from(config)
    dt = config.solver.dt
    model = Model(scene, config.solver.precision, "cpu")
    stepper = stepper_from(config.solver, scene.eps, dt)
    state, step = model.initial_state(), 0
    for _ in range(round(warm / dt)):
        state = stepper(model, state, step * dt, dt)
        step += 1
    t0 = time.perf_counter()
    n = round(span / dt)
    for _ in range(n):
        state = stepper(model, state, step * dt, dt)
        step += 1
    return (time.perf_counter() - t0) / (n * dt)


def add_arguments(p) -> None:
    p.add_argument("--experiment", default="swimmer", help="swimmer | ecoli")
    p.add_argument("--resolution", default="quick", help="quick | medium | paper")
    p.add_argument("--warm", type=float, default=1e-3, help="simulated s before timing")
    p.add_argument("--span", type=float, default=2e-3, help="simulated s timed")
    p.add_argument("--repeats", type=int, default=3)


def run(
    experiment: str = "swimmer",
    resolution: str = "quick",
    warm: float = 1e-3,
    span: float = 2e-3,
    repeats: int = 3,
) -> list[dict]:
    variants = _variants(experiment, resolution)
    times: dict[str, list[float]] = {name: [] for name in variants}
    for _ in range(repeats):
        for name, overrides in variants.items():
            times[name].append(wall_per_simulated_second(overrides, warm, span))
    tethered = statistics.median(times["tethered"])
    return [
        {
            "scene": f"{experiment} {name}",
            "wall_s_per_sim_s": statistics.median(t),
            "over_tethered": statistics.median(t) / tethered,
        }
        for name, t in times.items()
    ]
