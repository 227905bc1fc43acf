"""Short-range repulsion between material points of different flagella (paper Sec. II C).

A point pair closer than D_m pushes apart with force density C_s (1 - d/D_m) along the line
joining them.  Pairs are found with a cell list of cell size D_m (:func:`close_pairs`):
points are sorted by cell key and each point scans the 27 cells around its own (nine
searches: three cells along z are consecutive keys), so the cost is O(N log N), not O(N^2),
and memory does not depend on how spread out the scene is.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

_JIT = dict(cache=True, boundscheck=False, error_model="numpy")


@nb.njit(**_JIT)
def boxes_within(X, offsets, reach):  # pragma: no cover - compiled
    """True if the bounding boxes of any two rods (offsets slice X) come within ``reach``."""
    nf = offsets.size - 1
    lo = np.empty((nf, 3))
    hi = np.empty((nf, 3))
    for f in range(nf):
        for c in range(3):
            lo[f, c] = np.inf
            hi[f, c] = -np.inf
        for k in range(offsets[f], offsets[f + 1]):
            for c in range(3):
                v = X[k, c]
                lo[f, c] = min(lo[f, c], v)
                hi[f, c] = max(hi[f, c], v)
    for f in range(nf):
        for h in range(f + 1, nf):
            apart = False
            for c in range(3):
                if lo[f, c] > hi[h, c] + reach or lo[h, c] > hi[f, c] + reach:
                    apart = True
            if not apart:
                return True
    return False


@nb.njit(**_JIT)
def close_pairs(X, owner, dm):  # pragma: no cover - compiled
    """Pairs (P, 2) of points i < j of different flagella closer than ``dm`` (um).

    ``owner`` (N,) is the flagellum of each point.
    """
    n = X.shape[0]
    lo = np.empty(3)
    for c in range(3):
        lo[c] = X[:, c].min()
    dims = np.empty(3, dtype=np.int64)
    for c in range(3):
        dims[c] = int((X[:, c].max() - lo[c]) / dm) + 1
    cell = np.empty((n, 3), dtype=np.int64)
    key = np.empty(n, dtype=np.int64)
    for i in range(n):
        for c in range(3):
            cell[i, c] = int((X[i, c] - lo[c]) / dm)
        key[i] = (cell[i, 0] * dims[1] + cell[i, 1]) * dims[2] + cell[i, 2]
    order = np.argsort(key)
    sorted_key = key[order]
    pairs = np.empty((max(16, n), 2), dtype=np.int64)
    count = 0
    for i in range(n):
        for ax in range(-1, 2):
            cx = cell[i, 0] + ax
            if cx < 0 or cx >= dims[0]:
                continue
            for ay in range(-1, 2):
                cy = cell[i, 1] + ay
                if cy < 0 or cy >= dims[1]:
                    continue
                # the three cells along z are consecutive keys: one search finds them all
                column = (cx * dims[1] + cy) * dims[2]
                k_last = column + min(cell[i, 2] + 1, dims[2] - 1)
                p = np.searchsorted(sorted_key, column + max(cell[i, 2] - 1, 0))
                while p < n and sorted_key[p] <= k_last:
                    j = order[p]
                    p += 1
                    if j <= i or owner[j] == owner[i]:
                        continue
                    dx = X[i, 0] - X[j, 0]
                    dy = X[i, 1] - X[j, 1]
                    dz = X[i, 2] - X[j, 2]
                    d2 = dx * dx + dy * dy + dz * dz
                    if d2 >= dm * dm or d2 == 0.0:
                        continue
                    if count == pairs.shape[0]:
                        grown = np.empty((2 * count, 2), dtype=np.int64)
                        grown[:count] = pairs
                        pairs = grown
                    pairs[count, 0] = i
                    pairs[count, 1] = j
                    count += 1
    return pairs[:count]


@nb.njit(**_JIT)
def _separation(X, i, j):  # pragma: no cover - compiled
    """X_i - X_j and its length."""
    dx = X[i, 0] - X[j, 0]
    dy = X[i, 1] - X[j, 1]
    dz = X[i, 2] - X[j, 2]
    return dx, dy, dz, math.sqrt(dx * dx + dy * dy + dz * dz)


@nb.njit(**_JIT)
def add_repulsion(X, pairs, ds_node, dm, cs, g):  # pragma: no cover - compiled
    """Add each close pair's repulsion (density x ds) to g (N, 3) [g um/s^2].

    The force on a pair uses the mean of their spacings, so it is equal and opposite.
    """
    for p in range(pairs.shape[0]):
        i, j = pairs[p, 0], pairs[p, 1]
        dx, dy, dz, d = _separation(X, i, j)
        f = cs * (1.0 - d / dm) * 0.5 * (ds_node[i] + ds_node[j]) / d
        g[i, 0] += f * dx
        g[i, 1] += f * dy
        g[i, 2] += f * dz
        g[j, 0] -= f * dx
        g[j, 1] -= f * dy
        g[j, 2] -= f * dz
