"""Top layer: a configuration in, a dataset out (``flagsim.simulate``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import xarray as xr
from omegaconf import DictConfig, OmegaConf

import flagsim
from flagsim.config.build import build_scene_from, flux_disk, to_config
from flagsim.config.schema import Config
from flagsim.dynamics.rhs import Model
from flagsim.dynamics.steppers import STEPPERS
from flagsim.simulation.diagnostics import FrameSpec
from flagsim.simulation.guard import BlowupGuard
from flagsim.simulation.loop import Simulation, steps_between
from flagsim.simulation.output import MemoryWriter, NetCDFWriter
from flagsim.simulation.progress import Progress, interactive


def simulate(
    cfg: Config | DictConfig | dict[str, Any] | None = None, output: str | Path | None = None
) -> xr.Dataset:
    """Run the configured scene to ``t_end`` and return its dataset.

    ``cfg`` is merged over the defaults (Table II) and validated first.  With ``output`` the
    frames are appended to that netCDF4/HDF5 file as the run goes (a run that stops early
    keeps every flushed frame) and the dataset returned is read back from it.
    """
    config = to_config(cfg)
    scene = build_scene_from(config)
    model = Model(scene)
    dt = config.solver.dt
    n_steps = round(config.t_end / dt)
    every = steps_between(config.output.every, dt)
    spec = FrameSpec(scene, flux_disk(config, scene))
    attrs = run_attrs(config, scene, dt)
    if output is None:
        writer = MemoryWriter(every, spec)
    else:
        writer = NetCDFWriter(output, every, spec, attrs, flush_every=config.output.flush_every)
    callbacks = [writer, BlowupGuard(min(every, 100), config.solver.max_strain)]
    show = config.output.progress if config.output.progress is not None else interactive()
    if show:
        callbacks.append(Progress(max(1, n_steps // 500), n_steps * dt))
    stepper = STEPPERS[config.solver.integrator]
    sim = Simulation(model, stepper, dt, n_steps, model.initial_state(), callbacks=callbacks)
    sim.run()
    if output is None:
        return writer.dataset(attrs)
    with xr.open_dataset(output, engine="h5netcdf") as ds:
        return ds.load()


def run_attrs(config: Config, scene, dt: float) -> dict:
    """Global attributes: the resolved config, versions, resolution and conventions."""
    return {
        "config": OmegaConf.to_yaml(OmegaConf.structured(config)),
        "flagsim_version": flagsim.__version__,
        "eps_um": scene.eps,
        "ds_um": float(scene.ds[0]),
        "dt_s": dt,
        "motor_convention": (
            "rate > 0: counterclockwise seen from the filament looking at the motor"
        ),
    }
