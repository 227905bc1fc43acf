"""The regularized Stokes kernel against its definition, calculus and known limits."""

import math

import numpy as np
import pytest

from flagsim.hydro import Disk, disk_flux, rs_velocities, rs_velocity
from flagsim.kernels import stokes

MU = 1.0e-6


def reference_sums(t, s, g, m, eps, mu):
    """Direct numpy transcription of the closed forms in the module docstring."""
    x = t[:, None, :] - s[None, :, :]
    r2 = (x * x).sum(-1)
    e2 = eps * eps
    R = np.sqrt(r2 + e2)
    gx = (g[None] * x).sum(-1)
    mx = (m[None] * x).sum(-1)
    u = ((r2 + 2 * e2) / R**3)[..., None] * g[None] + (gx / R**3)[..., None] * x
    rot = ((2 * r2 + 5 * e2) / (2 * R**5))[..., None]
    u = u + rot * np.cross(m[None], x)
    w = (
        rot * np.cross(g[None], x)
        + ((10 * e2**2 - 7 * e2 * r2 - 2 * r2**2) / (4 * R**7))[..., None] * m[None]
        + (3 * (2 * r2 + 7 * e2) / (4 * R**7) * mx)[..., None] * x
    )
    c = 1 / (8 * np.pi * mu)
    return c * u.sum(1), c * w.sum(1)


@pytest.fixture
def cloud():
    rng = np.random.default_rng(1)
    s = rng.normal(size=(57, 3))
    t = np.vstack([rng.normal(size=(40, 3)), s[:5]])  # some targets sit on sources
    return t, s, rng.normal(size=(57, 3)), rng.normal(size=(57, 3))


@pytest.mark.parametrize("threshold", [0, 10**12], ids=["parallel", "serial"])
def test_kernel_matches_direct_sums(cloud, monkeypatch, threshold):
    monkeypatch.setattr(stokes, "PARALLEL_PAIRS", threshold)
    t, s, g, m = cloud
    u, w = rs_velocities(t, s, g, m, 0.3, MU)
    ur, wr = reference_sums(t, s, g, m, 0.3, MU)
    np.testing.assert_allclose(u, ur, rtol=1e-11, atol=1e-9 * np.abs(ur).max())
    np.testing.assert_allclose(w, wr, rtol=1e-11, atol=1e-9 * np.abs(wr).max())
    np.testing.assert_allclose(
        rs_velocity(t, s, g, m, 0.3, MU), ur, rtol=1e-11, atol=1e-9 * np.abs(ur).max()
    )


@pytest.mark.parametrize("threshold", [0, 10**12], ids=["parallel", "serial"])
def test_float32_sums_are_single_precision_and_accurate(cloud, monkeypatch, threshold):
    """float32 arrays in, float32 sums out, within single-precision round-off of the truth."""
    monkeypatch.setattr(stokes, "PARALLEL_PAIRS", threshold)
    t, s, g, m = (stokes.soa(a).astype(np.float32) for a in cloud)
    uw = np.empty((6, t.shape[1]), np.float32)
    u = np.empty((3, t.shape[1]), np.float32)
    stokes.rs_uw_soa(t, s, g, m, 0.3, MU, uw)
    stokes.rs_u_soa(t, s, g, m, 0.3, MU, u)
    ur, wr = reference_sums(*cloud, 0.3, MU)
    for got, want in ((uw[:3].T, ur), (uw[3:].T, wr), (u.T, ur)):
        error = np.abs(got - want).max() / np.abs(want).max()
        assert 1e-9 < error < 1e-5  # not float64 in disguise, and not worse than float32


@pytest.mark.parametrize("threshold", [0, 10**12], ids=["parallel", "serial"])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_sources_of_force_only_are_the_closed_forms_without_torques(
    cloud, monkeypatch, threshold, dtype
):
    """torques None (a body's surface): the sums compiled without the torque terms are the
    Stokeslet and its half curl alone, in either precision and either kernel."""
    monkeypatch.setattr(stokes, "PARALLEL_PAIRS", threshold)
    t, s, g, _ = (stokes.soa(a).astype(dtype) for a in cloud)
    uw = np.empty((6, t.shape[1]), dtype)
    u = np.empty((3, t.shape[1]), dtype)
    stokes.rs_uw_soa(t, s, g, None, 0.3, MU, uw)
    stokes.rs_u_soa(t, s, g, None, 0.3, MU, u)
    ur, wr = reference_sums(cloud[0], cloud[1], cloud[2], np.zeros_like(cloud[3]), 0.3, MU)
    tol = 1e-11 if dtype == np.float64 else 1e-5
    for got, want in ((uw[:3].T, ur), (uw[3:].T, wr), (u.T, ur)):
        assert np.abs(got - want).max() < tol * np.abs(want).max()
    assert uw.dtype == u.dtype == dtype


