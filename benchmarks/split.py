"""Microseconds per step in each part, for 1 and 4 flagella (paper parameters), and each
part's share of the step.

Output (one frame per 1e-4 s of simulated time) is amortized over its cadence; the
contact search is what a step of an overlapping scene pays (the ring starts apart, so its
steps here skip it)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from _timing import median_time

from flagsim.config.build import build_scene_from, flux_disk, to_config
from flagsim.dynamics.rhs import Model
from flagsim.dynamics.steppers import euler
from flagsim.kernels.contact import add_repulsion, close_pairs
from flagsim.kernels.rod import loads
from flagsim.kernels.stokes import rs_uw_soa
from flagsim.simulation.diagnostics import FrameSpec


def add_arguments(p) -> None:
    p.add_argument("--ds", type=float, default=0.03)
    p.add_argument("--repeats", type=int, default=5)


def run(ds: float = 0.03, repeats: int = 5):
    base = {"discretization": {"ds": ds}, "solver": {"integrator": "euler", "dt": 1e-7}}
    return [
        _row("1 flagellum", base, repeats),
        _row("4 flagella, ring", {**base, "scene": {"layout": "ring"}}, repeats),
    ]


def _row(name: str, cfg: dict, repeats: int) -> dict:
    config = to_config(cfg)
    sc = build_scene_from(config)
    model = Model(sc)
    dt = config.solver.dt
    state = model.initial_state()
    for i in range(200):  # let the motors turn the rods a little
        state = euler(model, state, i * dt, dt)
    X, D, g, m = state.X, state.D, model.g, model.m
    x = np.ascontiguousarray(X.T)
    out = np.empty((6, sc.n_nodes))

    def rod():
        loads(X, D, sc.seg, sc.ds, sc.a, sc.b, model.omega0, g, m, model.omega, model.sigma)

    def kernel():
        gt, mt = np.ascontiguousarray(g.T), np.ascontiguousarray(m.T)
        rs_uw_soa(x, x, gt, mt, sc.eps, sc.fluid.viscosity, out)

    def contact():
        pairs = close_pairs(X, sc.owner, sc.contact.distance)
        add_repulsion(X, pairs, sc.ds_node, sc.contact.distance, sc.contact.stiffness, g.copy())

    spec = FrameSpec(sc, flux_disk(config, sc))
    sim = SimpleNamespace(model=model, state=state, t=0.0)
    every = max(1, round(config.output.every / dt))
    step = median_time(lambda: euler(model, state, 0.0, dt), repeats, 0.1)
    row = {
        "scene": name,
        "nodes": sc.n_nodes,
        "step_us": step * 1e6,
        "kernel_us": median_time(kernel, repeats, 0.1) * 1e6,
        "rod_mechanics_us": median_time(rod, repeats, 0.1) * 1e6,
        "contact_us": median_time(contact, repeats, 0.1) * 1e6 if sc.n_flagella > 1 else 0.0,
        "output_us": median_time(lambda: spec.frame(sim), repeats, 0.1) / every * 1e6,
    }
    row["wall_s_per_simulated_s"] = (step + row["output_us"] * 1e-6) / dt
    return row
