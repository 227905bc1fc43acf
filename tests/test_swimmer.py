"""A free-swimming cell: the body and its flagella in one simulation, against known answers
(Stokes drag, zero net force and torque, rigid motions of the whole scene, the direction a
pushing flagellum swims and rolls the body)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import flagsim
from flagsim.config.build import PN, PN_NM, ConfigError, build_scene_from, to_config
from flagsim.dynamics.body import (
    BodyState,
    body_mobility,
    solve_free,
)
from flagsim.dynamics.implicit import implicit_stepper
from flagsim.dynamics.rhs import Model
from flagsim.dynamics.steppers import euler, heun
from flagsim.kernels.rigid import quaternion_matrix, rotation_quaternion
from flagsim.model.scene import Scene, moved

MU = 1.0e-6  # g/(um s), water

# a 3 um normal flagellum at the paper's blob on the quick preset's spacing, at the rear
# pole of a 1 um sphere: it spins up and swims within a few ms
SWIMMER = {
    "discretization": {"ds": 0.06, "eps": 0.105},
    "flagellum": {"filament": {"length": 3.0}},
    "body": {"shape": "sphere", "radius": 1.0},
    "scene": {"layout": "body", "n": 1},
}


# coarser (a 3 um flagellum of 31 points, its blob 0.35 um): the implicit stepper takes
# 2e-5 s steps, and a run of half a motor turn costs about a second
COARSE = {
    **SWIMMER,
    "discretization": {"ds": 0.1},
    "flagellum": {"filament": {"length": 2.94}},
}


def _scene(base: dict = SWIMMER, **overrides) -> Scene:
    cfg = {**base, **overrides}
    return build_scene_from(to_config(cfg))


def _run(model: Model, stepper, dt: float, t_end: float):
    state = model.initial_state()
    for i in range(round(t_end / dt)):
        state = stepper(model, state, i * dt, dt)
    return state


def _net_load(model: Model, state) -> tuple[np.ndarray, np.ndarray, float]:
    """Total force and torque (about the origin) the nodes and the body's surface apply to
    the fluid, and the sum of their magnitudes (the scale they cancel from)."""
    g, m = model.state_loads(state, 0.0)
    at, f = model.body_points, model.body_forces
    force = g.sum(axis=0) + f.sum(axis=0)
    torque = (m + np.cross(state.X, g)).sum(axis=0) + np.cross(at, f).sum(axis=0)
    scale = np.abs(g).sum() + np.abs(f).sum()
    return force, torque, float(scale)


@pytest.mark.parametrize("shape", ["sphere"])
def test_a_sphere_under_a_force_sediments_and_under_a_torque_turns_at_stokes_rates(shape):
    """A body alone (no flagella) under body.force = 1 pN sediments at F / (6 pi mu a), and
    under body.torque = 1 pN nm about x turns at T / (8 pi mu a^3), within 2 % at the
    default surface spacing, in the config's units."""
    a = 1.3
    cfg = to_config(
        {"body": {"shape": shape, "radius": a, "force": [0, 0, 1], "torque": [1, 0, 0]}}
    )
    mob = body_mobility(cfg.body.model(), MU)
    pose = BodyState(np.array([0.4, -2.0, 1.0]), rotation_quaternion(np.array([0.3, 0.2, -0.5])))
    U, W, forces = solve_free(mob, pose, None, PN * np.array(cfg.body.force), np.zeros(3))
    stokes = PN / (6 * math.pi * MU * a)
    # the lattice's translation-rotation coupling, zero on the exact sphere: below the drag
    # error (about 1 % at the default spacing)
    assert abs(U[2] / stokes - 1) < 0.02 and np.abs(U[:2]).max() < 5e-3 * stokes
    assert np.linalg.norm(W) < 5e-3 * stokes / a
    np.testing.assert_allclose(forces.sum(axis=0), [0, 0, PN], rtol=1e-10, atol=1e-18)
    U, W, _ = solve_free(mob, pose, None, np.zeros(3), PN_NM * np.array(cfg.body.torque))
    rate = PN_NM / (8 * math.pi * MU * a**3)
    assert abs(W[0] / rate - 1) < 0.02 and np.abs(W[1:]).max() < 5e-3 * rate
    assert np.linalg.norm(U) < 5e-3 * rate * a


