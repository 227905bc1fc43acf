"""Pairs per second of the regularized Stokes kernel (u and w sums; n targets = n sources,
the self-interaction of n nodes), float32 against float64, and against a plain
vectorized-numpy version (``--numpy``) and the GPU's (``--backend cuda``) side by side."""

from __future__ import annotations

import numpy as np
from _timing import median_time

from flagsim.kernels.stokes import rs_u_soa, rs_uw_soa


def numpy_uw(t, s, g, m, eps, mu):
    """The same sums as the kernel in plain vectorized numpy: the baseline to beat."""
    x = t[:, None, :] - s[None, :, :]
    r2 = np.einsum("ijk,ijk->ij", x, x)
    e2 = eps * eps
    ir = 1.0 / np.sqrt(r2 + e2)
    ir3 = ir**3
    ir5 = ir3 * ir * ir
    ir7 = ir5 * ir * ir
    gx = np.einsum("ijk,jk->ij", x, g)
    mx = np.einsum("ijk,jk->ij", x, m)
    c = ((r2 + 2.5 * e2) * ir5)[..., None]
    u = ((r2 + 2 * e2) * ir3)[..., None] * g + (gx * ir3)[..., None] * x + c * np.cross(m, x)
    w = (
        c * np.cross(g, x)
        + ((2.5 * e2 * e2 - 1.75 * e2 * r2 - 0.5 * r2 * r2) * ir7)[..., None] * m
        + ((1.5 * r2 + 5.25 * e2) * ir7 * mx)[..., None] * x
    )
    k = 1.0 / (8 * np.pi * mu)
    return k * u.sum(1), k * w.sum(1)


def add_arguments(p) -> None:
    p.add_argument("--numpy", action="store_true", help="also time the plain-numpy sums")
    p.add_argument("--sizes", type=int, nargs="+", default=[303, 1212, 4000])
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument(
        "--backend",
        choices=["cpu", "cuda"],
        default="cpu",
        help="cuda: also the GPU's pairs/s (numba-cuda; a GPU, or NUMBA_ENABLE_CUDASIM=1)",
    )


def run(sizes=(303, 1212, 4000), repeats: int = 7, numpy: bool = False, backend: str = "cpu"):
    """A row per size: pairs/s of the u-and-w and u-only sums, float32's, and their ratios
    (the last: float32 u and w from sources of force only, a body's surface, over the same
    sums with torques)."""
    rng = np.random.default_rng(0)
    rows = []
    for n in sizes:
        x = np.ascontiguousarray(rng.random((3, n)) * 10)
        g = np.ascontiguousarray(rng.normal(size=(3, n)))
        m = np.ascontiguousarray(rng.normal(size=(3, n)))
        out6, out3 = np.empty((6, n)), np.empty((3, n))
        t_uw = median_time(lambda: rs_uw_soa(x, x, g, m, 0.105, 1e-6, out6), repeats)  # noqa: B023
        t_u = median_time(lambda: rs_u_soa(x, x, g, m, 0.105, 1e-6, out3), repeats)  # noqa: B023
        x32, g32, m32 = (a.astype(np.float32) for a in (x, g, m))
        out32 = np.empty((6, n), np.float32)
        t_32 = median_time(
            lambda: rs_uw_soa(x32, x32, g32, m32, 0.105, 1e-6, out32),  # noqa: B023
            repeats,
        )
        t_32f = median_time(  # a surface's sources: forces only (m None)
            lambda: rs_uw_soa(x32, x32, g32, None, 0.105, 1e-6, out32),  # noqa: B023
            repeats,
        )
        row = {
            "n": n,
            "pairs": n * n,
            "uw_pairs_per_s": n * n / t_uw,
            "u_pairs_per_s": n * n / t_u,
            "uw_float32_pairs_per_s": n * n / t_32,
            "float32_speedup": t_uw / t_32,
            "float32_forces_only_over_with_torques": t_32f / t_32,
        }
        if backend == "cuda":
            row.update(_cuda_row(x, g, m, repeats, t_uw))
        if numpy and n <= 1212:
            xt, gt, mt = x.T.copy(), g.T.copy(), m.T.copy()
            t_np = median_time(lambda: numpy_uw(xt, xt, gt, mt, 0.105, 1e-6), 3)  # noqa: B023
            row["numpy_pairs_per_s"] = n * n / t_np
            row["kernel_over_numpy"] = t_np / t_uw
        rows.append(row)
    return rows


def _cuda_row(x, g, m, repeats: int, t_cpu: float) -> dict:
    """The GPU's pairs/s as the solver calls it each step (host-device copies included)."""
    from flagsim.kernels.stokes_cuda import CudaSums  # imports numba.cuda

    n, row = x.shape[1], {}
    for dtype, key in ((np.float64, ""), (np.float32, "_float32")):
        sums, a = CudaSums(), [np.ascontiguousarray(v, dtype) for v in (x, g, m)]
        uw, none = np.empty((6, n), dtype), np.zeros((3, 0), dtype)
        t = median_time(lambda: sums(*a, none, 0.105, 1e-6, uw, none), repeats)  # noqa: B023
        row[f"cuda_uw{key}_pairs_per_s"] = n * n / t
        if not key:
            row["cuda_over_cpu"] = t_cpu / t
    return row
