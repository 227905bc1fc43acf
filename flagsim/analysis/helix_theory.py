"""Resistive-force and slender-body estimates for a rigid helix, alone and on a sphere.

Units are flagsim's: um, s, g.  Force g um/s^2 (1 pN = 1e-3 g um/s^2), torque g um^2/s^2
(1 pN nm = 1e-6 g um^2/s^2), viscosity g/(um s) (water: 1e-6).

A helix of radius ``R``, pitch ``pitch`` and contour length ``length`` (its axial length is
``length * cos(theta)``), pitch angle theta with tan(theta) = 2 pi R / pitch, moves rigidly
along its axis at U (um/s) and turns about it at omega (rad/s, right-handed about the same
axis).  Resistive-force theory with tangential and normal drag coefficients xi_t, xi_n per
unit length gives the force F and torque T the helix exerts on the fluid along the axis

    [F]   [A  B] [U    ]      A = length (xi_t cos^2 theta + xi_n sin^2 theta)
    [T] = [B  D] [omega],     B = chi length R (xi_t - xi_n) sin theta cos theta
                              D = length R^2 (xi_n cos^2 theta + xi_t sin^2 theta)
                                  + length zeta_r cos^2 theta

chi = +1 for a right-handed helix, -1 for a left-handed (normal) one.  The last term of D is
the filament's own spin about its centreline (omega cos theta) against a rotational drag
zeta_r per unit length (4 pi mu r^2 for a cylinder of radius r), projected on the axis.

Drag coefficients (filament radius r):

- Gray & Hancock (1955), as used in resistive-force theory:
  xi_t = 2 pi mu / (ln(2 pitch / r) - 1/2),  xi_n = 4 pi mu / (ln(2 pitch / r) + 1/2).
- Lighthill (1976, SIAM Rev. 18, 161), from his slender-body theory:
  xi_t = 2 pi mu / ln(2 q / r),  xi_n = 4 pi mu / (ln(2 q / r) + 1/2), q = 0.09 Lambda,
  Lambda = pitch / cos(theta) the wavelength measured along the filament.

Both treat each piece of filament alone.  :func:`slender_body_matrix` solves Lighthill's
non-local slender-body theory for the same helix instead, the flow of each turn at the
others and the ends included: the better estimate, as it is for experiment (Rodenborn,
Chen, Swinney, Liu & Zhang 2013, PNAS 110, E338), where resistive-force theory misses a
short helix's thrust and torque by tens of percent.

A cell of a sphere of radius ``a`` (drag 6 pi mu a, rotational drag 8 pi mu a^3) and the
helix on a common axis (Purcell 1997, PNAS 94, 11307), free of total force and torque, with
the motor turning the filament at Omega relative to the body:

    A U + B omega_f + 6 pi mu a U = 0
    B U + D omega_f + 8 pi mu a^3 omega_b = 0
    omega_f - omega_b = Omega

Each part's drag is its own: the flow of one at the other (the body in the helix's wake)
is neglected, as is the helix's sideways wobble; :func:`coupled_swimmer` keeps that flow.
The motor torque is the torque the filament exerts on the fluid,
B U + D omega_f = -8 pi mu a^3 omega_b.

Equivalent filament radius of a line of regularized Stokeslets with the blob of Eq. (15):
integrating the regularized Stokeslet along a straight line of length 2 l gives, at its
middle, 8 pi mu u = [4 asinh(l/eps)] f_t and [2 asinh(l/eps) + 2 l/sqrt(l^2 + eps^2)] f_n,
that is 4 ln(2l/eps) f_t and (2 ln(2l/eps) + 2) f_n for l >> eps.  Lighthill's slender
body of radius r (local f_n / (4 pi mu) plus Stokeslets beyond delta = r sqrt(e) / 2) gives
4 ln(l/delta) f_t and (2 ln(l/delta) + 2) f_n: both match for delta = eps/2, i.e.
r = eps / sqrt(e) (:func:`equivalent_radius`).  The regularized rotlet of the same blob
turns the line about its tangent at w = n / (2 pi mu eps^2) (the integral of its 1/2 curl
along the line is 4 / eps^2 times n / (8 pi mu)); a cylinder turns at n / (4 pi mu r^2), so
the spin's equivalent radius is eps / sqrt(2) (:func:`spin_drag`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def equivalent_radius(eps: float) -> float:
    """Radius (um) of the slender filament whose force-velocity relation, tangential and
    normal alike, a straight line of regularized Stokeslets of blob ``eps`` (um) matches:
    eps / sqrt(e)."""
    return eps / math.sqrt(math.e)


def spin_drag(eps: float, mu: float) -> float:
    """Rotational drag per unit length (g um/s) of a line of regularized rotlets of blob
    ``eps`` turning about its own tangent: 2 pi mu eps^2, a cylinder's 4 pi mu r^2 at
    r = eps / sqrt(2)."""
    return 2.0 * math.pi * mu * eps**2


def pitch_angle(radius: float, pitch: float) -> float:
    """Angle (rad) between the filament's tangent and the helix axis: atan(2 pi R / pitch)."""
    return math.atan2(2.0 * math.pi * radius, pitch)


