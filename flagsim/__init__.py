"""flagsim: bacterial flagella as Kirchhoff rods in regularized Stokes flow.

Reproduces Lee, Kim, Griffith & Lim, Phys. Rev. E 98, 052405 (2018).  Units: um, s, g.
"""

__version__ = "0.1.0"


def simulate(cfg=None, output=None):
    """Run a configuration and return its xarray dataset (see :func:`flagsim.run.simulate`)."""
    from flagsim.run import simulate as _simulate

    return _simulate(cfg, output)
