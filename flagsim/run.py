"""Top layer: a configuration in, a dataset out (``flagsim.simulate``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from omegaconf import DictConfig, OmegaConf

import flagsim
from flagsim.config.build import build_scene_from, flux_disk, to_config
from flagsim.config.schema import Config
from flagsim.dynamics.rhs import Model
from flagsim.dynamics.steppers import STEPPERS
from flagsim.simulation.diagnostics import Recorder
from flagsim.simulation.guard import BlowupGuard
from flagsim.simulation.loop import Simulation, steps_between
from flagsim.simulation.progress import Progress, interactive


def simulate(
    cfg: Config | DictConfig | dict[str, Any] | None = None, output: str | Path | None = None
) -> xr.Dataset:
    """Run the configured scene to ``t_end`` and return its dataset.

    ``cfg`` is merged over the defaults (Table II) and validated first.  With ``output`` the
    dataset is also written there as netCDF4/HDF5, even if the run stops early (the error is
    re-raised after the frames so far are written).
    """
    config = to_config(cfg)
    scene = build_scene_from(config)
    model = Model(scene)
    dt = config.solver.dt
    n_steps = round(config.t_end / dt)
    every = steps_between(config.output.every, dt)
    recorder = Recorder(every, flux_disk(config, scene))
    callbacks = [recorder, BlowupGuard(every=min(every, 100))]
    show = config.output.progress if config.output.progress is not None else interactive()
    if show:
        callbacks.append(Progress(max(1, n_steps // 500), n_steps * dt))
    X, D = scene.X0.copy(), scene.D0.copy()
    model.constrain(X, D, 0.0)
    sim = Simulation(
        model, STEPPERS[config.solver.integrator], dt, n_steps, X, D, callbacks=callbacks
    )
    try:
        sim.run()
    finally:
        ds = _dataset(recorder, scene, config, sim)
        if output is not None:
            write(ds, output)
    return ds


def _dataset(recorder: Recorder, scene, config: Config, sim: Simulation) -> xr.Dataset:
    ds = recorder.dataset(scene)
    ds.attrs.update(
        config=OmegaConf.to_yaml(OmegaConf.structured(config)),
        flagsim_version=flagsim.__version__,
        eps_um=scene.eps,
        ds_um=float(scene.ds[0]),
        dt_s=sim.dt,
        steps_done=sim.step,
        complete=int(sim.step == sim.n_steps),
        motor_convention="rate > 0: counterclockwise seen from the filament looking at the motor",
    )
    ds.attrs["n_points"] = np.diff(scene.offsets).tolist()
    return ds


def write(ds: xr.Dataset, path: str | Path) -> Path:
    """Write ``ds`` as netCDF4/HDF5 (h5netcdf engine)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ds.to_netcdf(path, engine="h5netcdf")
    return path
