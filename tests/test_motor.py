"""A motor-driven flagellum: rest, co-rotation, twirling torque, direction of pumping."""

import itertools
import math
from types import SimpleNamespace

import numpy as np
import pytest

import flagsim
from flagsim.dynamics.rhs import Model
from flagsim.dynamics.steppers import euler
from flagsim.hydro import Disk, rs_velocities, rs_velocity
from flagsim.model.motor import Motor
from flagsim.simulation.diagnostics import FrameSpec

from .conftest import COARSE, straight


def run(**over):
    """A 3 um flagellum at ds = 0.1 um for 30 ms (three motor turns at 100 Hz)."""
    cfg = {
        "t_end": 0.03,
        "flagellum": {"filament": {"length": 2.94}},
        "output": {"every": 5e-4},
        **COARSE,
    }
    for key, value in over.items():
        section, _, name = key.partition("__")
        cfg.setdefault(section, {})
        cfg[section] = {**cfg[section], name: value} if name else value
    return flagsim.simulate(cfg)


def test_motor_at_rest_leaves_the_reference_shape_alone():
    ds = run(motor__rate=0.0, t_end=2e-3)
    X = ds.X.values[:, 0]
    assert np.abs(X - X[0]).max() < 1e-12
    assert float(np.abs(ds.energy).max()) < 1e-25


@pytest.fixture(scope="module")
def spinning():
    return {rate: run(motor__rate=rate) for rate in (100.0, -100.0)}


def turn_about_z(A, B):
    """Angle (rad) about +z of the rotation that best maps point set A onto B (Kabsch)."""
    U, _, Vt = np.linalg.svd(A.T @ B)
    R = (U @ np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))]) @ Vt).T
    return math.atan2(R[1, 0] - R[0, 1], R[0, 0] + R[1, 1])


@pytest.mark.parametrize("rate", [100.0, -100.0])
def test_flagellum_co_rotates_with_its_motor(spinning, rate):
    ds = spinning[rate]
    t = ds.time.values
    X = ds.X.values[t >= 0.015, 0]  # after spin-up
    turned = sum(turn_about_z(a, b) for a, b in itertools.pairwise(X))
    measured = turned / (t[-1] - 0.015) / (2 * math.pi)
    assert measured == pytest.approx(rate, rel=0.03)


def test_normal_flagellum_pumps_away_from_the_motor_when_ccw(spinning):
    """Sec. III A: (LH, CCW) pumps upward (positive flux, away from the motor); CW reverses it."""
    later = spinning[100.0].time >= 0.015
    ccw = float(spinning[100.0].flux[later].mean())
    cw = float(spinning[-100.0].flux[later].mean())
    assert ccw > 0 > cw
    assert abs(ccw) == pytest.approx(abs(cw), rel=0.3)  # mirror images up to the hook's shape


def test_right_handed_flagellum_turned_cw_also_pumps_away():
    ds = run(motor__rate=-100.0, flagellum={"filament": {"length": 2.94, "form": "curly1"}})
    assert float(ds.flux[ds.time >= 0.015].mean()) > 0


def test_twirling_straight_rod_feels_the_line_rotational_drag(short_rod):
    """Steady twirling: torque per length on the fluid = zeta_r omega, zeta_r = 2 pi mu eps^2,
    and the recorded motor torque is the drag of the whole rod, zeta_r omega L."""
    scene = straight(short_rod(motor=Motor(rate=100.0, tether_reaction_on_fluid=False)))
    model = Model(scene)
    state = model.initial_state()
    dt = 1e-6
    for i in range(15_000):  # about seven twist-diffusion times zeta_r L^2 / a_3
        state = euler(model, state, i * dt, dt)
    W = model.rates(state, 15_000 * dt).W
    X = state.X
    omega = 2 * math.pi * 100.0
    np.testing.assert_allclose(W[1:, 2], omega, rtol=1e-3)  # every node turns with the motor
    np.testing.assert_allclose(X[:, :2], 0.0, atol=1e-12)  # and stays on the axis
    zeta_r = 2 * math.pi * scene.fluid.viscosity * scene.eps**2
    s = scene.s
    middle = (s > 0.4 * s[-1]) & (s < 0.6 * s[-1])
    density = model.m[middle, 2] / scene.ds_node[middle]
    assert np.mean(density) == pytest.approx(zeta_r * omega, rel=0.03)
    sim = SimpleNamespace(model=model, state=state, t=15_000 * dt)
    torque = FrameSpec(scene, Disk((0.0, 0.0, 1.0), (0.0, 0.0, 1.0), 1.0)).frame(sim)
    # the motor balances the drag of the whole rod (its node puts nothing into the fluid)...
    assert torque["motor_torque"][0] == pytest.approx(model.m[1:, 2].sum(), rel=1e-3)
    # ...which is the line drag zeta_r omega L plus the ends' extra (a regularized line's
    # ends turn less fluid with them than its middle does)
    assert 1.0 < torque["motor_torque"][0] / (zeta_r * omega * s[-1]) < 1.25