def test_w_is_half_curl_u_and_u_is_divergence_free(cloud):
    t, s, g, m = cloud
    eps, h = 0.4, 1e-4
    _, w = rs_velocities(t, s, g, m, eps, MU)
    J = np.empty((t.shape[0], 3, 3))  # J[:, i, j] = du_i / dx_j
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        up, down = rs_velocity(t + e, s, g, m, eps, MU), rs_velocity(t - e, s, g, m, eps, MU)
        J[:, :, j] = (up - down) / (2 * h)
    curl = np.stack([J[:, 2, 1] - J[:, 1, 2], J[:, 0, 2] - J[:, 2, 0], J[:, 1, 0] - J[:, 0, 1]], 1)
    scale = np.abs(J).max()
    np.testing.assert_allclose(w, 0.5 * curl, atol=1e-6 * scale)
    np.testing.assert_allclose(np.trace(J, axis1=1, axis2=2), 0.0, atol=1e-6 * scale)


def test_single_blob_self_mobilities():
    eps = 0.105
    x = np.zeros((1, 3))
    g = np.array([[1.0, -2.0, 0.5]])
    m = np.array([[0.3, 0.2, -1.0]])
    u, _ = rs_velocities(x, x, g, np.zeros_like(m), eps, MU)
    _, w = rs_velocities(x, x, np.zeros_like(g), m, eps, MU)
    np.testing.assert_allclose(u, g / (4 * np.pi * MU * eps), rtol=1e-13)
    np.testing.assert_allclose(w, 5 * m / (16 * np.pi * MU * eps**3), rtol=1e-13)


def test_far_field_is_the_singular_stokeslet_and_rotlet():
    eps, r = 0.01, 5.0
    x = np.array([[r * 0.6, 0.0, r * 0.8]])
    g = np.array([[0.2, 1.0, -0.4]])
    m = np.array([[-0.5, 0.1, 0.7]])
    o = np.zeros((1, 3))
    u, w = rs_velocities(x, o, g, m, eps, MU)
    xv = x[0]
    stokeslet = (g[0] / r + (g[0] @ xv) * xv / r**3) / (8 * np.pi * MU)
    rotlet = np.cross(m[0], xv) / r**3 / (8 * np.pi * MU)
    dipole = (-m[0] / r**3 + 3 * (m[0] @ xv) * xv / r**5) / (16 * np.pi * MU)
    w_force = np.cross(g[0], xv) / r**3 / (8 * np.pi * MU)
    tol = 10 * (eps / r) ** 2  # the regularization error is O((eps/r)^2)
    ue, we = stokeslet + rotlet, w_force + dipole
    np.testing.assert_allclose(u[0], ue, atol=tol * np.linalg.norm(ue))
    np.testing.assert_allclose(w[0], we, atol=tol * np.linalg.norm(we))
    # and the regularization is visible: the far field is not reached exactly
    assert np.linalg.norm(u[0] - ue) > 1e-3 * tol * np.linalg.norm(ue)


def test_disk_flux_of_a_stokeslet_matches_closed_form():
    # Regularized Stokeslet g e_z at the origin; disk of radius a at height h on its axis:
    # flux = g a^2 / (4 mu sqrt(a^2 + h^2 + eps^2)) exactly.
    g, eps, a, h = 2.0, 0.2, 1.5, 0.7
    disk = Disk(center=(0.0, 0.0, h), normal=(0.0, 0.0, 1.0), radius=a)
    q = disk_flux(disk, np.zeros((1, 3)), np.array([[0.0, 0.0, g]]), None, eps, MU)
    assert q == pytest.approx(g * a**2 / (4 * MU * math.sqrt(a * a + h * h + eps * eps)), rel=1e-9)
    flipped = Disk(center=(0.0, 0.0, h), normal=(0.0, 0.0, -1.0), radius=a)
    assert disk_flux(flipped, np.zeros((1, 3)), np.array([[0.0, 0.0, g]]), None, eps, MU) == (
        pytest.approx(-q)
    )


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="targets must have shape"):
        rs_velocities(np.zeros((3,)), np.zeros((1, 3)), np.zeros((1, 3)), None, 0.1, MU)
    with pytest.raises(ValueError, match="share one shape"):
        rs_velocities(np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((1, 3)), None, 0.1, MU)
