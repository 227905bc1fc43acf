"""Discrete Kirchhoff rod: conservation, rotations, relaxation to the intrinsic helix."""

import math

import numpy as np
import pytest

from flagsim.dynamics.rhs import Model
from flagsim.dynamics.steppers import euler
from flagsim.kernels.rod import rotate_frames
from flagsim.model.polymorph import TABLE_I, helix_from_strain

from .conftest import straight
from .helix import fit_helix


def random_frames(rng, n):
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], -1),
            np.stack([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)], -1),
            np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )


def test_free_rod_loads_have_no_net_force_or_torque(short_rod):
    """Internal forces and moments cannot push or turn the fluid as a whole (Newton III)."""
    scene = short_rod(motor=None)
    rng = np.random.default_rng(3)
    X = scene.X0 + 0.02 * rng.normal(size=scene.X0.shape)
    D = np.empty_like(scene.D0)
    rotate_frames(scene.D0, rng.normal(size=scene.X0.shape), 0.05, D)  # turn each by ~0.05 rad
    g, m = Model(scene).loads(X, D, 0.0)
    assert np.abs(g).max() > 1e-4  # really loaded
    np.testing.assert_allclose(g.sum(0), 0.0, atol=1e-12 * np.abs(g).max())
    total_torque = m.sum(0) + np.cross(X, g).sum(0)
    np.testing.assert_allclose(total_torque, 0.0, atol=1e-12 * np.abs(m).max())


def test_rotations_keep_triads_orthonormal():
    rng = np.random.default_rng(0)
    D = random_frames(rng, 50)
    for _ in range(200):
        out = np.empty_like(D)
        rotate_frames(D, rng.normal(scale=1e4, size=(50, 3)), 1e-4, out)
        D = out
    DDt = np.einsum("kij,klj->kil", D, D)
    np.testing.assert_allclose(DDt, np.broadcast_to(np.eye(3), DDt.shape), atol=1e-12)


def test_rotation_turns_by_the_rotation_vector():
    D = np.eye(3)[None].copy()
    out = np.empty_like(D)
    rotate_frames(D, np.array([[0.0, 0.0, 2.0]]), 0.25, out)  # 0.5 rad about +z
    np.testing.assert_allclose(out[0, 0], [math.cos(0.5), math.sin(0.5), 0.0], atol=1e-15)
    rotate_frames(D, np.array([[0.0, 0.0, 1e-9]]), 1.0, out)  # the small-angle branch
    np.testing.assert_allclose(out[0, 1], [-1e-9, 1.0, 0.0], atol=1e-20)


def relax(scene, steps, dt=1e-6, every=500):
    model = Model(scene)
    state = model.initial_state()
    energy = []
    for i in range(steps + 1):
        if i % every == 0:
            energy.append(model.energy(state, i * dt).sum())
        state = euler(model, state, i * dt, dt)
    return state.X, np.array(energy)


def test_straight_open_rod_relaxes_to_its_intrinsic_helix(short_rod):
    form = TABLE_I["normal"]
    scene = straight(short_rod(motor=None, hook_bend=0.0035), (0.0, form.kappa0, form.tau0))
    X, energy = relax(scene, 30_000)
    ds = scene.ds[0]
    # Discrete equilibrium: radius exactly kappa/|Omega|^2; pitch the continuum one times
    # (|Omega| ds/2) / arcsin(|Omega| ds/2).
    k = math.hypot(form.kappa0, form.tau0)
    radius, pitch = helix_from_strain(form.kappa0, form.tau0)
    pitch *= (k * ds / 2) / math.asin(k * ds / 2)
    _, _, r_fit, p_fit = fit_helix(X)
    assert r_fit == pytest.approx(radius, rel=1e-6)
    assert p_fit == pytest.approx(pitch, rel=1e-6)
    assert p_fit < 0  # left-handed, as tau < 0 says
    # passive relaxation only loses energy (until round-off)
    live = energy > 1e-12 * energy[0]
    assert live.sum() > 5
    assert np.all(np.diff(energy[live]) < 0)
    assert energy[-1] < 1e-12 * energy[0]


def test_hook_segments_carry_the_hook_moduli(short_rod):
    scene = short_rod(hook_length=0.3, hook_bend=1e-4, hook_twist=2e-3)
    hook = scene.s[:-1] + 0.5 * scene.ds < 0.3
    assert hook.sum() == 3
    np.testing.assert_allclose(scene.a[hook], [[1e-4, 1e-4, 2e-3]] * 3)
    np.testing.assert_allclose(scene.a[~hook][:, :2], 0.0035)
