"""Scalar fused multiply-add throughput over all threads (12 independent chains each).

x86 cores retire two scalar FMAs per cycle, so this gives the clock; the float64 vector
peak is that times the SIMD lanes per FMA pipe (2 on AMD Zen 1's 128-bit units, 4 with
full 256-bit AVX2 units)."""

from __future__ import annotations

import numba
import numpy as np
from _timing import median_time


@numba.njit(parallel=True, fastmath=True, cache=True)
def _fma_chains(a, n):  # pragma: no cover - compiled
    out = np.empty(a.shape[0])
    for t in numba.prange(a.shape[0]):
        x0, x1, x2, x3, x4, x5 = a[t, 0], a[t, 1], a[t, 2], a[t, 3], a[t, 4], a[t, 5]
        x6, x7, x8, x9, x10, x11 = a[t, 6], a[t, 7], a[t, 8], a[t, 9], a[t, 10], a[t, 11]
        b, c = 0.999999, 1e-9
        for _ in range(n):
            x0 = x0 * b + c
            x1 = x1 * b + c
            x2 = x2 * b + c
            x3 = x3 * b + c
            x4 = x4 * b + c
            x5 = x5 * b + c
            x6 = x6 * b + c
            x7 = x7 * b + c
            x8 = x8 * b + c
            x9 = x9 * b + c
            x10 = x10 * b + c
            x11 = x11 * b + c
        out[t] = x0 + x1 + x2 + x3 + x4 + x5 + x6 + x7 + x8 + x9 + x10 + x11
    return out


def add_arguments(p) -> None:
    p.add_argument("--repeats", type=int, default=5)


def run(repeats: int = 5):
    a = np.random.default_rng(0).random((64, 12))
    n = 1_000_000
    t = median_time(lambda: _fma_chains(a, n), repeats)
    fma_per_s = 64 * 12 * n / t
    return [
        {
            "scalar_fma_per_s": fma_per_s,
            "clock_GHz_if_2_fma_per_cycle": fma_per_s / 2 / numba.get_num_threads() / 1e9,
        }
    ]
