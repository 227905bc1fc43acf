"""Regularized Stokeslet, rotlet and dipole sums for the blob of Eq. (15).

Blob psi_eps(r) = 15 eps^4 / (8 pi (r^2 + eps^2)^(7/2)).  With x = target - source,
r = |x| and R^2 = r^2 + eps^2, a force g and a torque m applied *to the fluid* at a
source give at the target (Cortez, Fauci & Medovikov 2005; Olson, Lim & Cortez 2013):

    u = [ (r^2 + 2 eps^2) g + (g.x) x ] / R^3                      (Stokeslet)
      + (r^2 + 5/2 eps^2) / R^5  (m x x)                            (rotlet)
    w = (r^2 + 5/2 eps^2) / R^5  (g x x)                            (1/2 curl Stokeslet)
      + (5/2 eps^4 - 7/4 eps^2 r^2 - 1/2 r^4) / R^7  m
      + (3/2 r^2 + 21/4 eps^2) / R^7  (m.x) x                       (1/2 curl rotlet)

all times 1/(8 pi mu).  Units: positions and eps in um, g in g um/s^2, m in g um^2/s^2,
mu in g/(um s); u in um/s, w in rad/s.

The sums are laid out structure-of-arrays (one contiguous array per component) so that
LLVM vectorizes the inner loop over sources; targets are split over threads.  They run in
the precision of the arrays passed (float64 or float32): the numeric constants come in as
an array of that dtype, because a Python float literal would promote float32 to float64.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

_JIT = dict(fastmath=True, boundscheck=False, error_model="numpy", cache=True)
# Below this many source-target pairs a thread-pool launch costs more than it saves; with
# one thread (a sweep's jobs, the benchmarks) it only costs.
PARALLEL_PAIRS = 40_000


def _threaded(t, s) -> bool:
    return t.shape[1] * s.shape[1] >= PARALLEL_PAIRS and nb.get_num_threads() > 1


def uw_pair(dx, dy, dz, f, q, c):  # pragma: no cover - compiled
    """(u, w) at x = target - source = (dx, dy, dz) from force f and torque q (3-tuples) at
    the source, without the 1/(8 pi mu); c = the coefficients of :func:`pair_coefficients`.

    Plain Python, compiled twice: inlined into the CPU rows below and, as a device function,
    into the CUDA kernels of :mod:`flagsim.kernels.stokes_cuda` (one formula for both)."""
    e2, one, c2e2, c25e2, c25e4, c175e2, half, c15, c525e2 = c
    r2 = dx * dx + dy * dy + dz * dz
    ir = one / math.sqrt(r2 + e2)
    ir2 = ir * ir
    ir3 = ir2 * ir
    ir5 = ir3 * ir2
    ir7 = ir5 * ir2
    fx, fy, fz = f
    qx, qy, qz = q
    a = (r2 + c2e2) * ir3
    b = (fx * dx + fy * dy + fz * dz) * ir3
    rot = (r2 + c25e2) * ir5
    d1 = (c25e4 - c175e2 * r2 - half * r2 * r2) * ir7
    d2 = (c15 * r2 + c525e2) * ir7 * (qx * dx + qy * dy + qz * dz)
    return (
        a * fx + b * dx + rot * (qy * dz - qz * dy),
        a * fy + b * dy + rot * (qz * dx - qx * dz),
        a * fz + b * dz + rot * (qx * dy - qy * dx),
        rot * (fy * dz - fz * dy) + d1 * qx + d2 * dx,
        rot * (fz * dx - fx * dz) + d1 * qy + d2 * dy,
        rot * (fx * dy - fy * dx) + d1 * qz + d2 * dz,
    )


def u_pair(dx, dy, dz, f, q, c):  # pragma: no cover - compiled
    """u only (Stokeslet + rotlet) of :func:`uw_pair`: about half its flops."""
    e2, one, c2e2, c25e2 = c[0], c[1], c[2], c[3]
    r2 = dx * dx + dy * dy + dz * dz
    ir = one / math.sqrt(r2 + e2)
    ir3 = ir * ir * ir
    fx, fy, fz = f
    qx, qy, qz = q
    a = (r2 + c2e2) * ir3
    b = (fx * dx + fy * dy + fz * dz) * ir3
    rot = (r2 + c25e2) * ir3 * ir * ir
    return (
        a * fx + b * dx + rot * (qy * dz - qz * dy),
        a * fy + b * dy + rot * (qz * dx - qx * dz),
        a * fz + b * dz + rot * (qx * dy - qy * dx),
    )


def pair_coefficients(k):  # pragma: no cover - compiled
    """The pair functions' coefficients from :func:`constants` ``k``, in its precision."""
    e2 = k[0]
    return (e2, k[3], k[4] * e2, k[5] * e2, k[5] * e2 * e2, k[6] * e2, k[7], k[8], k[9] * e2)


