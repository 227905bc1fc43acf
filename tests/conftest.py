"""Shared helpers: small scenes that run in seconds."""

from __future__ import annotations

import dataclasses
import importlib
import os
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from flagsim.model.flagellum import Flagellum
from flagsim.model.scene import Scene, build_scene

# The CUDA kernels run under numba's GPU simulator here (numba.cuda reads the flag when it is
# first imported, which flagsim does only for solver.backend=cuda or auto).
# NUMBA_ENABLE_CUDASIM=0 pytest tests/test_cuda.py tests them on a real GPU instead.
numba.config.ENABLE_CUDASIM = int(os.environ.get("NUMBA_ENABLE_CUDASIM", "1"))

COARSE = {"discretization": {"ds": 0.1}, "solver": {"integrator": "euler", "dt": 1e-6}}


def straight(scene: Scene, omega0=(0.0, 0.0, 0.0)) -> Scene:
    """``scene``'s single rod made straight along +z from the origin, with uniform omega0."""
    n = scene.n_nodes
    X0 = np.zeros((n, 3))
    X0[:, 2] = scene.s
    om = np.empty_like(scene.omega0)
    om[:] = omega0
    return dataclasses.replace(scene, X0=X0, D0=np.tile(np.eye(3), (n, 1, 1)), omega0=om)


@pytest.fixture
def short_rod():
    """Builder of a 3 um rod at ds = 0.1 um, eps = 0.35 um."""

    def make(**kw) -> Scene:
        kw.setdefault("filament_length", 2.94)
        return build_scene([Flagellum(**kw)], ds=0.1, eps=0.35)

    return make


BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def benchmark(name: str):
    """The module benchmarks/NAME.py, as `python benchmarks/run.py NAME` imports it."""
    if str(BENCHMARKS) not in sys.path:
        sys.path.insert(0, str(BENCHMARKS))
    return importlib.import_module(name)
