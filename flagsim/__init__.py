"""flagsim: bacterial flagella as Kirchhoff rods in regularized Stokes flow.

Reproduces Lee, Kim, Griffith & Lim, Phys. Rev. E 98, 052405 (2018).  Units: um, s, g.
"""

import os

# One BLAS thread unless the user chose: the implicit stepper's factorizations are small
# LAPACK calls, and BLAS threads left spinning after one take the cores from the Numba flow
# sums that follow (four flagella apart: 953 against 649 s of wall per simulated second,
# docs/performance.md).  Read when numpy loads, so it holds where flagsim is imported first
# (the command-line tools); a script that imports numpy first sets it itself.
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

__version__ = "0.1.0"


def simulate(cfg=None, output=None):
    """Run a configuration and return its xarray dataset (see :func:`flagsim.run.simulate`)."""
    from flagsim.run import simulate as _simulate

    return _simulate(cfg, output)
