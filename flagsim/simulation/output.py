"""Output writers: callbacks that store the frames of a :class:`FrameSpec`.

:class:`NetCDFWriter` appends each frame to a netCDF4/HDF5 file along an unlimited
``time`` dimension and flushes every ``flush_every`` frames, so a killed run leaves a
readable file with every flushed frame.  :class:`MemoryWriter` keeps frames in memory.
"""

from __future__ import annotations

from pathlib import Path

import h5netcdf
import h5py
import numpy as np
import xarray as xr

from flagsim.simulation.diagnostics import FrameSpec

TIME_ATTRS = {"units": "s", "long_name": "simulated time"}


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
    """Append every ``every``-th frame to ``path``; flush every ``flush_every`` frames.

    ``resume_from`` (s): reopen an existing file, drop its frames from that time on (they
    are recomputed) and append after them.
    """

    def __init__(
        self,
        path: str | Path,
        every: int,
        spec: FrameSpec,
        attrs: dict,
        flush_every: int = 10,
        resume_from: float | None = None,
    ):
        self.every = every
        self.spec = spec
        self.path = Path(path)
        self.flush_every = max(1, flush_every)
        self._since_flush = 0
        if resume_from is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._f = h5netcdf.File(self.path, "w")
            self._create(attrs)
            self._n = 0
        else:
            self._f = h5netcdf.File(self.path, "a")
            time = self._f.variables["time"][:]
            self._n = int(np.searchsorted(time, resume_from - 1e-12))
            self._f.resize_dimension("time", self._n)
            self._f.attrs.update(_netcdf_attrs(attrs))

    def _create(self, attrs: dict) -> None:
        f, spec = self._f, self.spec
        f.dimensions = {"time": None, **spec.sizes()}
        for name, (dims, values, vattrs) in spec.coords().items():
            dtype = h5py.string_dtype() if values.dtype == object else values.dtype
            var = f.create_variable(name, dims, dtype)
            var[...] = values
            var.attrs.update(vattrs)
        t = f.create_variable("time", ("time",), "f8")
        t.attrs.update(TIME_ATTRS)
        for name, (dims, dtype, vattrs) in spec.variables().items():
            shape = tuple(spec.sizes()[d] for d in dims)
            fill = np.nan if dtype == "f8" else -1
            var = f.create_variable(
                name,
                ("time", *dims),
                dtype,
                chunks=(1, *shape) if shape else (64,),
                fillvalue=fill,
            )
            var.attrs.update(vattrs)
        f.attrs.update(_netcdf_attrs({**spec.attrs(), **attrs}))

    def __call__(self, sim) -> None:
        frame = self.spec.frame(sim)
        f = self._f
        self._n += 1
        f.resize_dimension("time", self._n)
        f.variables["time"][self._n - 1] = sim.t
        for name, values in frame.items():
            f.variables[name][self._n - 1, ...] = values
        self._since_flush += 1
        if self._since_flush >= self.flush_every:
            self.flush()

    def flush(self) -> None:
        self._f.flush()
        self._since_flush = 0

    def finish(self, sim) -> None:
        if self._f is not None:
            self._f.attrs.update(run_status(sim))
            self._f.close()
            self._f = None


def run_status(sim) -> dict:
    """How far the run got: steps done and whether it reached its end (1) or not (0)."""
    return {"steps_done": sim.step, "t_reached_s": sim.t, "complete": int(sim.step == sim.n_steps)}


def _netcdf_attrs(attrs: dict) -> dict:
    """netCDF attributes cannot be None or nested: drop None, stringify the rest."""
    out = {}
    for k, v in attrs.items():
        if v is None:
            continue
        out[k] = v if isinstance(v, str | int | float | list | np.ndarray) else str(v)
    return out
