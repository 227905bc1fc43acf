"""The matrix of the linearly implicit step, A = I - h M_c J, and its solves (pure Numba).

M_c is the regularized mobility (slip on its diagonal) kept only within clusters: disjoint
sets of nodes (blocks of consecutive nodes of one rod, merged with the blocks of other rods
that come near them).  Principal submatrices of a positive definite matrix are positive
definite, so M_c is too, which is what keeps the step stable (a band or a distance cut-off of
M is indefinite).  J is the rods' load Jacobian, block-tridiagonal along each rod
(:func:`flagsim.kernels.rod.load_jacobian`); the contacts' stiffness is added apart, as
low-rank terms (flagsim.dynamics.operator.ContactBasis), whose columns
:func:`contact_columns` gives.  Unknowns are ordered node by node as
(dX: 3, dtheta: 3).  A is block diagonal by cluster but for the rod's elastic coupling
across a cluster's ends: :func:`cluster_blocks` writes the dense blocks for LAPACK and the
coupling apart, :func:`cluster_solve` and :func:`cluster_correct` solve with the factors.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from flagsim.kernels.stokes import pair_mobility

_JIT = dict(cache=True, boundscheck=False, error_model="numpy")


@nb.njit(**_JIT)
def source_mobility(x0, x1, x2, k, src, mu, P):  # pragma: no cover - compiled
    """P (6, 6) <- the mobility from node k's load (g, m) to (u, w) at (x0, x1, x2).

    ``src`` (N, 7): where each node's load enters the fluid, its blob (um), and an arm (um):
    a node's own position, eps and 0, or for a motor node whose reaction a cell body carries,
    the body's centre, its radius and the node's offset from it (the load moves there with
    its moment, m + arm x g)."""
    pair_mobility(x0 - src[k, 0], x1 - src[k, 1], x2 - src[k, 2], src[k, 3], mu, P)
    a0, a1, a2 = src[k, 4], src[k, 5], src[k, 6]
    if a0 != 0.0 or a1 != 0.0 or a2 != 0.0:
        for r in range(6):  # the force columns gain P_m [arm]_x
            p0, p1, p2 = P[r, 3], P[r, 4], P[r, 5]
            P[r, 0] += p1 * a2 - p2 * a1
            P[r, 1] += p2 * a0 - p0 * a2
            P[r, 2] += p0 * a1 - p1 * a0


@nb.njit(**_JIT)
def _column_nodes(members, lo, hi, n, owner, seen):  # pragma: no cover - compiled
    """Sorted nodes that the rows of cluster members[lo:hi] reach through J."""
    out = []
    for a in range(lo, hi):
        k = members[a]
        for c in range(3):
            j = k + c - 1
            if 0 <= j < n and owner[j] == owner[k] and not seen[j]:
                seen[j] = True
                out.append(j)
    cols = np.array(out, dtype=np.int64)
    seen[cols] = False
    return np.sort(cols)


@nb.njit(parallel=True, **_JIT)
def cluster_blocks(
    X, members, cstart, owner, J, slip, held, h, src, mu, offset, blocks, work
):  # pragma: no cover - compiled
    """A = I - h M_c J by cluster: each cluster's diagonal block dense, what couples them COO.

    Cluster q holds nodes members[cstart[q]:cstart[q + 1]], its block (n_q = 6 x its nodes
    unknowns, in that order) is written column-major (LAPACK's order, factored in place)
    into ``blocks`` at offset[q], in the precision of ``blocks``.  J (N, 3, 6, 6): J[k, c]
    is d(g, m)_k / d(X, theta)_{k+c-1}.  slip (N,) um/(s g um s-2);
    rows of ``held`` nodes are the identity (their increment is prescribed); ``src`` where
    each node's load enters the fluid (:func:`source_mobility`).  Returns the
    entries whose row and column lie in different clusters (the rod's elastic coupling
    across a cluster's ends) as rows, cols, vals (float64).  ``work``: float64 scratch of
    at least (6 x the largest cluster's nodes)^2, kept by the caller (a fresh array of 75 MB
    pays its page faults on every call).

    Column by column: the cluster's M_c is written first, column-major (held rows zero);
    a column node meets J only through itself and its two rod neighbours, so its six
    columns of A are vector updates by a few columns of M_c
    (:func:`_add_columns`), written to the block contiguously, the column nodes shared
    among the threads.  Row by row, each entry of M_c met three 6 x 6 blocks of J in short
    loops and was scattered with a stride of the block's size.  (Tiles of column nodes as
    small BLAS products were no faster with one thread and slower with two.)
    """
    n = X.shape[0]
    nq = cstart.size - 1
    cluster = np.empty(n, dtype=np.int64)
    place = np.empty(n, dtype=np.int64)  # a node's place in its cluster
    for q in range(nq):
        for a in range(cstart[q], cstart[q + 1]):
            cluster[members[a]] = q
            place[members[a]] = a - cstart[q]
    seen = np.zeros(n, dtype=np.bool_)
    outside_of = []
    coo = np.zeros(nq + 1, dtype=np.int64)  # each cluster's first coupling entry
    free = np.zeros(nq, dtype=np.int64)  # its rows not held
    biggest = 0
    for q in range(nq):
        cols = _column_nodes(members, cstart[q], cstart[q + 1], n, owner, seen)
        outside = cols[cluster[cols] != q]
        outside_of.append(outside)
        for a in range(cstart[q], cstart[q + 1]):
            free[q] += not held[members[a]]
        coo[q + 1] = coo[q] + 36 * free[q] * outside.size
        biggest = max(biggest, cstart[q + 1] - cstart[q])
    rows = np.empty(coo[-1], dtype=np.int64)
    cols_out = np.empty(coo[-1], dtype=np.int64)
    vals = np.empty(coo[-1])
    M = work[: (6 * biggest) ** 2]  # one cluster's M_c, column-major
    for q in range(nq):
        lo, nc = cstart[q], cstart[q + 1] - cstart[q]
        size, base, outside = 6 * nc, offset[q], outside_of[q]
        for b in nb.prange(nc):
            k = members[lo + b]
            P = np.empty((6, 6))
            for a in range(nc):
                i = members[lo + a]
                if held[i]:
                    P[:] = 0.0
                else:
                    source_mobility(X[i, 0], X[i, 1], X[i, 2], k, src, mu, P)
                    if a == b:
                        for r in range(3):
                            P[r, r] += slip[i]
                for s in range(6):
                    col = (6 * b + s) * size + 6 * a
                    for r in range(6):
                        M[col + r] = P[r, s]
        # column node j meets J only through itself and its two rod neighbours: its six
        # columns of A are a few columns of M_c times their blocks
        for ch in nb.prange(_CHUNKS):
            col = np.empty((6, size))
            for c in range(ch, nc + outside.size, _CHUNKS):
                j = members[lo + c] if c < nc else outside[c - nc]
                col[:] = 0.0
                for d in range(-1, 2):  # k = j + d, whose J[k, 1 - d] reaches j
                    k = j + d
                    if 0 <= k < n and owner[k] == owner[j] and cluster[k] == q:
                        _add_columns(M, size, place[k], J[k, 1 - d], h, col)
                if c < nc:
                    for t in range(6):
                        col[t, 6 * c + t] += 1.0
                    at = base + 6 * c * size
                    blocks[at : at + 6 * size] = col.ravel()
                    continue
                e = coo[q] + 36 * free[q] * (c - nc)  # a rod neighbour outside the cluster
                for a in range(nc):
                    if held[members[lo + a]]:
                        continue
                    for r in range(6):
                        for t in range(6):
                            rows[e], cols_out[e] = 6 * members[lo + a] + r, 6 * j + t
                            vals[e] = col[t, 6 * a + r]
                            e += 1
    return rows, cols_out, vals


_CHUNKS = 64  # of a cluster's column nodes, for the threads, each with one column buffer
_ROWS = 256  # rows of M_c and A that _add_columns keeps in L1 across a block's entries


@nb.njit(**_JIT)
def _add_columns(M, size, pk, blk, h, col):  # pragma: no cover - compiled
    """col[t] -= h sum_s M[:, 6 pk + s] blk[s, t]: node k's load Jacobian block ``blk`` (6,
    6) times the cluster's M_c (column-major, ``size`` rows) into six columns of A, ``_ROWS``
    rows at a time, so that the six columns of M_c and of A stay in L1 over blk's entries."""
    for r0 in range(0, size, _ROWS):
        r1 = min(r0 + _ROWS, size)
        for t in range(6):
            out = col[t, r0:r1]
            for s in range(6):
                coef = -h * blk[s, t]
                if coef != 0.0:
                    m = M[(6 * pk + s) * size + r0 : (6 * pk + s) * size + r1]
                    for r in range(r1 - r0):
                        out[r] += coef * m[r]


