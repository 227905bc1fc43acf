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
