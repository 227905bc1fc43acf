"""Output writers: callbacks that store the frames of a :class:`FrameSpec`.

:class:`NetCDFWriter` appends each frame to a netCDF4/HDF5 file along an unlimited
``time`` dimension and flushes every ``flush_every`` frames, so a killed run leaves a
readable file with every flushed frame; after each flush it tells its listeners (the
:class:`~flagsim.simulation.checkpoint.Checkpointer`).  :class:`MemoryWriter` keeps
frames in memory.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from pathlib import Path

import h5netcdf
import h5py
import numpy as np
import xarray as xr

from flagsim.dynamics.implicit import REMEDY_CAUSES
from flagsim.simulation.checkpoint import Checkpoint, save_checkpoint
from flagsim.simulation.diagnostics import FrameSpec, stepper_counts

TIME_ATTRS = {"units": "s", "long_name": "simulated time"}


@contextmanager
def _update(path: Path, create: bool = False):
    """An open ``h5netcdf.File`` on a copy of ``path`` that replaces ``path`` on success.

    HDF5 rewrites metadata in place, so a process killed inside a write leaves a file that
    cannot be opened; writing a copy and renaming it over ``path`` (atomic on POSIX) means a
    kill at any moment leaves the previous batch's file whole.  The copy costs a file's worth
    of disk traffic per batch, small beside the steps between batches.
    """
    tmp = path.with_name(path.name + ".tmp")
    if not create:
        shutil.copyfile(path, tmp)
    # No HDF5 file locking: someone reading the result while the run goes must not make
    # the writer fail (the writer is the only writer, and writes a private copy).
    with h5netcdf.File(tmp, "w" if create else "a", locking=False) as f:
        yield f
    tmp.replace(path)


class MemoryWriter:
    """Keep every ``every``-th frame in memory; :meth:`dataset` assembles them."""

    def __init__(self, every: int, spec: FrameSpec):
        self.every = every
        self.spec = spec
        self.time: list[float] = []
        self.frames: list[dict[str, np.ndarray]] = []

        self.status: dict = {}

    def __call__(self, sim) -> None:
        self.time.append(sim.t)
        self.frames.append(self.spec.frame(sim))

    def finish(self, sim) -> None:
        self.status = run_status(sim)

    def dataset(self, attrs: dict) -> xr.Dataset:
        spec = self.spec
        data = {}
        for name, (dims, dtype, vattrs) in spec.variables().items():
            shape = tuple(spec.sizes()[d] for d in dims)
            values = np.array([f[name] for f in self.frames], dtype=dtype).reshape(-1, *shape)
            data[name] = (("time", *dims), values, vattrs)
        coords = {k: (d, v, a) for k, (d, v, a) in spec.coords().items()}
        coords["time"] = ("time", np.asarray(self.time), TIME_ATTRS)
        return xr.Dataset(data, coords=coords, attrs={**spec.attrs(), **attrs, **self.status})


class NetCDFWriter:
    """Append every ``every``-th frame to ``path``, in batches of ``flush_every`` frames.

    Each batch is written to a copy that then replaces the file, so a run killed at any
    moment leaves a readable file holding every frame of the batches written so far.  After
    each batch every one of ``after_flush`` is called with the simulation and the batch's
    last frame time (s): a checkpointer saves the state there, so a resumed run continues
    from the last frame on file.  ``resume_from`` (s): reopen an existing file, drop its
    frames from that time on (they are recomputed) and append after them.
    """

    def __init__(
        self,
        path: str | Path,
        every: int,
        spec: FrameSpec,
        attrs: dict,
        flush_every: int = 10,
        after_flush: Sequence[Callable[[object, float], None]] = (),
        resume_from: float | None = None,
    ):
        self.every = every
        self.spec = spec
        self.path = Path(path)
        self.flush_every = max(1, flush_every)
        self.after_flush = list(after_flush)
        self._pending: list[tuple[float, dict[str, np.ndarray]]] = []
        if resume_from is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with _update(self.path, create=True) as f:
                self._create(f, attrs)
            self._n = 0
        else:
            with _update(self.path) as f:
                time = f.variables["time"][:]
                self._n = int(np.searchsorted(time, resume_from - 1e-12))
                f.resize_dimension("time", self._n)
                f.attrs.update(_netcdf_attrs(attrs))
                # variables a newer flagsim or a new setting records (output.flux.radii), with
                # their dimensions: NaN (or -1) over the frames before
                for name, size in spec.sizes().items():
                    if name not in f.dimensions:
                        f.dimensions[name] = size
                for name, (dims, values, vattrs) in spec.coords().items():
                    if name not in f.variables:
                        _create_coord(f, name, dims, values, vattrs)
                for name, (dims, dtype, vattrs) in spec.variables().items():
                    if name not in f.variables:
                        _create_variable(f, name, dims, dtype, vattrs, spec.sizes())

    def _create(self, f, attrs: dict) -> None:
        spec = self.spec
        f.dimensions = {"time": None, **spec.sizes()}
        for name, (dims, values, vattrs) in spec.coords().items():
            _create_coord(f, name, dims, values, vattrs)
        t = f.create_variable("time", ("time",), "f8", chunks=(256,))
        t.attrs.update(TIME_ATTRS)
        for name, (dims, dtype, vattrs) in spec.variables().items():
            _create_variable(f, name, dims, dtype, vattrs, spec.sizes())
        f.attrs.update(_netcdf_attrs({**spec.attrs(), **attrs}))

    def __call__(self, sim) -> None:
        self._pending.append((sim.t, self.spec.frame(sim)))
        if len(self._pending) >= self.flush_every:
            self.flush(sim)

    def flush(self, sim, status: dict | None = None) -> None:
        """Write the pending frames (and ``status`` attributes), then tell ``after_flush``."""
        with _update(self.path) as f:
            if self._pending:
                n0, self._n = self._n, self._n + len(self._pending)
                f.resize_dimension("time", self._n)
                f.variables["time"][n0:] = [t for t, _ in self._pending]
                for name in self._pending[0][1]:
                    f.variables[name][n0:, ...] = np.stack([fr[name] for _, fr in self._pending])
            status = status or run_status(sim)
            if "stop_reason" not in status and "stop_reason" in f.attrs:
                del f.attrs["stop_reason"]  # a resumed run is no longer stopped
            f.attrs.update(status)
        if self._pending:
            for listener in self.after_flush:
                listener(sim, self._pending[-1][0])
        self._pending = []

    def finish(self, sim) -> None:
        self.flush(sim, run_status(sim))


def _create_coord(f, name: str, dims: tuple, values: np.ndarray, vattrs: dict) -> None:
    dtype = h5py.string_dtype() if values.dtype == object else values.dtype
    var = f.create_variable(name, dims, dtype)
    var[...] = values
    var.attrs.update(vattrs)


def _create_variable(f, name: str, dims: tuple, dtype: str, vattrs: dict, sizes: dict) -> None:
    """A per-frame variable along the unlimited time dimension, in 64 kB chunks."""
    shape = tuple(sizes[d] for d in dims)
    fill = np.nan if dtype == "f8" else -1
    chunks = (max(1, 8192 // max(1, int(np.prod(shape)))), *shape)
    var = f.create_variable(name, ("time", *dims), dtype, chunks=chunks, fillvalue=fill)
    var.attrs.update(vattrs)


# tests/test_implicit.py saves and loads a checkpoint through these two names:
# save_checkpoint (flagsim.simulation.checkpoint's) and load_checkpoint
__all__ = ["MemoryWriter", "NetCDFWriter", "load_checkpoint", "run_status", "save_checkpoint"]


def load_checkpoint(path: Path) -> tuple:
    """(step, X, D, P, stepper memory) of :meth:`Checkpoint.load`."""
    c = Checkpoint.load(path)
    return c.step, c.X, c.D, c.P, c.stepper


def run_status(sim) -> dict:
    """How far the run got: steps done and whether it reached its end (1) or not (0), and an
    adaptive or implicit stepper's accepted and rejected substeps."""
    status = {
        "steps_done": sim.step,
        "t_reached_s": sim.t,
        "complete": int(sim.step == sim.n_steps),
    }
    counts = stepper_counts(sim.stepper)
    for key in ("accepted", "rejected"):
        if key in counts:
            status[f"substeps_{key}"] = counts[key]
    if "factorizations" in counts:  # the implicit stepper's refreshes
        status["factorizations"] = counts["factorizations"]
        for cause, n in zip(REMEDY_CAUSES, counts["remedies"], strict=True):
            status[f"remedies_{cause}"] = int(n)
    if sim.stop_reason:
        status["stop_reason"] = sim.stop_reason
    return status


def _netcdf_attrs(attrs: dict) -> dict:
    """netCDF attributes cannot be None or nested: drop None, stringify the rest."""
    out = {}
    for k, v in attrs.items():
        if v is None:
            continue
        out[k] = v if isinstance(v, str | int | float | list | np.ndarray) else str(v)
    return out
