"""The solver knows its time-step limit, refuses to pass it, and stops clearly if it blows up."""

import re

import numpy as np
import pytest
import xarray as xr

import flagsim
from flagsim.config.build import ConfigError, build_scene_from, to_config
from flagsim.dynamics.stability import euler_limit
from flagsim.model.motor import Motor
from flagsim.simulation.guard import BlowupError

SHORT = {"discretization": {"ds": 0.1}, "flagellum": {"filament": {"length": 2.94}}}


def limit_of(cfg):
    return euler_limit(build_scene_from(to_config(cfg)))[0]


def test_ten_times_the_limit_is_refused_naming_the_limit():
    limit = limit_of(SHORT)
    with pytest.raises(ConfigError, match=f"stability limit {limit:.3g} s") as e:
        flagsim.simulate({**SHORT, "solver": {"integrator": "euler", "dt": 10 * limit}})
    assert "solver.dt <=" in str(e.value) and "allow_unstable" in str(e.value)


def test_limit_follows_the_physics():
    base = limit_of(SHORT)
    # stretch-limited here: dt_max ~ eps^2 / b
    assert limit_of({**SHORT, "discretization": {"ds": 0.1, "eps": 0.7}}) == pytest.approx(4 * base)
    stiff = {**SHORT, "flagellum": {"filament": {"length": 2.94, "stretch": 8.0}}}
    assert limit_of(stiff) == pytest.approx(base / 10)
    # the paper's resolution: its 1.25e-7 s step sits just below the limit
    paper = limit_of({"discretization": {"ds": 0.03}})
    assert 1.25e-7 < paper < 2e-7


def test_below_the_limit_runs_past_it_blows_up_and_stops_clearly(tmp_path):
    limit = limit_of(SHORT)
    ok = flagsim.simulate(
        {
            **SHORT,
            "t_end": 2000 * 0.8 * limit,
            "solver": {"integrator": "euler", "dt": 0.8 * limit},
            "output": {"every": 500 * limit},
        }
    )
    assert ok.attrs["complete"] == 1
    out = tmp_path / "r.h5"
    cfg = {
        **SHORT,
        "t_end": 4000 * 2 * limit,
        "output": {"every": 200 * limit},
        "solver": {"integrator": "euler", "dt": 2 * limit, "allow_unstable": True},
    }
    with pytest.warns(UserWarning, match="stability limit"), pytest.raises(BlowupError) as e:
        flagsim.simulate(cfg, output=out)
    message = str(e.value)  # by its strain or, soon after the start, its energy's shares
    assert re.search(r"(blew up|went unstable) at t = .* reduce solver\.dt", message)
    with xr.open_dataset(out, engine="h5netcdf") as ds:  # the frames up to there are kept
        assert ds.sizes["time"] >= 1 and ds.attrs["complete"] == 0
        assert ds.attrs["stop_reason"] == "blew up"


def test_guard_tells_a_folded_hook_from_a_blow_up_and_names_a_contact(short_rod):
    """The guard's verdicts on hand-set strains and positions of a real model."""
    from flagsim.dynamics.rhs import Model
    from flagsim.dynamics.steppers import euler
    from flagsim.simulation.guard import BlowupGuard
    from flagsim.simulation.loop import Simulation

    model = Model(short_rod(motor=Motor(tether_reaction_on_fluid=False)))  # no motor model
    sim = Simulation(model, euler, 1e-6, 10, model.initial_state())
    guard = BlowupGuard(1, max_strain=1.0)
    model.sigma[:] = 0.0
    model.sigma[0, 0] = 1.5  # the hook's segment only
    with pytest.raises(BlowupError, match="rod itself folds"):
        guard(sim)
    assert sim.stop_reason == "hook folded"
    model.sigma[:, 0] = 1.5  # the whole rod: an unstable step
    with pytest.raises(BlowupError):
        guard(sim)
    assert sim.stop_reason == "blew up"
    model.sigma[:] = 0.0
    guard(sim)  # the rod at rest passes
    D = sim.state.D[1].copy()  # the hook's first free node turned 170 deg about its D^3
    c, s_ = np.cos(np.radians(170)), np.sin(np.radians(170))
    sim.state.D[1] = np.stack([c * D[0] + s_ * D[1], -s_ * D[0] + c * D[1], D[2]])
    with pytest.raises(BlowupError, match=r"triads of one segment 1[5-8]\d deg apart"):
        guard(sim)
    assert sim.stop_reason == "hook folded"
    sim.state.D[1] = D
    sim.state.X[5] = np.nan
    model.last_contact_t = sim.t
    with pytest.raises(BlowupError, match=r"in contact .* solver\.integrator=adaptive"):
        guard(sim)


