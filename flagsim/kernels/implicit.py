"""The sparse matrix of the linearly implicit step, A = I - h M_c J (pure Numba on arrays).

M_c is the regularized mobility (slip on its diagonal) kept only within clusters: disjoint
sets of nodes (blocks of consecutive nodes of one rod, merged with the blocks of other rods
that come near them).  Principal submatrices of a positive definite matrix are positive
definite, so M_c is too, which is what keeps the step stable (a band or a distance cut-off of
M is indefinite).  J is the load Jacobian: block-tridiagonal along each rod
(:func:`flagsim.kernels.rod.load_jacobian`) plus "extra" 6 x 6 blocks between nodes of
different rods (contact pairs within one cluster).  Unknowns are ordered node by node as
(dX: 3, dtheta: 3); the matrix comes out in CSR form.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from flagsim.kernels.stokes import pair_mobility

_JIT = dict(cache=True, boundscheck=False, error_model="numpy")


@nb.njit(**_JIT)
def _column_nodes(members, lo, hi, n, owner, xstart, xcol, seen):  # pragma: no cover
    """Sorted nodes that the rows of cluster members[lo:hi] reach through J."""
    out = []
    for a in range(lo, hi):
        k = members[a]
        for c in range(3):
            j = k + c - 1
            if 0 <= j < n and owner[j] == owner[k] and not seen[j]:
                seen[j] = True
                out.append(j)
        for e in range(xstart[k], xstart[k + 1]):
            if not seen[xcol[e]]:
                seen[xcol[e]] = True
                out.append(xcol[e])
    cols = np.array(out, dtype=np.int64)
    seen[cols] = False
    return np.sort(cols)


@nb.njit(**_JIT)
def implicit_csr(
    X, members, cstart, owner, J, xstart, xcol, xblock, slip, held, h, eps, mu
):  # pragma: no cover - compiled
    """A = I - h M_c J in CSR form (indptr, indices, data), columns sorted, no duplicates.

    Cluster q holds nodes members[cstart[q]:cstart[q + 1]].  J (N, 3, 6, 6): J[k, c] is
    d(g, m)_k / d(X, theta)_{k+c-1}; extras: for row node k, entries xstart[k]:xstart[k + 1]
    of xcol (column node) and xblock (6, 6).  slip (N,) um/(s g um s-2); rows of ``held``
    nodes are the identity (their increment is prescribed).
    """
    n = X.shape[0]
    nq = cstart.size - 1
    seen = np.zeros(n, dtype=np.bool_)
    width = np.zeros(n, dtype=np.int64)  # column nodes of each node's rows
    for q in range(nq):
        m = _column_nodes(members, cstart[q], cstart[q + 1], n, owner, xstart, xcol, seen).size
        for a in range(cstart[q], cstart[q + 1]):
            width[members[a]] = 1 if held[members[a]] else m
    indptr = np.zeros(6 * n + 1, dtype=np.int64)
    for i in range(n):
        for r in range(6):
            indptr[6 * i + r + 1] = indptr[6 * i + r] + (1 if held[i] else 6 * width[i])
    indices = np.empty(indptr[-1], dtype=np.int64)
    data = np.zeros(indptr[-1])
    P = np.empty((6, 6))
    for q in range(nq):
        lo, nc = cstart[q], cstart[q + 1] - cstart[q]
        cols = _column_nodes(members, lo, lo + nc, n, owner, xstart, xcol, seen)
        where = np.full(n, -1, dtype=np.int64)  # small scenes: cheap next to the products
        where[cols] = np.arange(cols.size)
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
            if held[i]:
                for r in range(6):
                    indices[indptr[6 * i + r]] = 6 * i + r
                    data[indptr[6 * i + r]] = 1.0
                continue
            row = np.zeros((6, 6 * cols.size))  # -h (M J) for this node's six rows
            for b in range(nc):
                k = members[lo + b]
                for c in range(3 + xstart[k + 1] - xstart[k]):
                    if c < 3:
                        j = k + c - 1
                        if not (0 <= j < n and owner[j] == owner[k]):
                            continue
                        blk = J[k, c]
                    else:
                        j = xcol[xstart[k] + c - 3]
                        blk = xblock[xstart[k] + c - 3]
                    col0 = 6 * where[j]
                    for r in range(6):
                        for t in range(6):
                            mrt = -h * M[6 * a + r, 6 * b + t]
                            for s in range(6):
                                row[r, col0 + s] += mrt * blk[t, s]
            for r in range(6):
                row[r, 6 * where[i] + r] += 1.0
                p = indptr[6 * i + r]
                for cj in range(cols.size):
                    for s in range(6):
                        indices[p] = 6 * cols[cj] + s
                        data[p] = row[r, 6 * cj + s]
                        p += 1
    return indptr, indices, data


@nb.njit(**_JIT)
def split_clusters(indptr, indices, data, cluster, local, bstart):  # pragma: no cover
    """A (CSR) split into its clusters' dense diagonal blocks and what couples them.

    ``cluster`` and ``local`` (6N,) give each unknown's cluster and its place in that
    cluster's block, of n_q = bstart[q + 1] - bstart[q] unknowns.  Returns the flat
    ``blocks`` (block q, n_q x n_q row-major, at blocks[offset[q]:offset[q + 1]]),
    ``offset``, and the entries between clusters (row in one, column in another) as COO
    rows, cols, vals.
    """
    nq = bstart.size - 1
    offset = np.zeros(nq + 1, dtype=np.int64)
    for q in range(nq):
        size = bstart[q + 1] - bstart[q]
        offset[q + 1] = offset[q] + size * size
    blocks = np.zeros(offset[-1], dtype=data.dtype)
    between = 0
    for i in range(indptr.size - 1):
        for p in range(indptr[i], indptr[i + 1]):
            if cluster[indices[p]] != cluster[i]:
                between += 1
    rows = np.empty(between, dtype=np.int64)
    cols = np.empty(between, dtype=np.int64)
    vals = np.empty(between, dtype=data.dtype)
    e = 0
    for i in range(indptr.size - 1):
        q = cluster[i]
        size = bstart[q + 1] - bstart[q]
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if cluster[j] == q:
                blocks[offset[q] + local[i] * size + local[j]] = data[p]
            else:
                rows[e], cols[e], vals[e] = i, j, data[p]
                e += 1
    return blocks, offset, rows, cols, vals


@nb.njit(parallel=True, **_JIT)
def cluster_solve(lu, lu_start, piv, bstart, dofs, b, out):  # pragma: no cover - compiled
    """out[dofs of q] = B_q^-1 b[dofs of q] for every cluster q, from LAPACK's getrf of
    each B_q: ``lu`` the packed factors (block q row-major at lu[lu_start[q]:], n_q x n_q,
    n_q = bstart[q + 1] - bstart[q]), ``piv`` its row interchanges (0-based, at
    piv[bstart[q]:]), ``dofs`` the unknowns of the clusters in order.  Sums in float64
    whatever the factors' precision."""
    for q in nb.prange(bstart.size - 1):
        n, lo, base = bstart[q + 1] - bstart[q], bstart[q], lu_start[q]
        x = np.empty(n)
        for i in range(n):
            x[i] = b[dofs[lo + i]]
        for i in range(n):
            p = piv[lo + i]
            if p != i:
                x[i], x[p] = x[p], x[i]
        for i in range(n):
            s = x[i]
            row = base + i * n
            for j in range(i):
                s -= lu[row + j] * x[j]
            x[i] = s
        for i in range(n - 1, -1, -1):
            s = x[i]
            row = base + i * n
            for j in range(i + 1, n):
                s -= lu[row + j] * x[j]
            x[i] = s / lu[row + i]
        for i in range(n):
            out[dofs[lo + i]] = x[i]


@nb.njit(parallel=True, **_JIT)
def cluster_correct(z, z_start, zcols, zcol_start, bstart, dofs, w, out):  # pragma: no cover
    """out[dofs of q] -= Z_q w[zcols of q] for every cluster q: Z_q (n_q x m_q, row-major at
    z[z_start[q]:]) the cluster's part of the Woodbury columns, zcols[zcol_start[q]:
    zcol_start[q + 1]] which of w they multiply."""
    for q in nb.prange(bstart.size - 1):
        n, lo = bstart[q + 1] - bstart[q], bstart[q]
        c0, m = zcol_start[q], zcol_start[q + 1] - zcol_start[q]
        if m == 0:
            continue
        for i in range(n):
            s = 0.0
            row = z_start[q] + i * m
            for k in range(m):
                s += z[row + k] * w[zcols[c0 + k]]
            out[dofs[lo + i]] -= s