def test_a_swimmer_gives_the_fluid_no_net_force_or_torque_at_every_step():
    """Body and flagellum are free of total force and torque: what the nodes and the
    body's surface apply to the fluid sums to nothing, to round-off of the solves, under
    forward Euler and the implicit stepper alike (the motors' reactions land on the body)."""
    model = Model(_scene())
    for stepper, dt in ((euler, 1e-7), (implicit_stepper(), 1e-5)):
        state = _run(model, stepper, dt, 2e-4)
        force, torque, scale = _net_load(model, state)
        assert scale > 1e-6  # the flagellum is loaded ...
        assert np.abs(force).max() < 1e-12 * scale  # ... and the loads cancel
        assert np.abs(torque).max() < 1e-12 * scale * 5.0  # arms up to ~4 um
        assert np.linalg.norm(model.body_kinematics[3:]) > 0  # the body turns


def test_a_peritrichous_cell_gives_the_fluid_no_net_force_or_torque():
    """Four flagella over a spherocylinder's side, one of them reversed: the same balance,
    here under Heun's method (the body's pose stepped by the mean of its two rates)."""
    body = {"shape": "spherocylinder", "length": 2.5, "width": 0.9}
    slots = [{"rate": -100.0}]
    model = Model(_scene(COARSE, body=body, scene={"layout": "body", "n": 4, "flagella": slots}))
    state = _run(model, heun, 1e-6, 3e-5)
    force, torque, scale = _net_load(model, state)
    assert model.scene.n_flagella == 4 and np.abs(state.body.center).max() > 0 and scale > 1e-6
    assert np.abs(force).max() < 1e-12 * scale and np.abs(torque).max() < 5e-12 * scale


def test_an_external_force_is_what_the_fluid_receives():
    """With body.force the fluid receives exactly that force from body and flagellum."""
    model = Model(_scene(body={**SWIMMER["body"], "force": [0.0, 2.0, 0.0]}))
    state = _run(model, euler, 1e-7, 2e-5)
    force, _, scale = _net_load(model, state)
    np.testing.assert_allclose(force, [0.0, 2.0 * PN, 0.0], atol=1e-12 * scale)


def test_translating_and_rotating_the_whole_scene_moves_the_answer_with_it():
    """The same swimmer turned and moved (its body's surface with it) swims the same path
    turned and moved: positions, triads, the body's pose and velocity."""
    scene = _scene(COARSE)
    shift, turn = np.array([3.0, -1.0, 2.0]), np.array([0.4, -1.1, 0.7])
    q = rotation_quaternion(turn)
    R = quaternion_matrix(q)
    a, b = Model(scene), Model(moved(scene, R, q, shift))
    sa, sb = _run(a, euler, 1e-6, 2e-4), _run(b, euler, 1e-6, 2e-4)
    np.testing.assert_allclose(sb.X, shift + sa.X @ R.T, atol=1e-9)
    np.testing.assert_allclose(sb.D, sa.D @ R.T, atol=1e-9)
    np.testing.assert_allclose(sb.body.center, shift + R @ sa.body.center, atol=1e-9)
    np.testing.assert_allclose(sb.body.rotation, R @ sa.body.rotation, atol=1e-9)
    ka, kb = a.body_kinematics, b.body_kinematics
    assert np.linalg.norm(ka[:3]) > 0.1  # um/s: it is moving
    np.testing.assert_allclose(kb[:3], R @ ka[:3], atol=1e-6 * np.abs(ka[:3]).max())
    np.testing.assert_allclose(kb[3:], R @ ka[3:], atol=1e-6 * np.abs(ka[3:]).max())


def test_body_axis_starts_the_cell_turned_onto_it():
    """body.axis = a starts the default cell (body.axis = +z) turned by the smallest
    rotation taking +z onto a about the body's centre: nodes, triads, motors, mounts' frames
    and the body's pose, so that the run is the default one turned (the test above)."""
    base = {**SWIMMER, "body": {**SWIMMER["body"], "center": [1.0, -2.0, 0.5]}}
    axis = np.array([1.0, 1.0, 0.3])
    a, b = _scene(base), _scene(base, body={**base["body"], "axis": axis.tolist()})
    c = np.array([1.0, -2.0, 0.5])
    front = quaternion_matrix(np.array(b.body_quaternion)) @ [0.0, 0.0, 1.0]
    np.testing.assert_allclose(front, axis / np.linalg.norm(axis), atol=1e-12)
    R = quaternion_matrix(np.array(b.body_quaternion))
    np.testing.assert_allclose(b.X0, c + (a.X0 - c) @ R.T, atol=1e-12)
    np.testing.assert_allclose(b.D0, a.D0 @ R.T, atol=1e-12)
    np.testing.assert_allclose(b.motor_base, a.motor_base @ R.T, atol=1e-12)
    ma, mb = a.flagella[0].motor, b.flagella[0].motor
    np.testing.assert_allclose(mb.position, c + R @ (np.array(ma.position) - c), atol=1e-12)
    np.testing.assert_allclose(mb.axis, R @ np.array(ma.axis), atol=1e-12)
    assert b.body.mounts == a.body.mounts  # body frame
    with pytest.raises(ConfigError, match=r"body\.axis"):
        _scene(base, body={**base["body"], "axis": [0, 0, 0]})


