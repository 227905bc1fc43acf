"""Seconds per forward-Euler step for scenes that model more and more (paper parameters),
each against the least a step can do (the yardstick: loads, one kernel call, update)."""

from __future__ import annotations

import numpy as np
from _timing import median_time

from flagsim.config.build import build_scene_from, to_config
from flagsim.dynamics.rhs import Model, State
from flagsim.dynamics.steppers import euler
from flagsim.kernels.rod import loads, rotate_frames
from flagsim.kernels.stokes import rs_uw_soa


def bare_stepper(model):
    """The least a step of ``model``'s scene can do: elastic loads, one kernel call, Euler,
    the motor constraint; no contact, polymorph or tracer code at all."""
    sc = model.scene
    uw = np.empty((6, sc.n_nodes))
    slip = 1.0 / (sc.fluid.drag * sc.ds_node)[:, None]  # the nodes' drag, as the model's
    g, m = np.empty((sc.n_nodes, 3)), np.empty((sc.n_nodes, 3))
    omega, sigma = np.empty((sc.n_nodes - 1, 3)), np.empty((sc.n_nodes - 1, 3))

    def step(model, state, t, dt):
        loads(state.X, state.D, sc.seg, sc.ds, sc.a, sc.b, sc.omega0, g, m, omega, sigma)
        x = np.ascontiguousarray(state.X.T)
        gt, mt = np.ascontiguousarray(g.T), np.ascontiguousarray(m.T)
        rs_uw_soa(x, x, gt, mt, sc.eps, sc.fluid.viscosity, uw)
        D = np.empty_like(state.D)
        rotate_frames(state.D, np.ascontiguousarray(uw[3:].T), dt, D)
        new = State(state.X + dt * (uw[:3].T + g * slip), D, state.P)
        model.constrain(new, t + dt)
        return new

    return step


def add_arguments(p) -> None:
    p.add_argument("--ds", type=float, default=0.03, help="point spacing, um")
    p.add_argument("--repeats", type=int, default=7)


def run(ds: float = 0.03, repeats: int = 7):
    """A row per scene: microseconds per step and the ratio to the yardstick's."""
    dt = 1e-7 * (ds / 0.03) ** 2
    base = {"discretization": {"ds": ds}}
    cases = [
        ("1 flagellum, bare core (yardstick)", {}, None),
        ("1 flagellum", {}, euler),
        ("1 flagellum, polymorph schedule (between kinks)", {"polymorph": {"start": 1.0}}, euler),
        ("1 flagellum, polymorph schedule (kink running)", {"polymorph": {"start": 0.0}}, euler),
        ("1 flagellum + 100 tracers", {"tracers": {"count": 100}}, euler),
        ("4 flagella, ring (contact search on)", {"scene": {"layout": "ring"}}, euler),
    ]
    rows = []
    yardstick = None
    for name, extra, stepper in cases:
        model = Model(build_scene_from(to_config({**base, **extra})))
        stepper = stepper or bare_stepper(model)
        state = model.initial_state()
        steps = max(5, int(2e6 / model.scene.n_nodes**2))

        def steps_of(model=model, state=state, stepper=stepper, steps=steps):
            st = state
            for i in range(steps):
                st = stepper(model, st, 1e-3 + i * dt, dt)

        per_step = median_time(steps_of, repeats, min_time=0.1) / steps
        yardstick = yardstick or per_step
        rows.append(
            {
                "scene": name,
                "nodes": model.scene.n_nodes,
                "us_per_step": per_step * 1e6,
                "vs_bare": per_step / yardstick,
            }
        )
    return rows