def gray_hancock(r: float, pitch: float, mu: float) -> tuple[float, float]:
    """(xi_t, xi_n) (g/(um s)) of Gray & Hancock: 2 pi mu / (ln(2 pitch / r) - 1/2) and
    4 pi mu / (ln(2 pitch / r) + 1/2); r the filament radius, pitch the helix's (um)."""
    log = math.log(2.0 * pitch / r)
    return 2.0 * math.pi * mu / (log - 0.5), 4.0 * math.pi * mu / (log + 0.5)


def lighthill(r: float, pitch: float, radius: float, mu: float) -> tuple[float, float]:
    """(xi_t, xi_n) (g/(um s)) of Lighthill: 2 pi mu / ln(2q / r) and
    4 pi mu / (ln(2q / r) + 1/2), q = 0.09 pitch / cos(theta), theta the pitch angle of a
    helix of radius ``radius``."""
    q = 0.09 * pitch / math.cos(pitch_angle(radius, pitch))
    log = math.log(2.0 * q / r)
    return 2.0 * math.pi * mu / log, 4.0 * math.pi * mu / (log + 0.5)


def propulsion_matrix(
    xi_t: float,
    xi_n: float,
    radius: float,
    pitch: float,
    length: float,
    chirality: int = -1,
    zeta_r: float = 0.0,
) -> np.ndarray:
    """2x2 [[A, B], [B, D]] mapping (U um/s, omega rad/s) along the axis to the force
    (g um/s^2) and torque (g um^2/s^2) the rigid helix exerts on the fluid (module
    docstring); ``length`` is the contour length (um), ``chirality`` -1 left-handed,
    ``zeta_r`` the filament's spin drag per length (g um/s)."""
    if chirality not in (-1, 1):
        raise ValueError(f"chirality must be -1 or +1, not {chirality}")
    th = pitch_angle(radius, pitch)
    c, s = math.cos(th), math.sin(th)
    a = length * (xi_t * c * c + xi_n * s * s)
    b = chirality * length * radius * (xi_t - xi_n) * s * c
    d = length * radius**2 * (xi_n * c * c + xi_t * s * s) + length * zeta_r * c * c
    return np.array([[a, b], [b, d]])


@dataclass(frozen=True)
class Swimmer:
    """A force- and torque-free sphere + helix: velocities along the helix axis, which
    points from the motor into the filament (the cell swims forward at U < 0 for a normal
    filament turned CCW)."""

    speed: float  # U, um/s along the axis
    body_rate: float  # omega_b, rad/s about the axis
    filament_rate: float  # omega_f, rad/s about the axis
    motor_torque: float  # g um^2/s^2 the filament exerts on the fluid


def swimmer(matrix: np.ndarray, body_radius: float, mu: float, motor_rate: float) -> Swimmer:
    """Solve the sphere + helix cell (module docstring) for the motor turning the filament
    at ``motor_rate`` (rad/s) relative to a sphere of radius ``body_radius`` (um)."""
    (a, b), (_, d) = matrix
    drag, rot = 6.0 * math.pi * mu * body_radius, 8.0 * math.pi * mu * body_radius**3
    # unknowns U, omega_f, omega_b
    m = np.array([[a + drag, b, 0.0], [b, d, rot], [0.0, 1.0, -1.0]])
    u, wf, wb = np.linalg.solve(m, [0.0, 0.0, motor_rate])
    return Swimmer(float(u), float(wb), float(wf), float(b * u + d * wf))


def helix_points(
    radius: float, pitch: float, length: float, n: int, chirality: int = -1
) -> tuple[np.ndarray, np.ndarray]:
    """Midpoints (n, 3) and unit tangents (n, 3) of ``n`` equal pieces of a helix of contour
    ``length`` (um) about the z axis, starting at the origin's height and rising along +z."""
    th = pitch_angle(radius, pitch)
    s = (np.arange(n) + 0.5) * length / n
    phi = s * math.sin(th) / radius if radius > 0 else np.zeros(n)
    c, si = np.cos(phi), np.sin(phi)
    x = np.stack([radius * c, chirality * radius * si, s * math.cos(th)], axis=1)
    t = np.stack(
        [-math.sin(th) * si, chirality * math.sin(th) * c, np.full(n, math.cos(th))], axis=1
    )
    return x, t


