"""Shared helpers: small scenes that run in seconds."""

from __future__ import annotations

import dataclasses
import importlib
import os
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from flagsim.model.flagellum import Flagellum
from flagsim.model.scene import Scene, build_scene

# The CUDA kernels run under numba's GPU simulator here (numba.cuda reads the flag when it is
# first imported, which flagsim does only for solver.backend=cuda or auto).
# NUMBA_ENABLE_CUDASIM=0 pytest tests/test_cuda.py tests them on a real GPU instead.
numba.config.ENABLE_CUDASIM = int(os.environ.get("NUMBA_ENABLE_CUDASIM", "1"))

COARSE = {"discretization": {"ds": 0.1}, "solver": {"integrator": "euler", "dt": 1e-6}}

# tests/test_implicit.py's slow physics checks (paper spacing, tight bundles, ARPACK step
# maps, long runs against Euler), by name: the other modules mark theirs where they are
SLOW_IMPLICIT = {
    "test_a_hook_the_point_motor_shears_is_followed_as_eulers_step_follows_it",
    "test_a_tight_bundle_needs_blocks_of_32_nodes",
    "test_through_a_tight_bundle_the_default_stepper_converges_as_the_step_shrinks",
    "test_a_step_map_past_minus_one_is_caught_and_the_substep_shortened",
    "test_two_flagella_through_contact_track_euler_and_record_the_contact_force",
    "test_flagella_crossing_near_the_central_one_need_clusters_of_128_nodes",
    "test_clusters_grow_before_the_substep_shortens",
    "test_a_failing_step_is_retried_smaller_and_then_stops_clearly",
    "test_step_convergence_sets_the_implicit_steppers_own_limits",
    "test_bounded_and_accurate_at_thirty_times_the_step_where_euler_blows_up",
    "test_a_checkpoint_keeps_the_shortened_substep_so_a_resume_repeats_the_run",
    "test_a_contact_pair_across_two_clusters_moves_with_its_true_mobility",
    "test_step_convergence_shows_the_first_order_of_a_runs_stepper",
    "test_four_flagella_in_a_bundle_at_the_papers_physics_step_through_contact",
    "test_the_step_map_tells_a_stable_block_from_an_unstable_one",
    "test_the_implicit_step_converges_at_first_order",
}


@pytest.hookimpl(tryfirst=True)  # before -m selects by the markers
def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.name == "test_implicit.py" and item.originalname in SLOW_IMPLICIT:
            item.add_marker(pytest.mark.slow)


def straight(scene: Scene, omega0=(0.0, 0.0, 0.0)) -> Scene:
    """``scene``'s single rod made straight along +z from the origin, with uniform omega0."""
    n = scene.n_nodes
    X0 = np.zeros((n, 3))
    X0[:, 2] = scene.s
    om = np.empty_like(scene.omega0)
    om[:] = omega0
    return dataclasses.replace(scene, X0=X0, D0=np.tile(np.eye(3), (n, 1, 1)), omega0=om)


@pytest.fixture
def short_rod():
    """Builder of a 3 um rod at ds = 0.1 um, eps = 0.35 um."""

    def make(**kw) -> Scene:
        kw.setdefault("filament_length", 2.94)
        return build_scene([Flagellum(**kw)], ds=0.1, eps=0.35)

    return make


BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def benchmark(name: str):
    """The module benchmarks/NAME.py, as `python benchmarks/run.py NAME` imports it."""
    if str(BENCHMARKS) not in sys.path:
        sys.path.insert(0, str(BENCHMARKS))
    return importlib.import_module(name)


DATA = Path(__file__).resolve().parent / "data"


@dataclasses.dataclass(frozen=True)
class Stored:
    """A run's state kept in tests/data/NAME.npz (X, D, t, the command-line overrides of
    the run and, where kept, its stepper's memory as a checkpoint holds it), read back as
    that run's scene (flagsim.analysis.probes.run_state): its config, a model of it."""

    data: dict
    config: object
    model: object
    memory: dict

    @property
    def t(self) -> float:
        return float(self.data["t"])

    def state(self):
        from flagsim.dynamics.rhs import State

        return State(self.data["X"].copy(), self.data["D"].copy(), np.zeros((0, 3)))


def stored(name: str, *overrides: str) -> Stored:
    """tests/data/NAME.npz as its run's scene, with more config ``overrides``."""
    from flagsim.analysis.probes import run_state

    path = DATA / f"{name}.npz"
    rs = run_state(path, None, None, list(overrides))
    with np.load(path) as z:
        data = {k: z[k] for k in z.files}
    return Stored(data, rs.config, rs.model, rs.memory)


PAPER_SPACING = {"discretization": {"ds": 0.03, "eps_over_ds": 3.5}}  # Table II's


def saved_state(name: str, layout: str = "ring", precision: str = "float32"):
    """tests/data/NAME.npz, a state of four flagella at the paper's spacing in ``layout``
    (Fig. 8's ring, or Fig. 12's central one): (a model of that scene with sums in
    ``precision``, the state, its time in s)."""
    from flagsim.config.build import build_scene_from, to_config
    from flagsim.dynamics.rhs import Model, State

    data = np.load(DATA / f"{name}.npz")
    scene = {"layout": layout, "n": 4} if layout == "ring" else {"layout": layout}
    model = Model(build_scene_from(to_config({"scene": scene, **PAPER_SPACING})), precision)
    return model, State(data["X"].copy(), data["D"].copy(), np.zeros((0, 3))), float(data["t"])


def replay(model, stepper, state, t: float, dt: float, steps: int, each=None):
    """(state, t) after ``steps`` steps of ``stepper`` from ``state`` at time ``t`` (s),
    ``each(state, t)`` called after every step (the model then holds that step's loads and
    strains); a true return from it ends the replay there.  ``state`` itself is left as it is."""
    state = dataclasses.replace(state, X=state.X.copy(), D=state.D.copy(), P=state.P.copy())
    for _ in range(steps):
        state = stepper(model, state, t, dt)
        t += dt
        if each is not None and each(state, t):
            break
    return state, t
