"""Position error at t_end of a relaxing, motor-driven 3 um rod (ds = 0.1 um) against the
number of right-hand sides, for Euler and Heun; reference: Heun at dt = 2.5e-8 s."""

from __future__ import annotations

import dataclasses

import numpy as np

from flagsim.dynamics.rhs import Model
from flagsim.dynamics.steppers import STEPPERS
from flagsim.model.flagellum import Flagellum
from flagsim.model.polymorph import TABLE_I
from flagsim.model.scene import build_scene


def add_arguments(p) -> None:
    p.add_argument("--t-end", dest="t_end", type=float, default=2e-4, help="s")


def run(t_end: float = 2e-4):
    form = TABLE_I["normal"]
    scene = build_scene([Flagellum(filament_length=2.94)], ds=0.1, eps=0.35)
    n = scene.n_nodes
    X0 = np.zeros((n, 3))
    X0[:, 2] = scene.s
    omega0 = np.zeros_like(scene.omega0)
    omega0[:] = (0.0, form.kappa0, form.tau0)
    scene = dataclasses.replace(scene, X0=X0, D0=np.tile(np.eye(3), (n, 1, 1)), omega0=omega0)
    model = Model(scene)

    def positions(name, dt):
        state = model.initial_state()
        for i in range(round(t_end / dt)):
            state = STEPPERS[name](model, state, i * dt, dt)
        return state.X

    reference = positions("heun", 2.5e-8)
    rows = []
    for name, rhs_per_step in (("euler", 1), ("heun", 2)):
        for dt in (4e-6, 2e-6, 1e-6, 5e-7):
            error = float(np.abs(positions(name, dt) - reference).max())
            rows.append(
                {
                    "integrator": name,
                    "dt_s": dt,
                    "rhs_evaluations": round(t_end / dt) * rhs_per_step,
                    "max_position_error_um": error,
                }
            )
    return rows