@pytest.mark.parametrize(
    "motor, named",
    [
        (Motor(), True),  # the point motor, its blob (0.35 um) over the 0.06 um hook
        (Motor(tether_reaction_on_fluid=False), False),
        (Motor(body_radius=0.5), False),
    ],
)
def test_a_folded_hook_on_a_point_motor_names_the_motor_model(short_rod, motor, named):
    """A hook that gives way next to a point motor whose blob covers it is most likely the
    motor model's doing (docs/modelling.md, "A hook sheared by its own motor"): the stop
    says so and what to rerun with; with the anchored motor or a cell body it does not."""
    from flagsim.dynamics.rhs import Model
    from flagsim.dynamics.steppers import euler
    from flagsim.simulation.guard import BlowupGuard
    from flagsim.simulation.loop import Simulation

    model = Model(short_rod(motor=motor))
    sim = Simulation(model, euler, 1e-6, 10, model.initial_state())
    model.sigma[:] = 0.0
    model.sigma[0, 0] = 1.5
    with pytest.raises(BlowupError) as stop:
        BlowupGuard(1, max_strain=1.0)(sim)
    assert sim.stop_reason == "hook folded"
    said = str(stop.value)
    assert ("point motor is the likely cause" in said) == named
    assert ("motor.body_radius=0.5" in said) == named
    assert ("eps = 0.35 um, over the whole 0.06 um hook" in said) == named


def test_the_point_motors_advice_names_a_body_no_smaller_than_the_blob():
    """Under a 0.8 um blob a 0.5 um body is refused (and blew up at every step tried):
    the advice names one as wide as the blob."""
    from flagsim.model.flagellum import Flagellum
    from flagsim.model.scene import build_scene
    from flagsim.simulation.guard import _point_motor_advice

    scene = build_scene([Flagellum(filament_length=2.94)], ds=0.1, eps=0.8)
    assert "motor.body_radius=0.8)" in _point_motor_advice(scene, 0)


@pytest.mark.parametrize("factor, bounded", [(0.95, True), (1.3, False)])
def test_the_enforced_limit_holds_for_a_full_length_flagellum(factor, bounded):
    """A 9 um flagellum at the quick resolution: just below the enforced limit its strains
    stay at the 1 % of a spin-up for 3000 steps; 30 % above it (10 % past the fitted edge of
    a short rod) the unstable mode grows to strains past 0.1, the "bounded garbage" the
    safety factor is there for."""
    from flagsim.dynamics.rhs import Model
    from flagsim.dynamics.steppers import euler

    cfg = {"discretization": {"ds": 0.1, "eps_over_ds": 2.5}}
    model = Model(build_scene_from(to_config(cfg)))
    dt = factor * euler_limit(model.scene)[0]
    state, worst = model.initial_state(), 0.0
    for i in range(3000):
        state = euler(model, state, i * dt, dt)
        worst = max(worst, float(np.abs(model.sigma).max()))
    worst = worst if np.isfinite(state.X).all() else np.inf
    assert (worst < 0.1) == bounded, worst


def test_bounded_garbage_is_caught_by_the_shear_stretch_share_of_the_energy():
    """A 9 um flagellum just past the stretch/shear edge (0.94 of the un-derated fit) does not
    diverge: its strains saturate near 0.3, under the strain bound, and its flux swings by
    thousands of um^3/s.  Before the energy-share check this run completed as if fine."""
    cfg = {
        "discretization": {"ds": 0.06, "eps_over_ds": 3.5},
        "solver": {"integrator": "euler", "dt": 1.4e-6, "allow_unstable": True},
        "t_end": 0.004,
        "output": {"every": 2.5e-4},
    }
    with pytest.warns(UserWarning), pytest.raises(BlowupError, match=r"shear and stretch hold"):
        flagsim.simulate(cfg)
    stable = flagsim.simulate({**cfg, "solver": {"integrator": "euler", "dt": 1.0e-6}})
    assert stable.attrs["complete"] == 1
