"""The probes of :mod:`flagsim.analysis.probes` by the names tests/test_implicit.py imports
from here, each giving its rows as a list of dicts.  ``flagsim-probe`` is the command;
the speed benchmarks are in benchmarks/ (``python benchmarks/run.py``)."""

from __future__ import annotations

import functools

from flagsim.analysis import probes
from flagsim.analysis.internals import implicit_step_map
from flagsim.analysis.probes import step_map_eigenvalues

__all__ = [
    "_run_state",
    "bench_bundle_motion",
    "bench_flux_disks",
    "bench_lateral_flow",
    "bench_refresh",
    "bench_rotation_resistance",
    "bench_step_convergence",
    "bench_step_map",
    "implicit_step_map",
    "step_map_eigenvalues",
]


def _rows(probe):
    @functools.wraps(probe)
    def rows(*args, **kw) -> list[dict]:
        return probe(*args, **kw).to_dict("records")

    return rows


bench_flux_disks = _rows(probes.flux_disks)
bench_step_map = _rows(probes.step_map)
bench_step_convergence = _rows(probes.step_convergence)
bench_refresh = _rows(probes.refresh)
bench_rotation_resistance = _rows(probes.rotation_resistance)
bench_bundle_motion = _rows(probes.bundle_motion)


def bench_lateral_flow(*args) -> tuple[dict, list[dict]]:
    summary, table = probes.lateral_flow(*args)
    return summary, table.to_dict("records")


def _run_state(run, state=None, precision=None, overrides=()) -> tuple:
    """(config, model, X, D, t) of :func:`flagsim.analysis.probes.run_state`."""
    rs = probes.run_state(run, state, precision, overrides)
    return rs.config, rs.model, rs.X, rs.D, rs.t