def test_a_ccw_motor_with_a_normal_filament_pushes_the_body_forward_and_rolls_it_opposite():
    """A left-handed filament turned CCW (seen from the filament) pumps fluid away from the
    motor: it trails the body and pushes it ahead, away from itself; the body rolls about
    the motor axis against the filament's turn.  Turned CW it pulls the body back."""
    scene = _scene(COARSE)
    axis = np.asarray(scene.body.mounts[0].axis)  # from the body into the flagellum: -z
    speeds = {}
    for rate in (100.0, -100.0):
        model = Model(_scene(COARSE, motor={"rate": rate}))
        state = _run(model, implicit_stepper(), 2e-5, 5e-3)
        U, W = model.body_kinematics[:3], model.body_kinematics[3:]
        speeds[rate] = -U @ axis  # > 0: ahead, away from the flagellum
        assert np.sign(W @ axis) == -np.sign(rate)  # rolls against the motor's turn ...
        assert abs(W @ axis) < 2 * math.pi * abs(rate)  # ... slower than the motor turns
        assert -(state.body.center @ axis) * np.sign(rate) > 0  # it has gone that way
    assert speeds[100.0] > 0.5 and speeds[-100.0] < -0.5  # um/s


def test_a_body_held_fixed_stays_and_agrees_with_the_tethered_body():
    """Held fixed (body.free = false) the body stays where it is and its motor turns the
    flagellum as against the tethered cell body of the same radius (motor.body_radius):
    the same hook torque within 10 % and the same tip within 0.05 um after half a turn
    (measured: 5 % and 0.01 um; the held body's no-slip surface adds drag near it, which
    the tethered body's single blob does not)."""
    held = Model(_scene(COARSE, body={**SWIMMER["body"], "free": False}))
    tethered_cfg = {
        **{k: v for k, v in COARSE.items() if k not in ("body", "scene")},
        "motor": {"body_radius": 1.0},
        "scene": {"flagella": [{"position": [0.0, 0.0, -1.0], "axis": [0.0, 0.0, -1.0]}]},
    }
    tethered = Model(build_scene_from(to_config(tethered_cfg)))
    np.testing.assert_allclose(tethered.body_center, [0, 0, 0], atol=1e-12)  # the same ball
    a = _run(held, implicit_stepper(), 2e-5, 5e-3)
    b = _run(tethered, implicit_stepper(), 2e-5, 5e-3)
    np.testing.assert_array_equal(a.body.center, 0.0)
    np.testing.assert_array_equal(held.body_kinematics, 0.0)
    sc = held.scene
    torque = [m.scene.a[0, 2] * (m.omega0[0, 2] - m.omega[0, 2]) for m in (held, tethered)]
    assert torque[0] > 0 and abs(torque[0] / torque[1] - 1) < 0.1, torque
    tip = sc.offsets[1] - 1
    assert np.linalg.norm(a.X[tip] - b.X[tip]) < 0.05  # um, on a 3 um flagellum


def test_a_killed_swimmer_resumes_to_the_same_answer(tmp_path):
    """The checkpoint keeps the body's pose and its constant-torque motor's angle and rate:
    a run resumed from it repeats the whole run."""
    cfg = {
        **COARSE,
        "motor": {"rate": None, "torque": 1000.0},
        "t_end": 4e-4,
        "solver": {"integrator": "implicit", "dt": 2e-5, "refresh": 5},
        "output": {"every": 1e-4, "flush_every": 2},
    }
    whole = flagsim.simulate({**cfg, "t_end": 8e-4}, output=tmp_path / "whole.h5")
    flagsim.simulate(cfg, output=tmp_path / "half.h5")
    resumed = flagsim.simulate({**cfg, "t_end": 8e-4, "resume": True}, output=tmp_path / "half.h5")
    names = ("X", "body_center", "body_quaternion", "body_velocity", "body_angular_velocity")
    for name in (*names, "motor_rate", "motor_torque"):
        np.testing.assert_array_equal(resumed[name].values, whole[name].values, err_msg=name)
    assert whole.motor_rate.values[-1, 0] > whole.motor_rate.values[1, 0] > 0  # spinning up
    assert np.abs(whole.body_center.values[-1]).max() > 1e-5  # um: it moved
    assert whole.body_quaternion.dims == ("time", "quaternion")
    assert whole.body_velocity.attrs["units"] == "um s-1"


