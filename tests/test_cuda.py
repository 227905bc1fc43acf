"""The GPU path (solver.backend=cuda) against the CPU kernels, under numba's CUDA simulator.

conftest.py turns the simulator on, so these run on a CPU-only machine: the kernels execute
as Python, one thread per target, with their shared-memory tiles and barriers.  Sizes stay
small, with more targets and sources than one tile so that several blocks and tiles run.
"""

import numpy as np
import pytest

import flagsim
from flagsim.config.build import ConfigError, build_scene_from, to_config
from flagsim.dynamics.rhs import Model, resolve_backend, simulated_cuda
from flagsim.kernels import stokes
from flagsim.kernels.stokes_cuda import TILE, CudaSums

from .conftest import COARSE, benchmark

MU = 1.0e-6


@pytest.fixture
def cloud():
    """Sources (3, M) with loads, nodes as targets and tracers (3, T); M, T past one tile."""
    rng = np.random.default_rng(3)
    n, t = TILE + 21, TILE + 7
    x = rng.normal(size=(3, n))
    return x, rng.normal(size=(3, n)), rng.normal(size=(3, n)), rng.normal(size=(3, t))


def both(x, g, m, p, dtype):
    """The CPU and the CUDA sums of one cloud: ((uw, u) cpu, (uw, u) cuda)."""
    x, g, m, p = (np.ascontiguousarray(a, dtype) for a in (x, g, m, p))
    out = []
    for sums in (stokes.rs_sums, CudaSums()):
        uw, u = np.empty((6, x.shape[1]), dtype), np.empty((3, p.shape[1]), dtype)
        sums(x, g, m, p, 0.3, MU, uw, u)
        out.append((uw, u))
    return out


def test_cuda_sums_equal_the_cpu_kernels_in_float64(cloud):
    (uw, u), (uw_gpu, u_gpu) = both(*cloud, np.float64)
    for got, want in ((uw_gpu, uw), (u_gpu, u)):
        assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()


@pytest.mark.slow
def test_cuda_sums_are_single_precision_in_float32(cloud):
    """float32 in, float32 out, within single-precision round-off of the float64 sums."""
    (uw64, u64), _ = both(*cloud, np.float64)
    _, (uw, u) = both(*cloud, np.float32)
    assert uw.dtype == u.dtype == np.float32
    for got, want in ((uw, uw64), (u, u64)):
        error = np.abs(got - want).max() / np.abs(want).max()
        assert 1e-9 < error < 1e-5  # not float64 in disguise, and not worse than float32


@pytest.mark.slow
def test_device_buffers_follow_a_change_of_size(cloud):
    """A scene whose tracer count changes between calls gets sums of the new size."""
    x, g, m, p = cloud
    sums = CudaSums()
    for tracers in (p, p[:, :5], np.zeros((3, 0))):
        uw, u = np.empty((6, x.shape[1])), np.empty((3, tracers.shape[1]))
        sums(x, g, m, tracers, 0.3, MU, uw, u)
        want = np.empty_like(u)
        stokes.rs_u_soa(tracers, x, g, m, 0.3, MU, want)
        assert np.abs(u - want).max(initial=0.0) <= 1e-12 * np.abs(want).max(initial=1.0)


@pytest.mark.slow
def test_a_short_run_on_the_cuda_backend_equals_the_cpu_run():
    """Ten Euler steps of a coarse flagellum with tracers: the same run to round-off."""
    cfg = {**COARSE, "t_end": 1e-5, "output": {"every": 5e-6}}
    cfg["tracers"] = {"count": 3}
    runs = {
        b: flagsim.simulate({**cfg, "solver": {**cfg["solver"], "backend": b}})
        for b in ("cpu", "cuda")
    }
    assert runs["cuda"].attrs["backend"] == "cuda" and runs["cpu"].attrs["backend"] == "cpu"
    X, Xg = runs["cpu"].X.values, runs["cuda"].X.values
    assert np.abs(X[-1] - X[0]).max() > 1e-6  # the rod moved
    assert np.abs(Xg - X).max() <= 1e-12 * np.abs(X).max()
    P, Pg = runs["cpu"].tracers.values, runs["cuda"].tracers.values
    assert np.abs(Pg - P).max() <= 1e-12 * np.abs(P).max()


def test_auto_chooses_the_cpu_under_the_simulator_and_records_it():
    assert simulated_cuda()  # as conftest.py set it
    assert resolve_backend("auto") == "cpu"
    ds = flagsim.simulate({**COARSE, "t_end": 0.0})
    assert ds.attrs["backend"] == "cpu"


def test_cuda_without_a_gpu_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(flagsim.run, "cuda_available", lambda: False)
    with pytest.raises(ConfigError, match=r"solver\.backend=cuda: numba sees no CUDA GPU"):
        flagsim.simulate(
            {**COARSE, "t_end": 0.0, "solver": {**COARSE["solver"], "backend": "cuda"}}
        )


def test_model_refuses_an_unknown_backend():
    with pytest.raises(ValueError, match="cpu or cuda"):
        Model(build_scene_from(to_config(COARSE)), backend="auto")


def test_kernel_benchmark_times_both_backends_side_by_side():
    """`python benchmarks/run.py kernel --backend cuda`: the GPU's columns beside the
    CPU's."""
    (row,) = benchmark("kernel").run((40,), repeats=1, backend="cuda")
    for key in ("uw_pairs_per_s", "cuda_uw_pairs_per_s", "cuda_uw_float32_pairs_per_s"):
        assert row[key] > 0
    assert row["cuda_over_cpu"] == pytest.approx(row["cuda_uw_pairs_per_s"] / row["uw_pairs_per_s"])