@pytest.mark.slow
def test_a_straight_filament_from_the_config_twirls_on_its_axis():
    """radius 0 and no pitch: a straight filament, no intrinsic twist; turned by the motor
    it stays on the axis and the motor delivers about the line's rotational drag."""
    ds = flagsim.simulate(
        {
            **COARSE,
            "polymorph": {"forms": {"straight": {"radius": 0.0, "handedness": -1}}},
            "flagellum": {"filament": {"form": "straight", "length": 2.94}},
            "motor": {"tether_reaction_on_fluid": False},
            "solver": {"integrator": "implicit", "dt": 2e-5},
            "t_end": 0.02,
            "output": {"every": 1e-3},
        }
    )
    X = ds.X.values[:, 0]
    np.testing.assert_allclose(X[..., :2], 0.0, atol=1e-9)
    eps, mu, length = float(ds.attrs["eps_um"]), 1e-6, float(ds.s.values[-1])
    drag = 2 * math.pi * mu * eps**2 * 2 * math.pi * 100.0 * length
    assert 1.0 < float(ds.motor_torque.values[-1, 0]) / drag < 1.25


@pytest.mark.parametrize("on_fluid", [True, False], ids=["point", "anchored"])
def test_flux_parts_split_the_loads_and_the_point_motor_is_force_free(on_fluid):
    """`Model.load_parts` (`flagsim-probe flux-disks --by-part`): motor, hook, filament and
    contact loads sum to the whole; with the point motor the tether's reaction makes the
    flagellum force-free (internal forces telescope to the free end), anchored the motor
    node puts nothing in and the filament's thrust is left unbalanced."""
    from flagsim.config.build import build_scene_from, to_config

    cfg = {**COARSE, "flagellum": {"filament": {"length": 2.94}}}
    cfg["motor"] = {"tether_reaction_on_fluid": on_fluid}
    model = Model(build_scene_from(to_config(cfg)))
    state, dt = model.initial_state(), 1e-6
    for i in range(2000):  # 2 ms: the motor has turned the hook and the filament follows
        state = euler(model, state, i * dt, dt)
    model.loads(state.X, state.D, 2000 * dt)
    parts = model.load_parts()
    assert set(parts) == {"motor", "hook", "filament", "contact"}
    np.testing.assert_allclose(sum(g for g, _ in parts.values()), model.g, rtol=0, atol=1e-18)
    np.testing.assert_allclose(sum(m for _, m in parts.values()), model.m, rtol=0, atol=1e-18)
    motor, filament = (np.abs(parts[k][0].sum(0)).max() for k in ("motor", "filament"))
    net = np.abs(model.g.sum(0)).max()
    assert filament > 0
    if on_fluid:
        assert motor > 0 and net < 1e-9 * motor
    else:
        assert motor == 0 and net > 1e-3 * filament