@nb.njit(**_JIT)
def contact_columns(
    X, members, cstart, near, held, slip, nodes, dirs, hk, src, mu, U
):  # pragma: no cover - compiled
    """U[:, q] += hk[q] (M_near + slip) w_q for contact terms q: w_q the unit forces dirs[q, p]
    (3,) on nodes[q, p] (p = 0, 1; -1 for none), M_near the mobility to the nodes of the
    clusters near[q] (-1 for none; cluster c is members[cstart[c]:cstart[c + 1]]; ``src``
    as :func:`source_mobility`), rows of ``held`` nodes left zero."""
    P = np.empty((6, 6))
    for q in range(nodes.shape[0]):
        for p in range(2):
            k = nodes[q, p]
            if k < 0:
                continue
            for c in near[q]:
                if c < 0:
                    continue
                for m in range(cstart[c], cstart[c + 1]):
                    a = members[m]
                    if held[a]:
                        continue
                    source_mobility(X[a, 0], X[a, 1], X[a, 2], k, src, mu, P)
                    for r in range(6):
                        acc = 0.0
                        for s in range(3):
                            acc += P[r, s] * dirs[q, p, s]
                        U[6 * a + r, q] += hk[q] * acc
            for s in range(3):
                U[6 * k + s, q] += hk[q] * slip[k] * dirs[q, p, s]


