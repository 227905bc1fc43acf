"""The sparse matrix of the linearly implicit step, A = I - h M_c J (pure Numba on arrays).

M_c is the regularized mobility (slip on its diagonal) kept only within clusters: disjoint
sets of nodes (blocks of consecutive nodes of one rod, merged with the blocks of other rods
that come near them).  Principal submatrices of a positive definite matrix are positive
definite, so M_c is too, which is what keeps the step stable (a band or a distance cut-off of
M is indefinite).  J is the load Jacobian: block-tridiagonal along each rod
(:func:`flagsim.kernels.rod.load_jacobian`) plus "extra" 6 x 6 blocks between nodes of
different rods (contact pairs within one cluster).  Unknowns are ordered node by node as
(dX: 3, dtheta: 3); the matrix comes out as COO triplets (duplicates to be summed).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from flagsim.kernels.stokes import pair_mobility

_JIT = dict(cache=True, boundscheck=False, error_model="numpy")


@nb.njit(**_JIT)
def _row_neighbours(k, n, owner, xstart):  # pragma: no cover - compiled
    """Number of column nodes row k of J reaches: its rod neighbours and its extras."""
    count = xstart[k + 1] - xstart[k]
    for c in range(3):
        j = k + c - 1
        if 0 <= j < n and owner[j] == owner[k]:
            count += 1
    return count


@nb.njit(**_JIT)
def implicit_coo(
    X, members, cstart, owner, J, xstart, xcol, xblock, slip, held, h, eps, mu
):  # pragma: no cover - compiled
    """COO (rows, cols, values) of A = I - h M_c J.

    Cluster q holds nodes members[cstart[q]:cstart[q + 1]].  J (N, 3, 6, 6): J[k, c] is
    d(g, m)_k / d(X, theta)_{k+c-1}; extras: for row node k, entries xstart[k]:xstart[k + 1]
    of xcol (column node) and xblock (6, 6).  slip (N,) um/(s g um s-2); rows of ``held``
    nodes are the identity (their increment is prescribed).
    """
    n = X.shape[0]
    count = 0
    for q in range(cstart.size - 1):
        reach = 0
        for a in range(cstart[q], cstart[q + 1]):
            reach += _row_neighbours(members[a], n, owner, xstart)
        for a in range(cstart[q], cstart[q + 1]):
            count += 6 if held[members[a]] else 6 + 36 * reach
    rows = np.empty(count, dtype=np.int64)
    cols = np.empty(count, dtype=np.int64)
    vals = np.empty(count)
    p = 0
    P = np.empty((6, 6))
    tmp = np.empty((6, 6))
    for q in range(cstart.size - 1):
        lo, nc = cstart[q], cstart[q + 1] - cstart[q]
        M = np.empty((6 * nc, 6 * nc))
        for a in range(nc):
            ia = members[lo + a]
            for b in range(nc):
                ib = members[lo + b]
                pair_mobility(
                    X[ia, 0] - X[ib, 0], X[ia, 1] - X[ib, 1], X[ia, 2] - X[ib, 2], eps, mu, P
                )
                M[6 * a : 6 * a + 6, 6 * b : 6 * b + 6] = P
            for r in range(3):
                M[6 * a + r, 6 * a + r] += slip[ia]
        for a in range(nc):
            i = members[lo + a]
            for r in range(6):
                rows[p] = cols[p] = 6 * i + r
                vals[p] = 1.0
                p += 1
            if held[i]:
                continue
            for b in range(nc):
                k = members[lo + b]
                Mab = M[6 * a : 6 * a + 6, 6 * b : 6 * b + 6]
                for c in range(3 + xstart[k + 1] - xstart[k]):
                    if c < 3:
                        j = k + c - 1
                        if not (0 <= j < n and owner[j] == owner[k]):
                            continue
                        blk = J[k, c]
                    else:
                        e = xstart[k] + c - 3
                        j = xcol[e]
                        blk = xblock[e]
                    for r in range(6):
                        for s in range(6):
                            acc = 0.0
                            for t in range(6):
                                acc += Mab[r, t] * blk[t, s]
                            tmp[r, s] = acc
                    for r in range(6):
                        for s in range(6):
                            rows[p] = 6 * i + r
                            cols[p] = 6 * j + s
                            vals[p] = -h * tmp[r, s]
                            p += 1
    return rows[:p], cols[:p], vals[:p]
