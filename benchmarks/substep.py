"""Where a substep of the implicit stepper goes, for four flagella apart and in contact.

Fig. 8's ring at the paper's physics (float32 sums, as ``resolution=paper``): spun up from
rest, and from its two stored bundles (t = 0.1566 s and 0.316 s, tests/data/).  Each
substep's wall time is split into the right-hand side (``Model.rates``: elastic loads,
contact, the Stokes sums), the operator's factorizations (``ClusterOperator.factor``,
amortized over the substeps they serve) and its solves (``ClusterOperator.solve``: the
cluster substitutions and the contacts' low-rank terms), and the rest (the step control's
checks, moving the state).  A factorization a solve starts counts as a factorization.
``--variants`` (as speedup's: "turn_segments=true,dt=4e-5") add rows."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from flagsim.config.build import build_scene_from, to_config
from flagsim.dynamics.implicit import implicit_stepper, with_settings
from flagsim.dynamics.rhs import Model, State

DATA = Path(__file__).resolve().parents[1] / "tests" / "data"
PARTS = ("rates", "factor", "solve")


def add_arguments(p) -> None:
    p.add_argument("--steps", type=int, default=200, help="steps of each case")
    p.add_argument("--variants", nargs="*", default=[], help="e.g. turn_segments=true,dt=4e-5")


def _timed(spent: dict, stack: list, name: str, f):
    """``f`` timed into ``spent[name]``, exclusive of the timed calls it makes."""

    def call(*args, **kw):
        stack.append(0.0)
        t0 = time.perf_counter()
        try:
            return f(*args, **kw)
        finally:
            elapsed = time.perf_counter() - t0
            inner = stack.pop()
            spent[name] += elapsed - inner
            if stack:
                stack[-1] += elapsed

    return call


def _starts(scene) -> list[tuple[str, float, State]]:
    model = Model(scene)
    state = model.initial_state()
    spin = implicit_stepper()
    for i in range(100):
        state = spin(model, state, i * 1e-5, 1e-5)
    out = [("4 flagella apart, t = 1 ms", 1e-3, state)]
    for name in ("fig8_bundle", "fig8_tight_bundle"):
        data = np.load(DATA / f"{name}.npz")
        t = float(data["t"])
        out.append(
            (
                f"4 flagella in contact, t = {t:.4g} s",
                t,
                State(data["X"], data["D"], np.zeros((0, 3))),
            )
        )
    return out


def run(steps: int = 200, variants=()):
    scene = build_scene_from(to_config({"scene": {"layout": "ring"}}))
    settings = [("default", {}, 5e-6)]
    for v in variants:
        kw = dict(pair.split("=") for pair in v.split(","))
        settings.append((v, kw, float(kw.pop("dt", 5e-6))))
    rows = []
    for name, t0, start in _starts(scene):
        for label, kw, dt in settings:
            model = Model(scene, "float32")
            stepper = with_settings(implicit_stepper(), kw)
            spent, stack = dict.fromkeys(PARTS, 0.0), []
            model.rates = _timed(spent, stack, "rates", model.rates)
            op = stepper.operator
            op.factor = _timed(spent, stack, "factor", op.factor)
            op.solve = _timed(spent, stack, "solve", op.solve)
            state, begin = start, time.perf_counter()
            for i in range(steps):
                state = stepper(model, state, t0 + i * dt, dt)
            wall = time.perf_counter() - begin
            substeps = stepper.accepted + stepper.rejected
            row = {
                "scene": name,
                "stepper": label,
                "dt_s": dt,
                "substeps": substeps,
                "rejected": stepper.rejected,
                "factorizations": stepper.factorizations,
                "us_per_substep": wall / substeps * 1e6,
            }
            for part in PARTS:
                row[f"{part}_share"] = spent[part] / wall
            row["rest_share"] = 1.0 - sum(spent.values()) / wall
            row["wall_s_per_sim_s"] = wall / (steps * dt)
            rows.append(row)
    return rows