def test_a_cell_body_carries_the_point_motors_reaction_and_keeps_both_free():
    """motor.body_radius moves the motor node's load (the tether's reaction) to a cell body
    behind the motor with its moment: the other nodes' loads are the point motor's, the
    body's force is the motor node's, and flagellum with body put no net force or torque
    into the fluid (about any point), unlike the anchored motor."""
    from flagsim.config.build import build_scene_from, to_config

    cfg = {**COARSE, "flagellum": {"filament": {"length": 2.94}}, "tracers": {"count": 4}}
    point = Model(build_scene_from(to_config(cfg)))
    body = Model(build_scene_from(to_config({**cfg, "motor": {"body_radius": 0.5}})))
    state, dt = point.initial_state(), 1e-6
    for i in range(1000):  # 1 ms: the hook is twisted, the motor node loaded
        state = euler(point, state, i * dt, dt)
    point.loads(state.X, state.D, 1e-3)
    body.loads(state.X, state.D, 1e-3)
    (k,) = body.bodied_nodes
    rest = np.arange(state.X.shape[0]) != k
    np.testing.assert_array_equal(body.g[rest], point.g[rest])
    assert np.all(body.g[k] == 0) and np.all(body.m[k] == 0)
    np.testing.assert_allclose(body.body_g[0], point.g[k], rtol=1e-12)
    np.testing.assert_allclose(body.body_center, [0.0, 0.0, -0.5])
    force = sum(g.sum(0) for _, g, _, _ in body.sources(state.X))
    torque = sum((np.cross(x, g) + m).sum(0) for x, g, m, _ in body.sources(state.X))
    scale = np.abs(point.g[k]).max()
    assert scale > 0
    assert np.abs(force).max() < 1e-9 * scale and np.abs(torque).max() < 1e-9 * scale
    # the flow the rod and the tracers move with is that of every source, the body's too
    rates = body.rates(state, 1e-3)
    V, W, U = rates.V, rates.W, rates.U
    mu, sources = body.scene.fluid.viscosity, body.sources(state.X)
    parts = [rs_velocities(state.X, *s, mu) for s in sources]
    u, w = sum(p[0] for p in parts), sum(p[1] for p in parts)
    u_tracers = sum(rs_velocity(state.P, *s, mu) for s in sources)
    slip = 1.0 / (body.scene.fluid.drag * body.scene.ds_node)[:, None]  # alpha of Eq. (17)
    for got, want in (
        (V[rest] - body.g[rest] * slip[rest], u[rest]),
        (W[rest], w[rest]),
        (U, u_tracers),
    ):
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6 * np.abs(want).max())


def _spun_up(**motor):
    """A 3 um coarse flagellum's model and state after 3 ms of Euler (the motor torque near
    its steady value), the loads of that state in the model."""
    from flagsim.config.build import build_scene_from, to_config

    cfg = {**COARSE, "flagellum": {"filament": {"length": 2.94}}, "motor": motor}
    model = Model(build_scene_from(to_config(cfg)))
    dt = 3e-7 if motor.get("tether_reaction_on_fluid") is False else 1e-6  # its Euler limit
    state, steps = model.initial_state(), round(3e-3 / dt)
    for i in range(steps):
        state = euler(model, state, i * dt, dt)
    model.loads(state.X, state.D, steps * dt)
    return model, state


def _azimuthal(rows, part):
    return next(r["azimuthal_um_s"] for r in rows if r["part"] == part)


def test_the_point_motors_reaction_turns_a_neighbours_hook_the_other_way_as_a_rotlet():
    """The point motor puts the tether's reaction into the fluid one node from its hook
    (docs/modelling.md, "Motor"): at a neighbour's hook, 1.2 um to the side, the reaction's
    flow is the rotlet of minus the motor torque T, -T / (8 pi mu d^2) azimuthally (d >>
    eps), and it outweighs what the turning rod drives there, so a neighbour's hook sits in
    fluid turning against the filament's turn."""
    from flagsim.analysis.flow import lateral_flow, motor_torque

    model, state = _spun_up()
    d, hook = 1.2, 0.06
    rows = lateral_flow(model, state.X, d, [hook])
    torque = motor_torque(model) * 1e-6  # pN nm -> g um^2 s^-2
    rotlet = -torque / (8 * math.pi * model.scene.fluid.viscosity * (d**2 + hook**2))
    assert torque > 0
    assert _azimuthal(rows, "reaction") == pytest.approx(rotlet, rel=0.03)
    assert _azimuthal(rows, "reaction") + _azimuthal(rows, "rest") < 0


def test_a_cell_body_takes_the_counter_turn_off_the_hook_and_most_of_the_motor_torque():
    """With the reaction on a cell body of 1 um (its rotlet spread over the body's blob, a
    micrometre behind the motor) the motor needs about the anchored motor's torque, a
    third or less of the point motor's, whose reaction counter-rotates the fluid at its own
    hook; and at a neighbour's hook the reaction's counter-turn is a fifth of the point
    motor's or less (at the paper's physics: -13.6 against -237 um/s, docs/modelling.md)."""
    from flagsim.analysis.flow import lateral_flow, motor_torque

    torque, turn = {}, {}
    for name, motor in (
        ("point", {}),
        ("body", {"body_radius": 1.0}),
        ("anchored", {"tether_reaction_on_fluid": False}),
    ):
        model, state = _spun_up(**motor)
        rows = lateral_flow(model, state.X, 1.2, [0.06])
        torque[name] = motor_torque(model)
        turn[name] = _azimuthal(rows, "reaction")
    assert torque["body"] == pytest.approx(torque["anchored"], rel=0.1)
    assert torque["point"] > 3 * torque["body"]
    assert turn["point"] < 5 * turn["body"] < 0 and turn["anchored"] == 0
