"""Top layer: a configuration in, a dataset out (``flagsim.simulate``)."""

from __future__ import annotations

import dataclasses
import logging
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from omegaconf import DictConfig, OmegaConf

import flagsim
from flagsim.config.build import ConfigError, build_scene_from, flux_disk, to_config
from flagsim.config.schema import Config
from flagsim.config.solver import stepper_from
from flagsim.dynamics.body import BodyState
from flagsim.dynamics.rhs import Model, State, cuda_available, resolve_backend, simulated_cuda
from flagsim.dynamics.stability import euler_limit, step_limit
from flagsim.restart import bundled_since, starting_point
from flagsim.simulation.checkpoint import Checkpoint, Checkpointer, checkpoint_path
from flagsim.simulation.diagnostics import FrameSpec, sample_every
from flagsim.simulation.guard import BlowupError, BlowupGuard, check_interval
from flagsim.simulation.loop import Simulation, steps_between
from flagsim.simulation.output import MemoryWriter, NetCDFWriter
from flagsim.simulation.progress import Progress, ProgressLog, interactive
from flagsim.simulation.stops import BundleStop

log = logging.getLogger("flagsim")


def check_time_step(
    dt: float, scene, allow_unstable: bool = False, integrator: str = "euler", block: int = 32
) -> None:
    """Refuse (or, if allowed, warn about) a time step past the integrator's estimated limit."""
    limit, mode = step_limit(scene, integrator, block)
    if dt <= limit:
        return
    digits = 10 ** math.floor(math.log10(limit) - 1)
    safe = math.floor(limit / digits) * digits  # two significant digits, rounded down
    name = {"implicit": "the implicit stepper", "heun": "Heun"}.get(integrator, "forward Euler")
    remedy = (
        "solver.integrator=implicit (steps ~100x larger), "
        if integrator != "implicit"
        else f"a larger solver.block (now {block}; the limit grows as block^2.7), "
    )
    message = (
        f"solver.dt = {dt:.3g} s is past the estimated stability limit {limit:.3g} s of "
        f"{name} for this scene (set by the {mode}; eps = {scene.eps:.3g} um).  Use "
        f"solver.dt <= {safe:.2g}, or {remedy}or a larger blob (the limit grows as eps^2 to "
        f"eps^4: discretization.eps_over_ds, or a coarser discretization.ds), or "
        f"solver.allow_unstable=true to run anyway."
    )
    if not allow_unstable:
        raise ConfigError(message)
    warnings.warn(message, stacklevel=3)


def simulate(
    cfg: Config | DictConfig | dict[str, Any] | None = None,
    output: str | Path | None = None,
) -> xr.Dataset:
    """Run the configured scene to ``t_end`` and return its dataset.

    ``cfg`` is merged over the defaults (Table II) and validated first.  With ``output`` the
    frames are appended to that netCDF4/HDF5 file as the run goes (a run that stops early
    keeps every flushed frame), a checkpoint is kept beside it, and the dataset returned is
    read back from the file.  An existing ``output`` is continued from its checkpoint if the
    config says ``resume: true``, replaced if ``output.overwrite: true``, else refused.  An
    implicit run into a file whose step fails goes back to its last checkpoint and on at
    half the step, up to ``solver.retries`` times (:func:`retry_point`).
    """
    config = to_config(cfg)
    scene = build_scene_from(config)
    solver = config.solver
    if solver.integrator != "adaptive":  # adaptive: dt is its longest substep, it finds the limit
        check_time_step(solver.dt, scene, solver.allow_unstable, solver.integrator, solver.block)
    attrs = run_attrs(config, scene, solver.dt)
    point = None
    if output is not None:
        point, more = starting_point(config, output, attrs["config"], scene)
        attrs |= more
    elif config.branch_from is not None:
        raise ConfigError(
            f"branch_from={config.branch_from}: a branch goes on from that run's frames, "
            "copied into its own result file: give simulate() an output"
        )
    chosen = backend(solver.backend)
    attrs["backend"] = chosen
    dt = point.dt if point is not None and point.dt is not None else solver.dt
    while True:
        sim, writer, checkpointer = simulation(config, scene, chosen, dt, point, output, attrs)
        try:
            sim.run()
            break
        except BlowupError as e:
            retry = retry_point(config, output, dt, point, checkpointer)
            if retry is None:
                raise
            point, dt = retry
            t = point.step * dt
            attrs |= retried(output, t, dt)
            log.warning("%s; going back to t = %g s and on at half the step, %g s", e, t, dt)
    if output is None:
        return writer.dataset(attrs)
    with xr.open_dataset(output, engine="h5netcdf") as ds:
        return ds.load()