_uw_pair = nb.njit(inline="always", **_JIT)(uw_pair)
_u_pair = nb.njit(inline="always", **_JIT)(u_pair)
_coefficients = nb.njit(inline="always", **_JIT)(pair_coefficients)


@nb.njit(inline="always", **_JIT)
def _torques(m, j, like):  # pragma: no cover - compiled
    """Source j's torque (3-tuple) of m (3, n), or zeros of ``like``'s type where m is None:
    Numba compiles that case apart, and with fastmath the rotlet and dipole terms of a
    zero torque fold away (a surface of forces only sums in ~0.55 the time)."""
    if m is None:
        nil = like - like
        return (nil, nil, nil)
    return (m[0, j], m[1, j], m[2, j])


@nb.njit(**_JIT)
def _uw_row(i, t, s, g, m, k, out):  # pragma: no cover - compiled
    """out[:, i] <- u (0:3) and w (3:6) at target i from every source (k: see constants);
    m None: sources of force only (:func:`_torques`)."""
    c = _coefficients(k)
    zero, scale = k[2], k[1]
    xi, yi, zi = t[0, i], t[1, i], t[2, i]
    ux = uy = uz = wx = wy = wz = zero
    sx, sy, sz = s[0], s[1], s[2]  # 1-d views: the loop below vectorizes over sources
    gx, gy, gz = g[0], g[1], g[2]
    for j in range(sx.size):
        du = _uw_pair(
            xi - sx[j], yi - sy[j], zi - sz[j], (gx[j], gy[j], gz[j]), _torques(m, j, xi), c
        )
        ux += du[0]
        uy += du[1]
        uz += du[2]
        wx += du[3]
        wy += du[4]
        wz += du[5]
    out[0, i] = ux * scale
    out[1, i] = uy * scale
    out[2, i] = uz * scale
    out[3, i] = wx * scale
    out[4, i] = wy * scale
    out[5, i] = wz * scale


@nb.njit(**_JIT)
def _u_row(i, t, s, g, m, k, out):  # pragma: no cover - compiled
    """out[:, i] <- u at target i (Stokeslet + rotlet) from every source (m None: forces
    only)."""
    c = _coefficients(k)
    zero, scale = k[2], k[1]
    xi, yi, zi = t[0, i], t[1, i], t[2, i]
    ux = uy = uz = zero
    sx, sy, sz = s[0], s[1], s[2]  # 1-d views: the loop below vectorizes over sources
    gx, gy, gz = g[0], g[1], g[2]
    for j in range(sx.size):
        du = _u_pair(
            xi - sx[j], yi - sy[j], zi - sz[j], (gx[j], gy[j], gz[j]), _torques(m, j, xi), c
        )
        ux += du[0]
        uy += du[1]
        uz += du[2]
    out[0, i] = ux * scale
    out[1, i] = uy * scale
    out[2, i] = uz * scale


# Separate serial and threaded entry points (Numba's cache keys on the function, so one
# function compiled both ways would share a cache entry).
@nb.njit(parallel=True, **_JIT)
def _uw_threaded(t, s, g, m, k, out):  # pragma: no cover - compiled
    for i in nb.prange(t.shape[1]):
        _uw_row(i, t, s, g, m, k, out)


@nb.njit(**_JIT)
def _uw_serial(t, s, g, m, k, out):  # pragma: no cover - compiled
    for i in range(t.shape[1]):
        _uw_row(i, t, s, g, m, k, out)


@nb.njit(parallel=True, **_JIT)
def _u_threaded(t, s, g, m, k, out):  # pragma: no cover - compiled
    for i in nb.prange(t.shape[1]):
        _u_row(i, t, s, g, m, k, out)


@nb.njit(**_JIT)
def _u_serial(t, s, g, m, k, out):  # pragma: no cover - compiled
    for i in range(t.shape[1]):
        _u_row(i, t, s, g, m, k, out)


def constants(eps: float, mu: float, dtype) -> np.ndarray:
    """eps^2, 1/(8 pi mu), 0, 1 and the kernel's coefficients, in the arrays' precision."""
    return np.array(
        [eps * eps, 1.0 / (8.0 * math.pi * mu), 0.0, 1.0, 2.0, 2.5, 1.75, 0.5, 1.5, 5.25],
        dtype=dtype,
    )


def rs_uw_soa(t, s, g, m, eps: float, mu: float, out) -> None:
    """u and w at targets t (3, n) from forces g, torques m at sources s (3, m) into out (6, n);
    m None for sources of force only (a body's surface), which cost about half as much.

    All arrays float64, or all float32 (then the sums run in float32, ~2x the pairs/s)."""
    kernel = _uw_threaded if _threaded(t, s) else _uw_serial
    kernel(t, s, g, m, constants(eps, mu, out.dtype), out)


