"""Discrete Kirchhoff rod of Olson, Lim & Cortez, J. Comput. Phys. 238 (2013).

Positions X (N, 3) and triads D (N, 3, 3) live on nodes; D[k, i] is the director
D^{i+1} at node k (so the rows of D[k] are the frame vectors).  Strains, the internal
force F and moment N live on segments (half-nodes) k+1/2, listed by ``seg``: the index of
each segment's first node, so several rods packed into one array are handled by leaving
out the segments that would join them.  Per-segment arrays: ``ds`` (um), bend/twist
moduli ``a`` (S, 3) [g um^3/s^2], shear/stretch moduli ``b`` (S, 3) [g um/s^2] and the
intrinsic strain ``omega0`` (S, 3) [1/um].

The half-node triad is the rotation halfway from D_k to D_{k+1} (half the rotation
vector of D_{k+1} D_k^T), computed from the quaternion of that rotation.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

_JIT = dict(cache=True, boundscheck=False, error_model="numpy")


@nb.njit(**_JIT)
def _half_frame(D, k, k1, out):  # pragma: no cover - compiled
    """out (3, 3) <- triad halfway between D[k] and D[k1]; returns the full turn angle."""
    # Rotation Q = sum_i D^i_{k1} (D^i_k)^T maps the triad at k onto the one at k1.
    q00 = q01 = q02 = q10 = q11 = q12 = q20 = q21 = q22 = 0.0
    for i in range(3):
        a0, a1, a2 = D[k1, i, 0], D[k1, i, 1], D[k1, i, 2]
        b0, b1, b2 = D[k, i, 0], D[k, i, 1], D[k, i, 2]
        q00 += a0 * b0
        q01 += a0 * b1
        q02 += a0 * b2
        q10 += a1 * b0
        q11 += a1 * b1
        q12 += a1 * b2
        q20 += a2 * b0
        q21 += a2 * b1
        q22 += a2 * b2
    cw = 0.5 * math.sqrt(max(1.0 + q00 + q11 + q22, 1e-300))  # cos(theta/2)
    vx = (q21 - q12) / (4.0 * cw)  # sin(theta/2) n
    vy = (q02 - q20) / (4.0 * cw)
    vz = (q10 - q01) / (4.0 * cw)
    # Principal square root of the unit quaternion (cw, v): (1 + cw, v) / |.|
    inv = 1.0 / math.sqrt(2.0 + 2.0 * cw)
    c = (1.0 + cw) * inv
    hx = vx * inv
    hy = vy * inv
    hz = vz * inv
    for i in range(3):
        p0, p1, p2 = D[k, i, 0], D[k, i, 1], D[k, i, 2]
        # p' = p + 2c (h x p) + 2 h x (h x p)
        cx = hy * p2 - hz * p1
        cy = hz * p0 - hx * p2
        cz = hx * p1 - hy * p0
        out[i, 0] = p0 + 2.0 * (c * cx + hy * cz - hz * cy)
        out[i, 1] = p1 + 2.0 * (c * cy + hz * cx - hx * cz)
        out[i, 2] = p2 + 2.0 * (c * cz + hx * cy - hy * cx)
    return 2.0 * math.atan2(math.sqrt(vx * vx + vy * vy + vz * vz), cw)


@nb.njit(**_JIT)
def half_frames(D, seg):  # pragma: no cover - compiled
    """Half-node triads (S, 3, 3) of the segments ``seg``."""
    Dh = np.empty((seg.size, 3, 3))
    for j in range(seg.size):
        _half_frame(D, seg[j], seg[j] + 1, Dh[j])
    return Dh


@nb.njit(**_JIT)
def _segment_strain(X, D, k, h, Dh, om, si):  # pragma: no cover - compiled
    """Strains of segment k+1/2 (1/h = ds) into om (3,) and si (3,); Dh its half triad.

    om_1 = D^2' . D^3, om_2 = D^3' . D^1, om_3 = D^1' . D^2 (primes: forward differences,
    dotted with the half-node triad); si_i = D^i . X' - delta_3i.
    """
    _half_frame(D, k, k + 1, Dh)
    for i in range(3):
        jj = (i + 1) % 3
        kk = (i + 2) % 3
        acc = 0.0
        sacc = 0.0
        for c in range(3):
            acc += (D[k + 1, jj, c] - D[k, jj, c]) * Dh[kk, c]
            sacc += Dh[i, c] * (X[k + 1, c] - X[k, c])
        om[i] = acc * h
        si[i] = sacc * h
    si[2] -= 1.0


@nb.njit(**_JIT)
def strains(X, D, seg, ds, omega, sigma):  # pragma: no cover - compiled
    """Fill the bend/twist strain omega (S, 3) and shear/stretch strain sigma (S, 3)."""
    Dh = np.empty((3, 3))
    for j in range(seg.size):
        _segment_strain(X, D, seg[j], 1.0 / ds[j], Dh, omega[j], sigma[j])


@nb.njit(**_JIT)
def loads(X, D, seg, ds, a, b, omega0, g, m, omega, sigma):  # pragma: no cover - compiled
    """Elastic loads on the fluid at every node: g (N, 3) force, m (N, 3) torque.

    g_k = F_{k+1/2} - F_{k-1/2};  m_k = N_{k+1/2} - N_{k-1/2}
          + 1/2 [(X_{k+1} - X_k) x F_{k+1/2} + (X_k - X_{k-1}) x F_{k-1/2}],
    with F_i = b_i sigma_i and N_i = a_i (omega_i - omega0_i) in the half-node triad, and
    F = N = 0 beyond free ends.  Also fills the strains omega, sigma (S, 3).
    """
    g[:] = 0.0
    m[:] = 0.0
    Dh = np.empty((3, 3))
    F = np.empty(3)
    N = np.empty(3)
    for j in range(seg.size):
        k = seg[j]
        _segment_strain(X, D, k, 1.0 / ds[j], Dh, omega[j], sigma[j])
        F[:] = 0.0
        N[:] = 0.0
        for i in range(3):
            Ni = a[j, i] * (omega[j, i] - omega0[j, i])
            Fi = b[j, i] * sigma[j, i]
            for c in range(3):
                N[c] += Ni * Dh[i, c]
                F[c] += Fi * Dh[i, c]
        ex = X[k + 1, 0] - X[k, 0]
        ey = X[k + 1, 1] - X[k, 1]
        ez = X[k + 1, 2] - X[k, 2]
        cx = 0.5 * (ey * F[2] - ez * F[1])
        cy = 0.5 * (ez * F[0] - ex * F[2])
        cz = 0.5 * (ex * F[1] - ey * F[0])
        for c in range(3):
            g[k, c] += F[c]
            g[k + 1, c] -= F[c]
        m[k, 0] += N[0] + cx
        m[k, 1] += N[1] + cy
        m[k, 2] += N[2] + cz
        m[k + 1, 0] += cx - N[0]
        m[k + 1, 1] += cy - N[1]
        m[k + 1, 2] += cz - N[2]


def energies(omega, sigma, a, b, omega0, ds) -> np.ndarray:
    """Elastic energy of Eq. (11) per segment (S, 4): bend, twist, shear, stretch [g um^2/s^2]."""
    d = omega - omega0
    e = np.empty((omega.shape[0], 4))
    e[:, 0] = 0.5 * ds * (a[:, 0] * d[:, 0] ** 2 + a[:, 1] * d[:, 1] ** 2)
    e[:, 1] = 0.5 * ds * a[:, 2] * d[:, 2] ** 2
    e[:, 2] = 0.5 * ds * (b[:, 0] * sigma[:, 0] ** 2 + b[:, 1] * sigma[:, 1] ** 2)
    e[:, 3] = 0.5 * ds * b[:, 2] * sigma[:, 2] ** 2
    return e


@nb.njit(**_JIT)
def rotate_frames(D, w, dt, out):  # pragma: no cover - compiled
    """out[k] <- D[k] turned rigidly by the rotation vector w[k] dt (Rodrigues).

    Exactly a rotation, so the triads stay orthonormal to round-off.
    """
    for k in range(D.shape[0]):
        ax = w[k, 0] * dt
        ay = w[k, 1] * dt
        az = w[k, 2] * dt
        th2 = ax * ax + ay * ay + az * az
        if th2 < 1e-16:
            # Taylor series: sin(t)/t and (1 - cos t)/t^2 to O(t^4)
            s = 1.0 - th2 / 6.0
            c1 = 0.5 - th2 / 24.0
        else:
            th = math.sqrt(th2)
            s = math.sin(th) / th
            c1 = (1.0 - math.cos(th)) / th2
        for i in range(3):
            p0, p1, p2 = D[k, i, 0], D[k, i, 1], D[k, i, 2]
            cx = ay * p2 - az * p1
            cy = az * p0 - ax * p2
            cz = ax * p1 - ay * p0
            out[k, i, 0] = p0 + s * cx + c1 * (ay * cz - az * cy)
            out[k, i, 1] = p1 + s * cy + c1 * (az * cx - ax * cz)
            out[k, i, 2] = p2 + s * cz + c1 * (ax * cy - ay * cx)


@nb.njit(**_JIT)
def turn_segments(X, dq, offsets, out):  # pragma: no cover - compiled
    """out <- X moved by the increments dq (N, 6) (dX, rotation vector), each segment turned
    exactly where the increments turn it.

    Added node by node, a segment t = X[k+1] - X[k] that turns by theta stretches to
    |t + theta x t| = |t| (1 + |theta x t|^2 / 2 |t|^2): a rod spinning at 100 Hz is stretched
    by (omega h)^2 / 2 a step, 2e-3 at h = 1e-4 s, ten times the strain its free end bears,
    and its stiff stretch answers.  Here each segment is turned exactly (Rodrigues) by the
    mean of its two nodes' rotation increments, plus the rest of its change, dt - theta x t,
    and the rod is rebuilt from its first node outward: the same increments to first order,
    a rigid turn exact.  ``offsets`` (F + 1,) delimit the rods.
    """
    for f in range(offsets.size - 1):
        lo, hi = offsets[f], offsets[f + 1]
        for c in range(3):
            out[lo, c] = X[lo, c] + dq[lo, c]
        for k in range(lo, hi - 1):
            tx, ty, tz = X[k + 1, 0] - X[k, 0], X[k + 1, 1] - X[k, 1], X[k + 1, 2] - X[k, 2]
            ax = 0.5 * (dq[k, 3] + dq[k + 1, 3])
            ay = 0.5 * (dq[k, 4] + dq[k + 1, 4])
            az = 0.5 * (dq[k, 5] + dq[k + 1, 5])
            th2 = ax * ax + ay * ay + az * az
            if th2 < 1e-8:  # Taylor series of sin(t)/t - 1 and (1 - cos t)/t^2
                s1 = -th2 / 6.0 + th2 * th2 / 120.0
                c1 = 0.5 - th2 / 24.0 + th2 * th2 / 720.0
            else:
                th = math.sqrt(th2)
                s1 = math.sin(th) / th - 1.0
                c1 = (1.0 - math.cos(th)) / th2
            cx, cy, cz = ay * tz - az * ty, az * tx - ax * tz, ax * ty - ay * tx
            ccx, ccy, ccz = ay * cz - az * cy, az * cx - ax * cz, ax * cy - ay * cx
            # the increment's own change of the segment, and the turn beyond theta x t
            out[k + 1, 0] = out[k, 0] + tx + dq[k + 1, 0] - dq[k, 0] + s1 * cx + c1 * ccx
            out[k + 1, 1] = out[k, 1] + ty + dq[k + 1, 1] - dq[k, 1] + s1 * cy + c1 * ccy
            out[k + 1, 2] = out[k, 2] + tz + dq[k + 1, 2] - dq[k, 2] + s1 * cz + c1 * ccz


@nb.njit(**_JIT)
def hold_motors(X, D, nodes, position, base, angle):  # pragma: no cover - compiled
    """Motor constraint: X[nodes[i]] = position[i]; D[nodes[i]] = base[i] turned by angle[i].

    The turn is right-handed (CCW) about base D^3: D^1 -> cos D^1 + sin D^2,
    D^2 -> -sin D^1 + cos D^2.
    """
    for i in range(nodes.size):
        k = nodes[i]
        c = math.cos(angle[i])
        s = math.sin(angle[i])
        for j in range(3):
            X[k, j] = position[i, j]
            D[k, 0, j] = c * base[i, 0, j] + s * base[i, 1, j]
            D[k, 1, j] = c * base[i, 1, j] - s * base[i, 0, j]
            D[k, 2, j] = base[i, 2, j]


@nb.njit(**_JIT)
def _nudge(X, D, k, dof, h):  # pragma: no cover - compiled
    """Move node k by h along lab axis dof (0-2), or turn its triad by h about axis dof - 3."""
    if dof < 3:
        X[k, dof] += h
        return
    c = dof - 3
    cs, sn = math.cos(h), math.sin(h)
    p, q = (c + 1) % 3, (c + 2) % 3
    for i in range(3):
        vp, vq = D[k, i, p], D[k, i, q]
        D[k, i, p] = cs * vp - sn * vq
        D[k, i, q] = sn * vp + cs * vq


@nb.njit(**_JIT)
def load_jacobian(X, D, seg, ds, a, b, omega0, hx, ht):  # pragma: no cover - compiled
    """Jacobian of :func:`loads`: J (N, 3, 6, 6), J[k, c] = d(g, m)_k / d(X, theta)_{k+c-1}.

    theta is the rotation vector (lab frame) turning a node's triad, as in
    :func:`rotate_frames`.  A node's loads depend only on itself and its two neighbours, so
    nodes three apart are perturbed together (three colours x six unknowns x two signs:
    36 load evaluations); central differences of step hx (um) and ht (rad).  Blocks that
    would reach past a rod's end, or into another rod packed beside it, come out zero.
    """
    n = X.shape[0]
    nseg = seg.size
    J = np.zeros((n, 3, 6, 6))
    Xp = X.copy()
    Dp = D.copy()
    gp, mp = np.empty((n, 3)), np.empty((n, 3))
    gm, mm = np.empty((n, 3)), np.empty((n, 3))
    om, si = np.empty((nseg, 3)), np.empty((nseg, 3))
    for colour in range(3):
        for dof in range(6):
            h = hx if dof < 3 else ht
            for k in range(colour, n, 3):
                _nudge(Xp, Dp, k, dof, h)
            loads(Xp, Dp, seg, ds, a, b, omega0, gp, mp, om, si)
            for k in range(colour, n, 3):
                Xp[k] = X[k]
                Dp[k] = D[k]
                _nudge(Xp, Dp, k, dof, -h)
            loads(Xp, Dp, seg, ds, a, b, omega0, gm, mm, om, si)
            for k in range(colour, n, 3):
                Xp[k] = X[k]
                Dp[k] = D[k]
                for r in range(max(k - 1, 0), min(k + 2, n)):
                    c = k - r + 1
                    for i in range(3):
                        J[r, c, i, dof] = (gp[r, i] - gm[r, i]) / (2.0 * h)
                        J[r, c, 3 + i, dof] = (mp[r, i] - mm[r, i]) / (2.0 * h)
    return J


@nb.njit(**_JIT)
def corotate(D, D_ref, v, back):  # pragma: no cover - compiled
    """Turn each node's pair of vectors v (N, 6) by R_k = D_k^T D_ref_k, or by R_k^T if back.

    R_k is the rotation that took the node's triad from D_ref to D (rows are directors)."""
    out = np.empty_like(v)
    R = np.empty((3, 3))
    for k in range(D.shape[0]):
        for i in range(3):
            for l in range(3):
                acc = 0.0
                for j in range(3):
                    acc += D[k, j, i] * D_ref[k, j, l]
                R[i, l] = acc
        for half in range(2):
            o = 3 * half
            for i in range(3):
                acc = 0.0
                for j in range(3):
                    acc += (R[j, i] if back else R[i, j]) * v[k, o + j]
                out[k, o + i] = acc
    return out