def test_a_constant_torque_motor_turns_at_the_rate_where_its_hook_takes_that_torque():
    """motor.torque: the motor's rate follows the load until the hook's twist moment at the
    motor is the set torque; a constant-rate motor at the rate it found takes that torque
    too.  (Tethered, no body: the torque motor does not need one.  The rate overshoots and
    rings about its final value, settling within about 12 ms here.)"""
    tethered = {k: v for k, v in COARSE.items() if k not in ("body", "scene")}
    set_pn_nm = 1000.0
    driven = Model(_scene(tethered, motor={"rate": None, "torque": set_pn_nm}))
    state = _run(driven, implicit_stepper(), 4e-5, 1.2e-2)

    def hook_pn_nm(model):
        return model.scene.a[0, 2] * (model.omega0[0, 2] - model.omega[0, 2]) / PN_NM

    rate = float(driven.motor_rates(state, 1.2e-2)[0])
    assert rate > 1.0 and abs(hook_pn_nm(driven) / set_pn_nm - 1) < 0.02, (rate, hook_pn_nm)
    steady = Model(_scene(tethered, motor={"rate": rate}))
    _run(steady, implicit_stepper(), 4e-5, 1.2e-2)
    assert abs(hook_pn_nm(steady) / set_pn_nm - 1) < 0.02


def _swimming_dataset(speed: float, roll_hz: float, motor_hz: float):
    """A result whose body swims along +z at ``speed`` (um/s), wobbling across it once a
    turn, rolls at ``roll_hz`` about its axis, its motor at ``motor_hz``, turned so that its
    axis is the lab's -x."""
    import xarray as xr

    t = np.linspace(0.0, 0.2, 201)
    q = rotation_quaternion(np.array([0.0, -0.5 * math.pi, 0.0]))  # body +z -> lab -x
    axis = quaternion_matrix(q) @ [0.0, 0.0, 1.0]
    wobble = 0.3 * np.stack([0 * t, np.sin(2 * np.pi * 25 * t), 0 * t], axis=1)
    center = np.outer(speed * t, axis) + wobble
    spin = np.tile(2 * np.pi * roll_hz * axis, (t.size, 1))
    return xr.Dataset(
        {
            "body_center": (("time", "xyz"), center),
            "body_quaternion": (("time", "quaternion"), np.tile(q, (t.size, 1))),
            "body_velocity": (("time", "xyz"), np.gradient(center, t, axis=0)),
            "body_angular_velocity": (("time", "xyz"), spin),
            "motor_rate": (("time", "flagellum"), np.full((t.size, 1), motor_hz)),
        },
        coords={"time": t},
    )


def test_the_swimming_columns_read_speed_roll_and_bundle_rate():
    """flagsim-collect's swimming columns: the net speed over the second half (the wobble
    averaged out), the roll about the body's axis, the motors' rate less the roll."""
    from flagsim.analysis.metrics import swimming

    ds = _swimming_dataset(speed=20.0, roll_hz=-8.0, motor_hz=100.0)
    row = swimming(ds, ds.time.values >= 0.1)
    assert abs(row["mean_swim_speed_um_s"] / 20.0 - 1) < 1e-3
    assert row["body_roll_rate_hz"] == pytest.approx(-8.0)
    assert row["bundle_rate_hz"] == pytest.approx(108.0)


