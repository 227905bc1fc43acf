"""Public hydrodynamics API: regularized Stokes velocities and the flux diagnostic.

Conventions (used everywhere in flagsim): forces ``g`` and torques ``m`` are what the
rod applies *to the fluid* at each node, already multiplied by the point spacing (so a
force in g um/s^2 and a torque in g um^2/s^2, not densities); lengths in um, viscosity
``mu`` in g/(um s), velocity in um/s, angular velocity in rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagsim.kernels.stokes import rs_u_soa, rs_uw_soa, soa

__all__ = ["Disk", "disk_flux", "disk_quadrature", "rs_velocities", "rs_velocity"]


def _check(name: str, a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got {a.shape}")
    return a


def _sources(sources, forces, torques):
    s = _check("sources", sources)
    g = _check("forces", forces)
    m = s if torques is None else _check("torques", torques)
    if not (s.shape == g.shape == m.shape):
        raise ValueError(
            f"sources, forces and torques must share one shape, got {s.shape}, {g.shape}, {m.shape}"
        )
    return soa(s), soa(g), None if torques is None else soa(m)


def rs_velocities(
    targets: np.ndarray,
    sources: np.ndarray,
    forces: np.ndarray,
    torques: np.ndarray | None,
    eps: float,
    mu: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Velocity u (um/s) and angular velocity w = 1/2 curl u (rad/s) at ``targets``.

    targets (n, 3), sources/forces/torques (m, 3), float64; eps the blob size (um),
    mu the viscosity (g/(um s)).  Returns two (n, 3) arrays.
    """
    t = soa(_check("targets", targets))
    s, g, m = _sources(sources, forces, torques)
    out = np.empty((6, t.shape[1]))
    rs_uw_soa(t, s, g, m, float(eps), float(mu), out)
    return out[:3].T.copy(), out[3:].T.copy()


def rs_velocity(
    points: np.ndarray,
    sources: np.ndarray,
    forces: np.ndarray,
    torques: np.ndarray | None,
    eps: float,
    mu: float,
) -> np.ndarray:
    """Velocity only (um/s) at field ``points`` (n, 3): cheaper than :func:`rs_velocities`."""
    t = soa(_check("points", points))
    s, g, m = _sources(sources, forces, torques)
    out = np.empty((3, t.shape[1]))
    rs_u_soa(t, s, g, m, float(eps), float(mu), out)
    return out.T.copy()


@dataclass(frozen=True)
class Disk:
    """A flat disk for the flux diagnostic: centre (um), unit normal, radius (um).

    Positive flux is flow along ``normal``.
    """

    center: tuple[float, float, float]
    normal: tuple[float, float, float]
    radius: float


def disk_quadrature(disk: Disk, n_radial: int = 16, n_angular: int = 32):
    """Points (k, 3) and weights (k,) (um^2) integrating over the disk.

    Gauss-Legendre in radius (with the r dr Jacobian) times the periodic trapezoid rule
    in angle: spectrally accurate for the smooth regularized velocity.
    """
    c = np.asarray(disk.center, float)
    n = np.asarray(disk.normal, float)
    n = n / np.linalg.norm(n)
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    xg, wg = np.polynomial.legendre.leggauss(n_radial)
    r = 0.5 * disk.radius * (xg + 1.0)
    wr = 0.5 * disk.radius * wg * r
    th = 2.0 * np.pi * np.arange(n_angular) / n_angular
    pts = (
        c
        + r[:, None, None] * np.cos(th)[None, :, None] * e1
        + r[:, None, None] * np.sin(th)[None, :, None] * e2
    )
    w = np.repeat(wr[:, None] * (2.0 * np.pi / n_angular), n_angular, axis=1)
    return pts.reshape(-1, 3), w.ravel()


def disk_flux(
    disk: Disk,
    sources: np.ndarray,
    forces: np.ndarray,
    torques: np.ndarray | None,
    eps: float,
    mu: float,
    quadrature: tuple[np.ndarray, np.ndarray] | None = None,
) -> float:
    """Volumetric flux (um^3/s) of the regularized flow through ``disk``, along its normal."""
    pts, w = disk_quadrature(disk) if quadrature is None else quadrature
    u = rs_velocity(pts, sources, forces, torques, eps, mu)
    n = np.asarray(disk.normal, float)
    return float(w @ (u @ (n / np.linalg.norm(n))))