def slender_body_matrix(
    r: float,
    radius: float,
    pitch: float,
    length: float,
    mu: float,
    chirality: int = -1,
    zeta_r: float = 0.0,
    n: int | None = None,
) -> np.ndarray:
    """The 2x2 axial propulsion matrix of :func:`propulsion_matrix` from Lighthill's
    non-local slender-body theory for a filament of radius ``r`` (um), ends and all:

        8 pi mu u(s) = 2 (I - t t) f(s) + int_{|s'-s| > delta} S(x(s) - x(s')) f(s') ds',
        S(d) = I / |d| + d d / |d|^3,  delta = r sqrt(e) / 2,

    u the rigid velocity U z + omega z x x, f the force per length on the fluid.  The
    integral is the smooth difference S(d) f(s') - (I + t t) f(s) / |s - s'| summed at
    ``n`` midpoints, plus (I + t t) f(s) ln(s (length - s) / delta^2) analytically.  The
    axial force and torque of f for (U, omega) = (1, 0) and (0, 1) are the columns; the
    matrix returned is their symmetric part (the asymmetry, a check of the quadrature, is
    under 1 % at the default ``n``).  ``zeta_r`` adds the filament's spin as in
    :func:`propulsion_matrix`.

    ``n`` (None: pieces of 5 delta, about 4 r, at most 400): the operator is ill-posed at
    wavelengths below a few delta (Goetz 2000; Tornberg & Shelley 2004); pieces shorter
    than about 4 delta let its unstable modes through and the thrust jumps from one n to
    the next, while from 4 to 8 delta it moves by 2 %.
    """
    delta, n = _pieces(r, length, n)
    x, t = helix_points(radius, pitch, length, n, chirality)
    h = length / n
    big = _slender_body_operator(x, t, length, delta, mu)
    z = np.array([0.0, 0.0, 1.0])
    cols = []
    for u_ax, w_ax in ((1.0, 0.0), (0.0, 1.0)):
        u = u_ax * z[None, :] + w_ax * np.cross(z[None, :], x)
        f = np.linalg.solve(big, u.ravel()).reshape(n, 3)
        cols.append((h * f[:, 2].sum(), h * np.cross(x, f)[:, 2].sum()))
    a, b1 = cols[0]
    b2, dd = cols[1]
    th = pitch_angle(radius, pitch)
    dd += length * zeta_r * math.cos(th) ** 2
    b = 0.5 * (b1 + b2)
    if abs(b1 - b2) > 0.01 * abs(b) + 1e-12 * abs(a):
        raise ArithmeticError(f"quadrature too coarse: coupling {b1:.4g} against {b2:.4g}")
    return np.array([[a, b], [b, dd]])


def _pieces(r: float, length: float, n: int | None) -> tuple[float, int]:
    """delta = r sqrt(e) / 2 and the number of pieces (:func:`slender_body_matrix`)."""
    delta = r * math.sqrt(math.e) / 2.0
    return delta, n if n is not None else max(8, min(400, int(length / (5.0 * delta))))


def _slender_body_operator(
    x: np.ndarray, t: np.ndarray, length: float, delta: float, mu: float
) -> np.ndarray:
    """(3n, 3n) velocity of the pieces at midpoints ``x`` (tangents ``t``) per force per
    length, Lighthill's operator of :func:`slender_body_matrix`."""
    n = len(x)
    h = length / n
    s = (np.arange(n) + 0.5) * h
    d = x[:, None, :] - x[None, :, :]
    dist = np.linalg.norm(d, axis=-1)
    np.fill_diagonal(dist, np.inf)
    eye = np.eye(3)
    stokeslet = (
        eye / dist[..., None, None] + d[..., :, None] * d[..., None, :] / dist[..., None, None] ** 3
    ) * h
    tt = t[:, :, None] * t[:, None, :]
    sep = np.abs(s[:, None] - s[None, :])
    np.fill_diagonal(sep, np.inf)
    # the straight-line part subtracted from each row is put back in closed form
    subtracted = (h / sep).sum(axis=1)
    ends = np.log(np.maximum(s, delta) * np.maximum(length - s, delta) / delta**2)
    local = 2.0 * (eye - tt) + (ends - subtracted)[:, None, None] * (eye + tt)
    idx = np.arange(n)
    stokeslet[idx, idx] += local
    return stokeslet.transpose(0, 2, 1, 3).reshape(3 * n, 3 * n) / (8.0 * math.pi * mu)


def _rotne_prager(v: np.ndarray, a: float) -> np.ndarray:
    """(m, 3, 3) (1 + a^2/6 laplacian) of the Stokeslet I/|v| + v v/|v|^3 (no 1/(8 pi mu)):
    the flow of a sphere of radius a under a force, and by Faxen's law its reply to a
    Stokeslet's flow."""
    rr = np.linalg.norm(v, axis=-1)[:, None, None]
    vv = v[:, :, None] * v[:, None, :]
    eye = np.eye(3)
    return eye / rr + vv / rr**3 + a * a / 3.0 * (eye / rr**3 - 3.0 * vv / rr**5)


