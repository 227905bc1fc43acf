"""A rigid body's small-vector algebra: quaternions, the load it gathers from points, the
motion it gives them, and a cell body's solve around the product with its inverse mobility
(its points into the lab frame, the flow at them into the body frame, its motion and
surface forces out: :func:`flagsim.dynamics.body.solve_surface`).

A cell body's step does a few dozen of these on 3- and 4-vectors; compiled, each costs one
call, where numpy's overhead on such small arrays cost many times their arithmetic.
Quaternions are (w, x, y, z), unit; q and -q are the same rotation.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

_JIT = dict(cache=True, boundscheck=False, error_model="numpy")


@nb.njit(**_JIT)
def rotation_quaternion(rotation_vector):  # pragma: no cover - compiled
    """Unit quaternion (4,) of a right-handed turn by |v| (rad) about v / |v|."""
    x, y, z = rotation_vector[0], rotation_vector[1], rotation_vector[2]
    angle = math.sqrt(x * x + y * y + z * z)
    out = np.zeros(4)
    out[0] = 1.0
    if angle > 0.0:
        s = math.sin(0.5 * angle) / angle
        out[0], out[1], out[2], out[3] = math.cos(0.5 * angle), s * x, s * y, s * z
    return out


@nb.njit(**_JIT)
def quaternion_product(p, q):  # pragma: no cover - compiled
    """p q (4,): the rotation q followed by p."""
    pw, px, py, pz = p[0], p[1], p[2], p[3]
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    out = np.empty(4)
    out[0] = pw * qw - px * qx - py * qy - pz * qz
    out[1] = pw * qx + qw * px + (py * qz - pz * qy)
    out[2] = pw * qy + qw * py + (pz * qx - px * qz)
    out[3] = pw * qz + qw * pz + (px * qy - py * qx)
    return out


@nb.njit(**_JIT)
def quaternion_matrix(q):  # pragma: no cover - compiled
    """Rotation matrix (3, 3) of the quaternion q (normalized first)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    w, x, y, z = q[0] / n, q[1] / n, q[2] / n, q[3] / n
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    R[1, 0], R[1, 1], R[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    R[2, 0], R[2, 1], R[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    return R


@nb.njit(**_JIT)
def advance_quaternion(q, angular_velocity, dt):  # pragma: no cover - compiled
    """q (4,) after turning at the constant lab-frame ``angular_velocity`` (rad/s) for ``dt``
    (s): exact for a constant rate, renormalized so that round-off does not build up."""
    turn = np.empty(3)
    for a in range(3):
        turn[a] = angular_velocity[a] * dt
    out = quaternion_product(rotation_quaternion(turn), q)
    return out / math.sqrt(out[0] ** 2 + out[1] ** 2 + out[2] ** 2 + out[3] ** 2)


@nb.njit(**_JIT)
def moment_sum(center, at, forces, torques):  # pragma: no cover - compiled
    """(force, torque about ``center``) (6,) of loads ``forces`` and ``torques`` (n, 3)
    applied at the points ``at`` (n, 3): a load moved onto a rigid body with its moment."""
    out = np.zeros(6)
    for k in range(at.shape[0]):
        rx, ry, rz = at[k, 0] - center[0], at[k, 1] - center[1], at[k, 2] - center[2]
        fx, fy, fz = forces[k, 0], forces[k, 1], forces[k, 2]
        out[0] += fx
        out[1] += fy
        out[2] += fz
        out[3] += torques[k, 0] + (ry * fz - rz * fy)
        out[4] += torques[k, 1] + (rz * fx - rx * fz)
        out[5] += torques[k, 2] + (rx * fy - ry * fx)
    return out


@nb.njit(**_JIT)
def add_rigid_motion(velocity, angular_velocity, center, at, h, dq):  # pragma: no cover
    """dq (n, 6) += the increments (dX, dtheta) of points ``at`` (n, 3) carried for ``h``
    (s) by a rigid motion at ``velocity`` (um/s) and ``angular_velocity`` (rad/s) about
    ``center``: h (U + W x (x - c)), h W."""
    wx, wy, wz = angular_velocity[0], angular_velocity[1], angular_velocity[2]
    for k in range(at.shape[0]):
        rx, ry, rz = at[k, 0] - center[0], at[k, 1] - center[1], at[k, 2] - center[2]
        dq[k, 0] += h * (velocity[0] + (wy * rz - wz * ry))
        dq[k, 1] += h * (velocity[1] + (wz * rx - wx * rz))
        dq[k, 2] += h * (velocity[2] + (wx * ry - wy * rx))
        dq[k, 3] += h * wx
        dq[k, 4] += h * wy
        dq[k, 5] += h * wz


@nb.njit(**_JIT)
def place(points, center, R, lab, soa):  # pragma: no cover - compiled
    """Body-frame ``points`` (n, 3) um in the lab frame, c + R p: into ``lab`` (n, 3) and, in
    its own dtype (the flow sums' precision), ``soa`` (3, n)."""
    for i in range(points.shape[0]):
        for a in range(3):
            x = center[a] + R[a, 0] * points[i, 0] + R[a, 1] * points[i, 1] + R[a, 2] * points[i, 2]
            lab[i, a] = x
            soa[a, i] = x


@nb.njit(**_JIT)
def to_body_frame(u, R, out):  # pragma: no cover - compiled
    """out (3n,) <- R^T u_i, node-major, of the lab-frame velocities u (3, n): the flow at a
    body's points in its frame (in out's dtype, for the product with its inverse mobility)."""
    for i in range(u.shape[1]):
        for a in range(3):
            out[3 * i + a] = R[0, a] * u[0, i] + R[1, a] * u[1, i] + R[2, a] * u[2, i]


@nb.njit(**_JIT)
def rigid_solution(points, y, mk, mobility, R, load, motion, free, forces, soa):  # pragma: no cover
    """A rigid body's motion and surface forces from y = M^-1 u_ext (3n,), body frame.

    ``points`` (n, 3) body frame, ``mk`` = M^-1 K (3n, 6), ``mobility`` (6, 6) the inverse
    of K^T M^-1 K, R the body's rotation.  ``free``: (U, W) = mobility ((F, T) + K^T y),
    ``load`` = (F, T) lab frame about the centre; otherwise ``motion`` = (U, W) lab frame,
    prescribed.  The surface forces g = M^-1 K (U, W) - y go into ``forces`` (n, 3) lab frame
    and ``soa`` (3, n) in its dtype.  Returns (U, W) (6,), lab frame.  K^T y = (sum y_i, sum
    p_i x y_i): the force and torque that hold the points still against u_ext."""
    n = points.shape[0]
    kb = np.zeros(6)
    if free:
        b = np.zeros(6)
        for i in range(n):
            y0, y1, y2 = y[3 * i], y[3 * i + 1], y[3 * i + 2]
            px, py, pz = points[i, 0], points[i, 1], points[i, 2]
            b[0] += y0
            b[1] += y1
            b[2] += y2
            b[3] += py * y2 - pz * y1
            b[4] += pz * y0 - px * y2
            b[5] += px * y1 - py * y0
        for a in range(3):  # the load in the body frame: R^T (F, T)
            for c in range(3):
                b[a] += R[c, a] * load[c]
                b[3 + a] += R[c, a] * load[3 + c]
        for a in range(6):
            for c in range(6):
                kb[a] += mobility[a, c] * b[c]
    else:
        for a in range(3):
            for c in range(3):
                kb[a] += R[c, a] * motion[c]
                kb[3 + a] += R[c, a] * motion[3 + c]
    g = np.empty(3)
    for i in range(n):
        for a in range(3):
            s = -y[3 * i + a]
            for c in range(6):
                s += mk[3 * i + a, c] * kb[c]
            g[a] = s
        for a in range(3):
            f = R[a, 0] * g[0] + R[a, 1] * g[1] + R[a, 2] * g[2]
            forces[i, a] = f
            soa[a, i] = f
    out = np.empty(6)
    for a in range(3):
        out[a] = R[a, 0] * kb[0] + R[a, 1] * kb[1] + R[a, 2] * kb[2]
        out[3 + a] = R[a, 0] * kb[3] + R[a, 1] * kb[4] + R[a, 2] * kb[5]
    return out
