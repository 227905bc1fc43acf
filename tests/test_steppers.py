"""The integrators converge at their order; Heun's second order pays in accuracy."""

import numpy as np
import pytest

from flagsim.dynamics.rhs import Model
from flagsim.dynamics.steppers import STEPPERS

from .conftest import straight


def run_to(stepper, model, t_end, dt):
    state = model.initial_state()
    n = round(t_end / dt)
    for i in range(n):
        state = stepper(model, state, i * dt, dt)
    return state


@pytest.mark.parametrize("name, order", [("euler", 1), ("heun", 2)])
def test_integrators_converge_at_their_order(short_rod, name, order):
    """A straight rod relaxing toward its intrinsic helix while the motor turns."""
    from flagsim.model.polymorph import TABLE_I

    form = TABLE_I["normal"]
    scene = straight(short_rod(), (0.0, form.kappa0, form.tau0))
    model = Model(scene)
    stepper = STEPPERS[name]
    t_end, dt = 1e-4, 4e-7
    reference = run_to(STEPPERS["heun"], model, t_end, dt / 16).X
    errors = [np.abs(run_to(stepper, model, t_end, dt / k).X - reference).max() for k in (1, 2)]
    assert errors[1] > 0
    assert errors[0] / errors[1] == pytest.approx(2**order, rel=0.25)


def _relaxing_rod(short_rod):
    from flagsim.model.polymorph import TABLE_I

    form = TABLE_I["normal"]
    return Model(straight(short_rod(), (0.0, form.kappa0, form.tau0)))


def test_adaptive_error_follows_the_tolerance_and_rejected_steps_roll_back(short_rod):
    """Started at 10x the stability limit, the controller rejects, rolls back and settles;
    the answer is as accurate as one started below the limit."""
    from flagsim.dynamics.stability import euler_limit
    from flagsim.dynamics.steppers import Adaptive

    model = _relaxing_rod(short_rod)
    limit = euler_limit(model.scene)[0]
    t_end = 1e-4
    reference = run_to(STEPPERS["heun"], model, t_end, 2.5e-8).X
    errors = {}
    for tol in (1e-4, 1e-5):
        for first in (limit, 10 * limit):
            adaptive = Adaptive(tol, first, model.scene.eps)
            X = run_to(adaptive, model, t_end, 2e-5).X
            errors[tol, first] = np.abs(X - reference).max()
            assert errors[tol, first] < tol  # global error within the per-substep bound
            if first > limit:
                assert adaptive.rejected >= 1
            assert adaptive.h < 1.5 * limit  # it found the stability edge itself
    assert errors[1e-5, limit] < errors[1e-4, limit] / 3
    assert errors[1e-4, 10 * limit] == pytest.approx(errors[1e-4, limit], rel=0.05)


def test_adaptive_step_collapse_stops_with_a_clear_error(short_rod):
    from flagsim.dynamics.steppers import Adaptive, BlowupError

    model = _relaxing_rod(short_rod)
    adaptive = Adaptive(1e-16, 4e-6, model.scene.eps)
    with pytest.raises(BlowupError, match="adaptive step fell below"):
        run_to(adaptive, model, 1e-4, 2e-5)


def test_adaptive_runs_past_the_fixed_step_limit_and_resumes_exactly(tmp_path):
    """solver.dt is the adaptive stepper's longest substep, so 10x the Euler limit is not
    refused; continuing a finished run to a later t_end repeats the direct run bit for bit
    (the checkpoint keeps the controller's substep)."""
    import flagsim

    cfg = {
        "discretization": {"ds": 0.1},
        "flagellum": {"filament": {"length": 2.94}},
        "solver": {"dt": 4e-5, "integrator": "adaptive", "tolerance": 1e-4},
        "output": {"every": 4e-4, "progress": False},
    }
    direct = flagsim.simulate({**cfg, "t_end": 2.4e-3}, tmp_path / "direct.h5")
    flagsim.simulate({**cfg, "t_end": 1.2e-3}, tmp_path / "split.h5")
    resumed = flagsim.simulate({**cfg, "t_end": 2.4e-3, "resume": True}, tmp_path / "split.h5")
    assert np.isfinite(direct.X.values).all()
    assert direct.attrs["substeps_accepted"] > 2.4e-3 / 4e-5  # it took substeps
    np.testing.assert_array_equal(resumed.X.values, direct.X.values)
