"""Segments turned with their triads (``solver.implicit.turn_segments``): a rigid turn is
exact, and a spinning rod keeps its strains at steps where adding the increments stretches
it."""

import numpy as np
import pytest

from flagsim.config.build import build_scene_from, to_config
from flagsim.dynamics.implicit import implicit_stepper
from flagsim.dynamics.rhs import Model
from flagsim.kernels.rod import rotate_frames, strains, turn_segments
from flagsim.model.motor import rotation_matrix

from .test_steppers import run_to

SHORT = {"flagellum": {"filament": {"length": 2.94}}, "discretization": {"ds": 0.1}}


def _model(cfg=SHORT) -> Model:
    return Model(build_scene_from(to_config(cfg)))


def _strains(model, X, D):
    sc = model.scene
    om, si = np.zeros((sc.seg.size, 3)), np.zeros((sc.seg.size, 3))
    strains(X, D, sc.seg, sc.ds, om, si)
    return om, si


def test_a_rigid_turn_is_exact_where_adding_the_increments_stretches_the_rod():
    """The reference flagellum turned rigidly about its first node by 0.1 rad through the
    turn's linear increments (theta x r, theta): turned segments put every node where the
    rotation puts it and keep every strain; added node by node they stretch the segments
    across the axis by ~theta^2 / 2."""
    model = _model()
    sc = model.scene
    X, D = sc.X0.copy(), sc.D0.copy()
    axis, angle = np.array([0.3, -0.2, 0.93]), 0.1
    axis /= np.linalg.norm(axis)
    exact = X[0] + (X - X[0]) @ rotation_matrix(axis, angle).T
    dq = np.zeros((sc.n_nodes, 6))
    dq[:, :3] = np.cross(angle * axis, X - X[0])
    dq[:, 3:] = angle * axis
    turned = np.empty_like(X)
    turn_segments(X, dq, sc.offsets, turned)
    np.testing.assert_allclose(turned, exact, atol=1e-12)
    Dt = np.empty_like(D)
    rotate_frames(D, dq[:, 3:], 1.0, Dt)
    before, after = _strains(model, X, D), _strains(model, turned, Dt)
    for a, b in zip(before, after, strict=True):
        np.testing.assert_allclose(b, a, atol=1e-12)
    added = _strains(model, X + dq[:, :3], Dt)[1]
    assert np.abs(added - before[1]).max() > 0.25 * angle**2 / 2


def test_the_turn_is_first_order_in_the_increments():
    """Small increments: turned and added positions agree to second order."""
    model = _model()
    sc = model.scene
    rng = np.random.default_rng(2)
    dq = rng.normal(size=(sc.n_nodes, 6))
    gaps = []
    for s in (1e-3, 5e-4):
        turned = np.empty_like(sc.X0)
        turn_segments(sc.X0, s * dq, sc.offsets, turned)
        gaps.append(np.abs(turned - (sc.X0 + s * dq[:, :3])).max())
    assert gaps[0] / gaps[1] == pytest.approx(4.0, rel=0.1)


def test_a_spinning_rod_keeps_its_strains_at_a_step_where_added_increments_stretch_it():
    """A rod spinning up at 100 Hz for 10 ms at 2e-4 s a step (57x forward Euler's limit,
    the motor turning 0.13 rad a step), against 5e-6 s: with its segments turned the tip
    is within 0.01 um and shear + stretch hold the reference's share of the elastic energy;
    with the increments added, the rod is stretched (more than twice the share) and its tip
    0.02 um off."""
    model = _model()
    t_end = 0.01

    def share(state):
        e = model.energy(state, t_end).sum(axis=0)
        return e[2:].sum() / e.sum()

    reference = run_to(implicit_stepper(), model, t_end, 5e-6)
    turned = run_to(implicit_stepper(turn_segments=True), model, t_end, 2e-4)
    added = run_to(implicit_stepper(), model, t_end, 2e-4)
    tip = -1
    assert np.abs(turned.X[tip] - reference.X[tip]).max() < 0.01
    assert share(turned) == pytest.approx(share(reference), rel=0.2)
    assert np.abs(added.X[tip] - reference.X[tip]).max() > 0.02
    assert share(added) > 2 * share(reference)


def test_the_config_key_turns_the_segments_of_a_run():
    import flagsim

    cfg = {
        **SHORT,
        "t_end": 4e-3,
        "solver": {"dt": 2e-4, "implicit": {"turn_segments": True}},
        "output": {"every": 2e-3, "progress": False},
    }
    turned = flagsim.simulate(cfg)
    plain = flagsim.simulate({**cfg, "solver": {"dt": 2e-4}})
    assert np.isfinite(turned.X.values).all()
    assert np.abs(turned.X.values[-1] - plain.X.values[-1]).max() > 1e-4