@nb.njit(parallel=True, **_JIT)
def cluster_solve(lu, lu_start, piv, bstart, dofs, skip, b, out):  # pragma: no cover
    """out[dofs of q] = B_q^-1 b[dofs of q] for every cluster q not ``skip``-ped, for the
    columns of b and out (6N, k), from LAPACK's getrf of each B_q: ``lu`` the packed
    factors (block q column-major at lu[lu_start[q]:], n_q x n_q, n_q = bstart[q + 1] -
    bstart[q]), ``piv`` its row interchanges (0-based, at piv[bstart[q]:]), ``dofs`` the
    unknowns of the clusters in order.  The k right-hand sides together, each factor column
    read once for all of them.  Sums in float64 whatever the factors' precision."""
    k = b.shape[1]
    for q in nb.prange(bstart.size - 1):
        if skip[q]:
            continue
        n, lo, base = bstart[q + 1] - bstart[q], bstart[q], lu_start[q]
        # right-hand side c at x[c * m:][:n], for contiguous sweeps; m > n so that the k of
        # them do not fall on the same cache sets (rows a multiple of 4 kB apart share them)
        m = n + 24
        x = np.empty(k * m)
        for i in range(n):
            for c in range(k):
                x[c * m + i] = b[dofs[lo + i], c]
        if not x.any():  # a contact's column reaches a few clusters: the rest solve to 0
            for i in range(n):
                out[dofs[lo + i]] = 0.0
            continue
        for i in range(n):
            p = piv[lo + i]
            if p != i:
                for c in range(k):
                    x[c * m + i], x[c * m + p] = x[c * m + p], x[c * m + i]
        _substitute(lu, base, n, x, m, k)
        for i in range(n):
            for c in range(k):
                out[dofs[lo + i], c] = x[c * m + i]


_CHUNK = 512  # rows of x swept together: k rows of them stay in L1 over a tile of columns
_TILE = 16  # factor columns per tile


