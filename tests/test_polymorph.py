"""Polymorphic transformations: kinks at v_k, the Table I forms, handedness and pumping."""

import numpy as np
import pytest

import flagsim
from flagsim.model.polymorph import TABLE_I, PolymorphSchedule, paper_cycle

from .conftest import COARSE
from .helix import fit_helix

SHORT = {"flagellum": {"filament": {"length": 2.94}}, **COARSE}


def test_schedule_state_follows_the_kink_fronts():
    sched = PolymorphSchedule(paper_cycle(0.05), kink_speed=90.0)
    s = np.array([0.0, 4.5, 9.0])
    np.testing.assert_array_equal(sched.state(s, 0.04), [0, 0, 0])
    np.testing.assert_array_equal(sched.state(s, 0.1), [1, 0, 0])  # front at 4.5 um
    np.testing.assert_array_equal(sched.state(s, 0.101), [1, 1, 0])
    np.testing.assert_array_equal(sched.state(s, 0.2), [2, 1, 1])
    np.testing.assert_array_equal(sched.state(s, 0.36), [3, 3, 3])


@pytest.fixture(scope="module")
def cycle_at_rest():
    """A 3 um filament through the whole cycle, motor at rest so each form relaxes."""
    cfg = {
        **SHORT,
        "t_end": 0.12,
        "motor": {"rate": 0.0},
        "polymorph": {"start": 0.0, "interval": 0.04, "kink_speed": 90.0},
        "output": {"every": 1e-3},
    }
    return flagsim.simulate(cfg)


@pytest.mark.parametrize("name, t", [("semicoiled", 0.039), ("curly1", 0.079), ("normal", 0.119)])
def test_cycle_passes_through_the_table_one_helices(cycle_at_rest, name, t):
    ds = cycle_at_rest
    X = ds.X.sel(time=t, method="nearest").values[0]
    _, _, radius, pitch = fit_helix(X[ds.s.values > 1.0])  # past the radius ramp
    form = TABLE_I[name]
    assert radius == pytest.approx(form.radius, rel=0.1)
    assert pitch == pytest.approx(form.handedness * form.pitch, rel=0.1)


def test_kink_runs_at_kink_speed_and_flips_the_torsion(cycle_at_rest):
    """Fig. 5f: behind the first kink the torsion is positive (right-handed semicoiled)."""
    ds = cycle_at_rest
    s = ds.s_segment.values
    fronts, times = [], []
    for t in ds.time.values[(ds.time.values > 0.008) & (ds.time.values < 0.028)]:
        torsion = ds.torsion.sel(time=t).values[0]
        state = ds.polymorph.sel(time=t).values[0]
        front = 90.0 * t
        behind = (s < front - 0.3) & (s > 0.5)
        ahead = (s > front + 0.3) & (s > 0.5)
        assert np.all(state[s < front - 0.1] == 1) and np.all(state[s > front + 0.1] == 0)
        assert np.all(torsion[behind] > 0) and np.all(torsion[ahead] < 0)
        # the front, measured where the filament's torsion changes sign
        flip = np.flatnonzero((s > 0.5) & (torsion > 0))
        fronts.append(s[flip.max()])
        times.append(t)
    speed = np.polyfit(times, fronts, 1)[0]
    assert speed == pytest.approx(90.0, rel=0.1)


@pytest.mark.parametrize(
    "form, rate, away",
    [
        ("normal", 100.0, True),
        ("normal", -100.0, False),
        ("semicoiled", -100.0, True),
        ("semicoiled", 100.0, False),
    ],
)
def test_only_handedness_and_rotation_sense_together_set_the_pumping(form, rate, away):
    cfg = {**SHORT, "t_end": 0.02, "output": {"every": 5e-4}, "motor": {"rate": rate}}
    cfg["flagellum"] = {"filament": {"length": 2.94, "form": form}}
    ds = flagsim.simulate(cfg)
    flux = float(ds.flux[ds.time >= 0.01].mean())
    assert (flux > 0) == away


def test_motor_follows_the_polymorph_schedule():
    cfg = {
        **SHORT,
        "t_end": 0.004,
        "output": {"every": 1e-3},
        "polymorph": {"start": 0.001, "interval": 0.001},
    }
    ds = flagsim.simulate(cfg)
    np.testing.assert_allclose(ds.motor_rate.values[:, 0], [100, -100, -100, 100, 100])