def coupled_swimmer(
    r: float,
    radius: float,
    pitch: float,
    length: float,
    mu: float,
    body_radius: float,
    gap: float,
    motor_rate: float,
    chirality: int = -1,
    zeta_r: float = 0.0,
    n: int | None = None,
) -> Swimmer:
    """The sphere + helix cell of :func:`swimmer` with the helix in Lighthill's slender-body
    theory and the flow of each part at the other: the sphere's (a force F_s and torque T_s
    on the fluid, their Stokeslet with Faxen's a^2/6 laplacian and their rotlet) at the
    helix, and the helix's at the sphere by Faxen's laws,
    F_s = 6 pi mu a (U z - (1 + a^2/6 laplacian) u_helix(c)),
    T_s = 8 pi mu a^3 (omega_b z - w_helix(c)).
    The sphere's centre c is on the axis, ``gap`` (um, the hook) plus ``body_radius``
    before the helix's start; the helix moves along and about its axis only (its sideways
    wobble is left out).  As ``gap`` grows it tends to :func:`swimmer` with
    :func:`slender_body_matrix`.  A far-field coupling: a few tenths of a micrometre from
    the sphere's surface it is an estimate, not the exact two-body flow."""
    delta, n = _pieces(r, length, n)
    x, t = helix_points(radius, pitch, length, n, chirality)
    h = length / n
    a = body_radius
    k8 = 8.0 * math.pi * mu
    c = np.array([0.0, 0.0, -(a + gap)])
    z = np.array([0.0, 0.0, 1.0])
    eye = np.eye(3)
    m3 = 3 * n
    i_f, i_t, i_u, i_wf, i_wb = m3, m3 + 3, m3 + 6, m3 + 7, m3 + 8
    mat = np.zeros((m3 + 9, m3 + 9))
    rhs = np.zeros(m3 + 9)
    # the helix moves with the fluid: its own flow, the sphere's, less the rigid motion
    mat[:m3, :m3] = _slender_body_operator(x, t, length, delta, mu)
    mat[:m3, i_f : i_f + 3] = (_rotne_prager(x - c, a) / k8).reshape(m3, 3)
    v = x - c
    v3 = np.linalg.norm(v, axis=-1)[:, None] ** 3
    for k in range(3):
        mat[:m3, i_t + k] = (np.cross(eye[k], v) / v3 / k8).ravel()
    mat[:m3, i_u] = -np.tile(z, n)
    mat[:m3, i_wf] = -np.cross(z, x).ravel()
    # Faxen's laws for the sphere in the helix's flow
    w = c - x
    w3 = np.linalg.norm(w, axis=-1)[:, None] ** 3
    mat[i_f : i_f + 3, i_f : i_f + 3] = eye
    faxen = _rotne_prager(w, a) * h / k8  # (n, 3, 3)
    mat[i_f : i_f + 3, :m3] = 6.0 * math.pi * mu * a * faxen.transpose(1, 0, 2).reshape(3, m3)
    mat[i_f : i_f + 3, i_u] = -6.0 * math.pi * mu * a * z
    mat[i_t : i_t + 3, i_t : i_t + 3] = eye
    for k in range(3):
        # the helix's vorticity / 2 at c per force component k of each piece
        mat[i_t : i_t + 3, np.arange(n) * 3 + k] = (
            8.0 * math.pi * mu * a**3 * (np.cross(eye[k], w) * h / (k8 * w3)).T
        )
    mat[i_t : i_t + 3, i_wb] = -8.0 * math.pi * mu * a**3 * z
    # no axial force, no axial torque (the filament's spin included), the motor's rate
    spin = length * zeta_r * math.cos(pitch_angle(radius, pitch)) ** 2
    mat[i_u, np.arange(n) * 3 + 2] = h
    mat[i_u, i_f + 2] = 1.0
    mat[i_wf, np.arange(n) * 3 + 1] = h * x[:, 0]
    mat[i_wf, np.arange(n) * 3] = -h * x[:, 1]
    mat[i_wf, i_t + 2] = 1.0
    mat[i_wf, i_wf] = spin
    mat[i_wb, i_wf], mat[i_wb, i_wb], rhs[i_wb] = 1.0, -1.0, motor_rate
    sol = np.linalg.solve(mat, rhs)
    f = sol[:m3].reshape(n, 3)
    torque = h * float((x[:, 0] * f[:, 1] - x[:, 1] * f[:, 0]).sum()) + spin * sol[i_wf]
    return Swimmer(float(sol[i_u]), float(sol[i_wb]), float(sol[i_wf]), float(torque))