def simulation(
    config: Config,
    scene,
    chosen_backend: str,
    dt: float,
    point: Checkpoint | None,
    output: str | Path | None,
    attrs: dict,
) -> tuple[Simulation, MemoryWriter | NetCDFWriter, Checkpointer | None]:
    """The run of ``config`` at the step ``dt`` (s) from ``point`` (None: its start) with its
    writer and, into ``output``, its checkpointer."""
    solver = config.solver
    first_step = dt
    if solver.integrator == "adaptive":
        first_step = min(dt, euler_limit(scene)[0])
    every = steps_between(config.output.every, dt)
    stepper = stepper_from(solver, scene.eps, first_step)
    model = Model(scene, solver.precision, chosen_backend)
    n_steps = round(config.t_end / dt)
    average = None
    if config.output.flux.average_every is not None:
        steps = sample_every(config.output.flux.average_every, every, dt)
        average = (steps, steps * dt)
    spec = FrameSpec(
        scene,
        flux_disk(config, scene),
        config.output.triads,
        stepper,
        config.output.flux.radii,
        average,
    )
    state, step0 = model.initial_state(), 0
    if point is not None:
        body = resumed_body(point, scene)
        step0, state = point.step, State(point.X, point.D, point.P, body, point.drive)
        if hasattr(stepper, "recall"):
            stepper.recall(point.stepper)
        if spec.average is not None:
            spec.average.resume(point.frame, step0)
    checkpointer = None
    if output is None:
        writer = MemoryWriter(every, spec)
    else:
        frame_memory = spec.average.memory if spec.average is not None else None
        checkpointer = Checkpointer(checkpoint_path(output), frame_memory)
        writer = NetCDFWriter(
            output,
            every,
            spec,
            attrs,
            flush_every=config.output.flush_every,
            after_flush=[checkpointer],
            resume_from=None if point is None else step0 * dt,
        )
    callbacks = [BlowupGuard(check_interval(dt, every), config.solver.max_strain)]
    callbacks += [spec.average] if spec.average is not None else []
    callbacks.append(writer)
    if config.stop.bundled_for is not None:
        since = None if output is None or not step0 else bundled_since(output, step0 * dt, config)
        tips = scene.offsets[1:] - 1
        stop = config.stop
        callbacks.append(BundleStop(every, tips, stop.bundle_distance, stop.bundled_for, since))
    show = config.output.progress if config.output.progress is not None else interactive()
    if show:
        callbacks.append(Progress(max(1, n_steps // 500), n_steps * dt))
    else:  # a line in the log at each batch written
        callbacks.append(ProgressLog(every * config.output.flush_every, n_steps * dt))
    sim = Simulation(model, stepper, dt, n_steps, state, step0=step0, callbacks=callbacks)
    return sim, writer, checkpointer


def retry_point(
    config: Config,
    output: str | Path | None,
    dt: float,
    start: Checkpoint | None,
    checkpointer: Checkpointer | None,
) -> tuple[Checkpoint | None, float] | None:
    """Where a run whose step ``dt`` (s) failed goes on: (the checkpoint it last wrote, or
    ``start``, where it started from, None: t = 0; at half the step), with its step counted
    in the new one; None where it stops: not implicit, no file to go back in, or
    ``solver.retries`` spent (the steps halved so far count, a resumed run's included).

    The implicit stepper's substeps are its step control's, its dt the user's trade of speed
    for accuracy: a failure of the step control that no substep removes (a bundle's state
    that accepted substeps drove into a corner) is mostly one a shorter step does not meet.
    Forward Euler's and Heun's step is their stability limit's, which the user set."""
    solver = config.solver
    spent = round(math.log2(solver.dt / dt))
    if solver.integrator != "implicit" or output is None or spent >= solver.retries:
        return None
    point = start
    if checkpointer is not None and checkpointer.saved:
        point = Checkpoint.load(checkpointer.path)
    half = dt / 2
    if point is None:
        return None, half
    return dataclasses.replace(point, step=2 * point.step, dt=half), half


def retried(output: str | Path, t: float, dt: float) -> dict:
    """The result attributes of a run going back to ``t`` (s) at the step ``dt`` (s):
    every such time and step so far, in order (``output``'s, then this one)."""
    with xr.open_dataset(output, engine="h5netcdf") as ds:
        at = list(np.atleast_1d(ds.attrs.get("retried_at_s", [])))
        steps = list(np.atleast_1d(ds.attrs.get("retried_dt_s", [])))
    return {"retried_at_s": np.array([*at, t]), "retried_dt_s": np.array([*steps, dt])}


def resumed_body(point, scene) -> BodyState | None:
    """The cell body's pose a checkpoint holds (None: a scene without a body); ConfigError
    if the scene has one and the checkpoint none."""
    if scene.body is None:
        return None
    if not point.body:
        raise ConfigError(
            "the checkpoint holds no cell body's pose, but body.shape is set: it was written "
            "by a run without a body"
        )
    return BodyState(**{k: np.array(v, float) for k, v in point.body.items()})


def backend(requested: str) -> str:
    """The backend of the Stokes sums for ``solver.backend``, logged; a clear error where
    cuda is asked for and numba sees no GPU."""
    chosen = resolve_backend(requested)
    if chosen == "cuda" and not cuda_available():
        raise ConfigError(
            "solver.backend=cuda: numba sees no CUDA GPU (numba.cuda.is_available() is False; "
            "is numba-cuda installed, pip install -e '.[cuda]', and a driver present?): use "
            "solver.backend=cpu or auto"
        )
    note = (
        " (numba's CUDA simulator: for testing, slow)"
        if chosen == "cuda" and simulated_cuda()
        else ""
    )
    log.info("Stokes sums on %s%s (solver.backend=%s)", chosen, note, requested)
    return chosen


def run_attrs(config: Config, scene, dt: float) -> dict:
    """Global attributes: the resolved config, versions, resolution and conventions."""
    return {
        "config": OmegaConf.to_yaml(OmegaConf.structured(config)),
        "git_revision": git_revision(),
        "flagsim_version": flagsim.__version__,
        "eps_um": scene.eps,
        "ds_um": float(scene.ds[-1]),  # the filament's point spacing (the last segment's)
        "hook_ds_um": float(scene.ds[0]),
        "dt_s": dt,
        "motor_convention": (
            "rate > 0: counterclockwise seen from the filament looking at the motor"
        ),
    }


def git_revision() -> str:
    """The source tree's git revision (with -dirty if modified), or 'unknown'."""
    import subprocess

    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(
            ["git", "describe", "--always", "--dirty", "--abbrev=12"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=5,
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return rev.stdout.strip() if rev.returncode == 0 and rev.stdout.strip() else "unknown"
