"""The regularized Stokes sums of :mod:`flagsim.kernels.stokes` on an NVIDIA GPU.

One thread per target; the sources pass through shared memory in tiles of ``TILE``, each
thread of a block loading one source of the tile, so every source is read from global
memory once per block instead of once per target.  The pair formula is the CPU kernel's
(:func:`flagsim.kernels.stokes.uw_pair`, compiled here as a device function), in the
precision of the arrays (float64 or float32).

Importing this module needs ``numba.cuda`` (numba's own, or the ``numba-cuda`` package of
``pip install -e '.[cuda]'``) but no GPU: under numba's CUDA simulator
(``NUMBA_ENABLE_CUDASIM=1``) the same kernels run as Python on the CPU, which is how the
test suite checks them.
"""

from __future__ import annotations

from functools import cache

import numba as nb
import numpy as np
from numba import cuda

from flagsim.kernels.stokes import constants, pair_coefficients, u_pair, uw_pair

TILE = 128  # threads per block = sources per shared-memory tile

_uw_pair = cuda.jit(device=True)(uw_pair)
_u_pair = cuda.jit(device=True)(u_pair)
_coefficients = cuda.jit(device=True)(pair_coefficients)


def _kernel(pair, width: int, real):
    """A kernel out[:width, i] <- the sum over the sources of ``pair`` at target i, for
    arrays of numba type ``real``; ``pair`` a device function returning ``width`` values."""

    @cuda.jit
    def kernel(t, s, g, m, k, out):  # pragma: no cover - compiled
        tile = cuda.shared.array((9, TILE), real)
        i = cuda.grid(1)
        c = _coefficients(k)
        mine = i < t.shape[1]  # threads past the last target still load their tile column
        xi = t[0, i] if mine else k[2]
        yi = t[1, i] if mine else k[2]
        zi = t[2, i] if mine else k[2]
        acc = cuda.local.array(width, real)
        for a in range(width):
            acc[a] = k[2]
        for start in range(0, s.shape[1], TILE):
            _load(tile, s, g, m, start, cuda.threadIdx.x)
            cuda.syncthreads()
            for j in range(min(TILE, s.shape[1] - start)):
                du = pair(
                    xi - tile[0, j],
                    yi - tile[1, j],
                    zi - tile[2, j],
                    (tile[3, j], tile[4, j], tile[5, j]),
                    (tile[6, j], tile[7, j], tile[8, j]),
                    c,
                )
                for a in range(width):
                    acc[a] += du[a]
            cuda.syncthreads()  # the tile is read by all before the next overwrites it
        if mine:
            for a in range(width):
                out[a, i] = acc[a] * k[1]

    return kernel


@cache
def _kernels(dtype: np.dtype):
    """The (u, w) and the u-only kernels for arrays of ``dtype``."""
    real = nb.from_dtype(dtype)
    return _kernel(_uw_pair, 6, real), _kernel(_u_pair, 3, real)


@cuda.jit(device=True)
def _load(tile, s, g, m, start, lane):  # pragma: no cover - compiled
    """Source start + lane (position, force, torque) into column lane of the tile."""
    j = start + lane
    if j < s.shape[1]:
        for a in range(3):
            tile[a, lane] = s[a, j]
            tile[3 + a, lane] = g[a, j]
            tile[6 + a, lane] = m[a, j]


def _blocks(n: int) -> int:
    return max(1, (n + TILE - 1) // TILE)


class CudaSums:
    """The node and tracer sums of one step on the GPU, its device buffers kept between calls.

    Called as :func:`flagsim.kernels.stokes.rs_sums` is, with host arrays: the sources
    (positions, forces, torques) go to the device once and serve both the nodes' (u, w) and
    the tracers' u; the buffers are reallocated only when a size or dtype changes.
    """

    def __init__(self) -> None:
        self._device: dict[str, object] = {}

    def _to_device(self, name: str, a: np.ndarray):
        d = self._buffer(name, a)
        d.copy_to_device(np.ascontiguousarray(a))
        return d

    def _buffer(self, name: str, like: np.ndarray):
        d = self._device.get(name)
        if d is None or d.shape != like.shape or d.dtype != like.dtype:
            d = self._device[name] = cuda.device_array(like.shape, like.dtype)
        return d

    def __call__(self, x, g, m, p, eps: float, mu: float, uw, u) -> None:
        """uw (6, N) <- (u, w) at the sources x (3, N) from g, m (3, N); u (3, T) <- u at
        the tracers p (3, T).  All arrays of one dtype, float64 or float32."""
        uw_kernel, u_kernel = _kernels(np.dtype(uw.dtype))
        k = self._to_device("k", constants(eps, mu, uw.dtype))
        dx, dg, dm = (self._to_device(n, a) for n, a in (("x", x), ("g", g), ("m", m)))
        d_uw = self._buffer("uw", uw)
        uw_kernel[_blocks(x.shape[1]), TILE](dx, dx, dg, dm, k, d_uw)
        d_uw.copy_to_host(uw)
        if p.shape[1]:
            dp, d_u = self._to_device("p", p), self._buffer("u", u)
            u_kernel[_blocks(p.shape[1]), TILE](dp, dx, dg, dm, k, d_u)
            d_u.copy_to_host(u)
