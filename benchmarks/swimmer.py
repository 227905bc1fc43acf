"""CPU seconds per simulated second of a free-swimming cell against the same flagella tethered.

    python benchmarks/run.py swimmer                      # swimmer, quick resolution
    python benchmarks/run.py swimmer --experiment ecoli   # four flagella on a spherocylinder
    python benchmarks/run.py swimmer --experiment ecoli --free body.far_sources=100  # one more

``--set KEY=VALUE`` changes every scene's config; ``--free KEY=VALUE`` adds a free scene
with that change, beside the others (what a body option costs or saves, side by side).

Each scene is built from the experiment's config at the ``--resolution`` preset and stepped
by its integrator: "free" as configured, "held" with the body held fixed (body.free=false),
"tethered" without a body, the motors where the body held them and their reactions on a
tethered cell body of the same radius behind them (motor.body_radius), and "point" the
paper's point motor.  Each is built once and runs ``--warm`` simulated seconds (compiles,
first factorizations); then the four take turns stepping on by ``--span``, ``--repeats``
rounds, so that all pass through the same simulated times and a round's load weighs on
its four alike: the medians of each scene's CPU time and of its ratio to the tethered
scene's in the same round.  The body adds its surface's
sums (u at its points from the nodes, (u, w) at the nodes from its points: for ecoli's 314
points against 608 nodes at quick, each half the pairs of the nodes' own sums) and one
product with its inverse mobility a step; the rest is the flagella's.  Like the flagsim command
(flagsim/__init__.py), the benchmarks run with one BLAS thread unless the user sets one.
With one Numba thread as well, the process's CPU time is its wall time on a quiet core; it
is what is timed, because on a shared machine a neighbour that holds the core for a while
adds to the wall time of whichever scene runs then (beside one long run, repeats of one
scene ranged over 70 % in wall time and over 2 % in CPU time).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

from flagsim.config import compose
from flagsim.config.build import build_scene_from, to_config
from flagsim.config.solver import stepper_from
from flagsim.dynamics.rhs import Model, State


def _variants(
    experiment: str, resolution: str, dt: float | None = None, settings: tuple[str, ...] = ()
) -> dict[str, list[str]]:
    base = [f"experiment={experiment}", f"resolution={resolution}", *settings]
    base += [] if dt is None else [f"solver.dt={dt}"]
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


@dataclass
class _Scene:
    """A scene stepping on: its model, stepper and state at ``step`` steps of ``dt`` (s)."""

    model: Model
    stepper: Callable[[Model, State, float, float], State]
    state: State
    dt: float
    step: int = 0


def _started(overrides: list[str], warm: float) -> _Scene:
    """The scene ``overrides`` compose, stepped ``warm`` simulated seconds."""
    config = to_config(compose(overrides))
    scene = build_scene_from(config)
    model = Model(scene, config.solver.precision, "cpu")
    dt = config.solver.dt
    run = _Scene(model, stepper_from(config.solver, scene.eps, dt), model.initial_state(), dt)
    cpu_per_simulated_second(run, warm)
    return run


def cpu_per_simulated_second(run: _Scene, span: float) -> float:
    """CPU seconds per simulated second of stepping ``run`` on by ``span`` (s)."""
    n = round(span / run.dt)
    t0 = time.process_time()
    for _ in range(n):
        run.state = run.stepper(run.model, run.state, run.step * run.dt, run.dt)
        run.step += 1
    return (time.process_time() - t0) / (n * run.dt) if n else 0.0


def add_arguments(p) -> None:
    p.add_argument("--experiment", default="swimmer", help="swimmer | ecoli")
    p.add_argument("--resolution", default="quick", help="quick | medium | paper")
    p.add_argument("--warm", type=float, default=1e-3, help="simulated s before timing")
    p.add_argument("--span", type=float, default=2e-3, help="simulated s timed")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--dt", type=float, default=None, help="solver.dt (s); default: the preset's")
    p.add_argument(
        "--set",
        dest="settings",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a config override for every scene (body.spacing=0.075)",
    )
    p.add_argument(
        "--free",
        dest="free_too",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="one more free scene with this override (body.far_sources=100)",
    )


def run(
    experiment: str = "swimmer",
    resolution: str = "quick",
    warm: float = 1e-3,
    span: float = 2e-3,
    repeats: int = 3,
    dt: float | None = None,
    settings: tuple[str, ...] = (),
    free_too: tuple[str, ...] = (),
) -> list[dict]:
    variants = _variants(experiment, resolution, dt, tuple(settings))
    variants |= {f"free {o}": [*variants["free"], o] for o in free_too}
    runs = {name: _started(o, warm) for name, o in variants.items()}
    times: dict[str, list[float]] = {name: [] for name in runs}
    ratios: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(repeats):
        turn = {name: cpu_per_simulated_second(run, span) for name, run in runs.items()}
        for name, cpu in turn.items():
            times[name].append(cpu)
            ratios[name].append(cpu / turn["tethered"])
    return [
        {
            "scene": f"{experiment} {name}",
            "cpu_s_per_sim_s": statistics.median(times[name]),
            "over_tethered": statistics.median(ratios[name]),
        }
        for name in runs
    ]