@nb.njit(**_JIT)
def _substitute(lu, base, n, x, m, k):  # pragma: no cover - compiled
    """Each of the k vectors x[c * m:][:n] <- U^-1 L^-1 it, the factors column-major at
    lu[base:].

    Blocked, as a triangular solve with a few right-hand sides is best done: the triangle of
    a tile of ``_TILE`` columns is solved first, then the rows below (above, for U) are
    updated by the whole tile, chunk by chunk, so that each chunk of x stays in L1 while the
    tile's columns pass over it and each factor entry is read once for all k vectors (a big
    cluster's factors do not fit in cache: the sweep is memory-bound).  The inner loops run
    over contiguous slices, which Numba vectorizes."""
    for j0 in range(0, n, _TILE):  # L y = x, unit diagonal
        j1 = min(j0 + _TILE, n)
        for j in range(j0, j1):  # the tile's own triangle
            for c in range(k):
                xj = x[c * m + j]
                for i in range(j + 1, j1):
                    x[c * m + i] -= lu[base + j * n + i] * xj
        _tile_update(lu, base, n, x, m, k, j0, j1, j1, n)  # the rows below it
    for j1 in range(n, 0, -_TILE):  # U z = y
        j0 = max(j1 - _TILE, 0)
        for j in range(j1 - 1, j0 - 1, -1):
            d = lu[base + j * n + j]
            for c in range(k):
                x[c * m + j] /= d
                xj = x[c * m + j]
                for i in range(j0, j):
                    x[c * m + i] -= lu[base + j * n + i] * xj
        _tile_update(lu, base, n, x, m, k, j0, j1, 0, j0)  # the rows above it


@nb.njit(**_JIT)
def _tile_update(lu, base, n, x, m, k, j0, j1, lo, hi):  # pragma: no cover - compiled
    """x[c * m + i] -= lu[i, j] x[c * m + j] for the tile's columns j0 <= j < j1 and rows
    lo <= i < hi, chunk by chunk (the factors column-major at lu[base:])."""
    for i0 in range(lo, hi, _CHUNK):
        i1 = min(i0 + _CHUNK, hi)
        for j in range(j0, j1):
            seg = lu[base + j * n + i0 : base + j * n + i1]
            for c in range(k):
                xj, rows = x[c * m + j], x[c * m + i0 : c * m + i1]
                for i in range(seg.size):
                    rows[i] -= seg[i] * xj


@nb.njit(parallel=True, **_JIT)
def cluster_correct(z, z_start, zcols, zcol_start, bstart, dofs, w, out):  # pragma: no cover
    """out[dofs of q] -= Z_q w[zcols of q] for every cluster q and each column of w (m, k)
    and out (6N, k): Z_q (n_q x m_q, row-major at z[z_start[q]:]) the cluster's part of the
    Woodbury columns, zcols[zcol_start[q]:zcol_start[q + 1]] which rows of w they multiply."""
    k = w.shape[1]
    for q in nb.prange(bstart.size - 1):
        n, lo = bstart[q + 1] - bstart[q], bstart[q]
        c0, m = zcol_start[q], zcol_start[q + 1] - zcol_start[q]
        if m == 0:
            continue
        for i in range(n):  # contiguous over the k columns: a contact basis has hundreds
            row, o = z_start[q] + i * m, out[dofs[lo + i]]
            for e in range(m):
                a, we = z[row + e], w[zcols[c0 + e]]
                for c in range(k):
                    o[c] -= a * we[c]


@nb.njit(**_JIT)
def term_products(S, idx, val, out):  # pragma: no cover - compiled
    """out[t, s] = sum_e,f val[t, e] S[idx[t, e], idx[s, f]] val[s, f], i.e. G^T S G for
    terms of six entries each (G[idx[t, e], t] = val[t, e]) without forming G: a bundle's
    T ~ 200 terms on a basis of ~1000 dofs, where gathering the T x T block's rows and
    columns out of S costs ten times as much."""
    T = idx.shape[0]
    for t in range(T):
        for s in range(T):
            acc = 0.0
            for e in range(6):
                a = val[t, e]
                if a != 0.0:
                    r = idx[t, e]
                    for f in range(6):
                        acc += a * S[r, idx[s, f]] * val[s, f]
            out[t, s] = acc