def test_the_trajectory_figure_is_drawn(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    result = tmp_path / "swim.h5"
    _swimming_dataset(speed=20.0, roll_hz=-8.0, motor_hz=100.0).to_netcdf(result, engine="h5netcdf")
    figures = Path(__file__).resolve().parents[1] / "experiments" / "figures.py"
    png = tmp_path / "trajectory.png"
    subprocess.run(
        [sys.executable, str(figures), "trajectory", str(result), "-o", str(png)],
        check=True,
        capture_output=True,
    )
    assert png.stat().st_size > 10_000


def test_a_probe_takes_up_a_swimmers_state_with_its_body():
    """A probe's run state (flagsim.analysis.probes.run_state) of the archived swimmer holds
    the body's pose at its checkpoint: the body there swims forward at the velocity of the
    run's last frame, which a pose at t = 0 would not give (its motor nodes would sit
    micrometres from their mounts)."""
    import xarray as xr

    from flagsim.analysis.metrics import body_axis
    from flagsim.analysis.probes import run_state

    run = Path(__file__).resolve().parents[1] / "experiments" / "runs" / "swimmer_quick"
    rs = run_state(run)
    state = rs.state()
    with xr.open_dataset(run / "result.h5", engine="h5netcdf") as ds:
        last = ds.isel(time=[-1]).load()
    np.testing.assert_allclose(state.body.center, last.body_center.values[0], atol=1e-4)
    assert np.linalg.norm(state.body.center) > 0.2  # um: it has swum from the origin
    U = rs.model.rates(state, rs.t).carried[:3]
    recorded = last.body_velocity.values[0]
    assert U @ body_axis(last)[0] > 0  # forward
    assert np.linalg.norm(U - recorded) < 0.05 * np.linalg.norm(recorded)


def test_a_tumble_is_the_turn_between_the_runs_either_side():
    """flagsim.analysis.swimming: a cell that runs along +z at 20 um/s, then along a
    direction 60 degrees from it at 10 um/s, its axis with it, its motors at 100 Hz and its
    two tips together: each run's net speed, speed per motor turn and direction, and a 60
    degree tumble of its path and of its axis."""
    import xarray as xr

    from flagsim.analysis.swimming import run_window, tumble_angle

    t = np.linspace(0.0, 0.2, 201)
    turned = np.array([math.sin(math.pi / 3), 0.0, math.cos(math.pi / 3)])
    first = np.outer(20.0 * np.minimum(t, 0.1), [0.0, 0.0, 1.0])
    center = first + np.outer(10.0 * np.maximum(t - 0.1, 0.0), turned)
    # the body's axis along each run: +z, then turned 60 degrees about y
    quaternions = np.where(
        (t > 0.1)[:, None],
        rotation_quaternion(np.array([0.0, math.pi / 3, 0.0])),
        [1.0, 0.0, 0.0, 0.0],
    )
    ds = xr.Dataset(
        {
            "body_center": (("time", "xyz"), center),
            "body_quaternion": (("time", "quaternion"), quaternions),
            "body_angular_velocity": (("time", "xyz"), np.zeros((t.size, 3))),
            "motor_rate": (("time", "flagellum"), np.full((t.size, 2), 100.0)),
            "tip": (("time", "flagellum", "xyz"), np.zeros((t.size, 2, 3))),
        },
        coords={"time": t},
    )
    before, after = run_window(ds, 0.0, 0.099), run_window(ds, 0.101, 0.2)
    assert before["mean_swim_speed_um_s"] == pytest.approx(20.0)
    assert after["speed_per_turn_um"] == pytest.approx(0.1)
    assert before["complete_bundle_fraction"] == 1.0
    assert tumble_angle(before, after) == pytest.approx(60.0)
    assert tumble_angle(before, after, "axis") == pytest.approx(60.0)


def test_bundle_motion_of_a_swimmer_reads_its_body_speed_and_no_contact():
    """`flagsim-probe bundle-motion` stepped on from the archived swimmer: the body goes on
    forward at the speed its run recorded, and one flagellum has no contact load."""
    import xarray as xr

    from flagsim.analysis.metrics import body_axis
    from flagsim.analysis.probes import bundle_motion

    run = Path(__file__).resolve().parents[1] / "experiments" / "runs" / "swimmer_quick"
    rows = bundle_motion(run, None, 1e-3, 2.5e-4, 0.0)
    with xr.open_dataset(run / "result.h5", engine="h5netcdf") as ds:
        last = ds.isel(time=[-1]).load()
    recorded = float(last.body_velocity.values[0] @ body_axis(last)[0])
    assert rows["body_forward_um_s"][0] == pytest.approx(recorded, rel=0.03)
    assert rows["contact_pN"][0] == 0.0


def test_a_probe_whose_changes_blow_the_run_up_says_so_without_a_traceback():
    """`flagsim-probe bundle-motion` stepping the archived swimmer on with its motor at
    1e7 Hz: the run blows up, and the probe says where, exit status 1, no traceback."""
    import subprocess
    import sys

    run = Path(__file__).resolve().parents[1] / "experiments" / "runs" / "swimmer_quick"
    args = ["bundle-motion", str(run), "motor.rate=1e7", "--span", "1e-4", "--skip", "0"]
    done = subprocess.run(
        [sys.executable, "-m", "flagsim.cli.probe", *args], capture_output=True, text=True
    )
    assert done.returncode == 1
    assert "the run blew up" in done.stderr and "Traceback" not in done.stderr