def rs_u_soa(t, s, g, m, eps: float, mu: float, out) -> None:
    """Velocity only at targets t (3, n) into out (3, n); precision as :func:`rs_uw_soa`."""
    kernel = _u_threaded if _threaded(t, s) else _u_serial
    kernel(t, s, g, m, constants(eps, mu, out.dtype), out)


def rs_sums(x, g, m, p, eps: float, mu: float, uw, u) -> None:
    """One step's sums: uw (6, N) <- (u, w) at the sources x (3, N) from forces g and torques
    m (3, N); u (3, T) <- u at the tracers p (3, T), skipped when there are none.  Precision
    as :func:`rs_uw_soa`; :class:`flagsim.kernels.stokes_cuda.CudaSums` is its GPU twin."""
    rs_uw_soa(x, x, g, m, eps, mu, uw)
    if p.shape[1]:
        rs_u_soa(p, x, g, m, eps, mu, u)


def soa(a: np.ndarray) -> np.ndarray:
    """(n, 3) -> contiguous float64 (3, n)."""
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64).T)


@nb.njit(cache=True, boundscheck=False, error_model="numpy")
def pair_mobility(dx, dy, dz, eps, mu, out):  # pragma: no cover - compiled
    """out (6, 6) <- the regularized mobility of one pair, x = target - source = (dx, dy, dz).

    (u, w) at the target = out @ (g, m) at the source: the Stokeslet, rotlet and dipole terms
    of the module docstring as a matrix.  It is symmetric under swapping target and source
    with transposition, and positive definite summed over a set of blobs.
    """
    e2 = eps * eps
    r2 = dx * dx + dy * dy + dz * dz
    ir = 1.0 / math.sqrt(r2 + e2)
    ir3 = ir * ir * ir
    ir5 = ir3 * ir * ir
    ir7 = ir5 * ir * ir
    k = 1.0 / (8.0 * math.pi * mu)
    a = (r2 + 2.0 * e2) * ir3 * k
    c = (r2 + 2.5 * e2) * ir5 * k
    d1 = (2.5 * e2 * e2 - 1.75 * e2 * r2 - 0.5 * r2 * r2) * ir7 * k
    d2 = (1.5 * r2 + 5.25 * e2) * ir7 * k
    x = (dx, dy, dz)
    for i in range(3):
        for j in range(3):
            out[i, j] = x[i] * x[j] * ir3 * k
            out[3 + i, 3 + j] = d2 * x[i] * x[j]
        out[i, i] += a
        out[3 + i, 3 + i] += d1
    # m x x = -[x]_x m (rotlet) and g x x = -[x]_x g (w from g): the same block
    for i, j, s in ((0, 1, 1.0), (0, 2, -1.0), (1, 2, 1.0)):
        kk = 3 - i - j  # the third index
        v = s * c * x[kk]  # -c [x]_x has entry (i, j) = c * eps_ijk x_k
        out[i, 3 + j] = v
        out[j, 3 + i] = -v
        out[3 + i, j] = v
        out[3 + j, i] = -v
    for i in range(3):
        out[i, 3 + i] = 0.0
        out[3 + i, i] = 0.0


def dense_mobility(X: np.ndarray, eps: float, mu: float, dofs: int = 6) -> np.ndarray:
    """(dofs N, dofs N) mobility of N blobs at X (N, 3), node-major, :func:`pair_mobility` per
    block (symmetric positive definite): dofs = 6, (u, w) of every node = M @ (g, m) of all;
    dofs = 3, u = M @ g of force-only blobs (the Stokeslet blocks)."""
    return cross_mobility(X, X, eps, mu, dofs)


@nb.njit(cache=True, boundscheck=False, error_model="numpy")
def cross_mobility(T, S, eps, mu, dofs=6):  # pragma: no cover - compiled
    """(dofs n_T, dofs n_S) mobility from blobs at S (n_S, 3) to targets T (n_T, 3),
    node-major, :func:`pair_mobility` per block (the blob's eps is the sources')."""
    M = np.empty((dofs * T.shape[0], dofs * S.shape[0]))
    P = np.empty((6, 6))
    for i in range(T.shape[0]):
        for k in range(S.shape[0]):
            pair_mobility(T[i, 0] - S[k, 0], T[i, 1] - S[k, 1], T[i, 2] - S[k, 2], eps, mu, P)
            M[dofs * i : dofs * i + dofs, dofs * k : dofs * k + dofs] = P[:dofs, :dofs]
    return M
