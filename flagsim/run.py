"""Top layer: a configuration in, a dataset out (``flagsim.simulate``)."""

from __future__ import annotations

import logging
import math
import shutil
import warnings
from pathlib import Path
from typing import Any

import xarray as xr
from omegaconf import DictConfig, OmegaConf

import flagsim
from flagsim.config.build import ConfigError, build_scene_from, flux_disk, to_config
from flagsim.config.schema import Config
from flagsim.dynamics.integrators import make_stepper
from flagsim.dynamics.rhs import Model, State, cuda_available, resolve_backend, simulated_cuda
from flagsim.dynamics.stability import euler_limit, step_limit
from flagsim.simulation.diagnostics import FrameSpec, sample_every
from flagsim.simulation.guard import BlowupGuard, check_interval
from flagsim.simulation.loop import Simulation, steps_between
from flagsim.simulation.output import (
    MemoryWriter,
    NetCDFWriter,
    load_checkpoint,
    load_frame_memory,
)
from flagsim.simulation.progress import Progress, ProgressLog, interactive
from flagsim.simulation.stops import BundleStop, bundled_since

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


def checkpoint_path(output: str | Path) -> Path:
    """Where the checkpoint of the result ``output`` lives."""
    return Path(output).with_suffix(".ckpt.npz")


def simulate(
    cfg: Config | DictConfig | dict[str, Any] | None = None,
    output: str | Path | None = None,
) -> xr.Dataset:
    """Run the configured scene to ``t_end`` and return its dataset.

    ``cfg`` is merged over the defaults (Table II) and validated first.  With ``output`` the
    frames are appended to that netCDF4/HDF5 file as the run goes (a run that stops early
    keeps every flushed frame), a checkpoint is kept beside it, and the dataset returned is
    read back from the file.  An existing ``output`` is continued from its checkpoint if the
    config says ``resume: true``, replaced if ``output.overwrite: true``, else refused.
    """
    config = to_config(cfg)
    scene = build_scene_from(config)
    dt = config.solver.dt
    solver = config.solver
    first_step = dt
    if solver.integrator == "adaptive":  # dt is its longest substep; it finds the limit itself
        first_step = min(dt, euler_limit(scene)[0])
    else:
        check_time_step(dt, scene, solver.allow_unstable, solver.integrator, solver.block)
    every = steps_between(config.output.every, dt)
    stepper = make_stepper(
        solver.integrator,
        scene.eps,
        solver.tolerance,
        first_step,
        solver.block,
        solver.refresh,
        solver.merge,
    )
    model = Model(scene, solver.precision, backend(solver.backend))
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
    attrs = run_attrs(config, scene, dt) | {"backend": model.backend}
    state, step0, point = model.initial_state(), 0, None
    if output is not None:
        point, more = _starting_point(config, output, attrs["config"], scene)
        attrs |= more
    elif config.branch_from is not None:
        raise ConfigError(
            f"branch_from={config.branch_from}: a branch goes on from that run's frames, "
            "copied into its own result file: give simulate() an output"
        )
    if point is not None:
        step0, X, D, P, memory = point
        state = State(X, D, P)
        if hasattr(stepper, "recall"):
            stepper.recall(memory)
        if spec.average is not None:
            spec.average.resume(load_frame_memory(checkpoint_path(output)), step0)
    if output is None:
        writer = MemoryWriter(every, spec)
    else:
        writer = NetCDFWriter(
            output,
            every,
            spec,
            attrs,
            flush_every=config.output.flush_every,
            checkpoint=checkpoint_path(output),
            resume_from=None if point is None else step0 * dt,
        )
    callbacks = [BlowupGuard(check_interval(dt, every), config.solver.max_strain)]
    callbacks += [spec.average] if spec.average is not None else []  # before the writer
    callbacks.append(writer)
    if config.stop.bundled_for is not None:
        since = None if output is None or not step0 else _bundled_since(output, step0 * dt, config)
        tips = scene.offsets[1:] - 1
        stop = config.stop
        callbacks.append(BundleStop(every, tips, stop.bundle_distance, stop.bundled_for, since))
    show = config.output.progress if config.output.progress is not None else interactive()
    if show:
        callbacks.append(Progress(max(1, n_steps // 500), n_steps * dt))
    else:  # a line in the log at each batch written
        callbacks.append(ProgressLog(every * config.output.flush_every, n_steps * dt))
    sim = Simulation(model, stepper, dt, n_steps, state, step0=step0, callbacks=callbacks)
    sim.run()
    if output is None:
        return writer.dataset(attrs)
    with xr.open_dataset(output, engine="h5netcdf") as ds:
        return ds.load()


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


def _starting_point(config: Config, output: str | Path, config_yaml: str, scene):
    """Where a run into ``output`` starts: (None: at t = 0, or the checkpoint (step, X, D,
    P, stepper memory) of the result it resumes or branches from; attributes to add)."""
    if Path(output).exists() and config.resume and _killed_before_first_batch(output):
        Path(output).unlink()  # it holds no frame: nothing to resume, start afresh
    exists = Path(output).exists()
    if exists and config.resume:
        return _resume_point(output, config_yaml), {}
    if exists and not config.output.overwrite:
        raise ConfigError(
            f"{output} exists: pass resume=true to continue that run from its checkpoint, "
            "or output.overwrite=true to replace it"
        )
    if config.branch_from is None:
        return None, {}
    point = _branch(config.branch_from, output, config_yaml, scene)
    t = point[0] * config.solver.dt
    return point, {"branched_from": str(config.branch_from), "branched_at_s": t}


def _full(config_yaml: str) -> dict:
    """A stored config completed with the defaults of keys added since it was written."""
    stored = OmegaConf.merge(OmegaConf.structured(Config), OmegaConf.create(config_yaml))
    return OmegaConf.to_container(stored)


def _comparable(config_yaml: str) -> dict:
    """A stored config, completed with the defaults of keys added since it was written,
    without the keys a resumed run may change."""
    c = _full(config_yaml)
    for key in ("t_end", "resume", "stop", "branch_from"):  # not how to get there
        c.pop(key, None)
    c.get("output", {}).pop("overwrite", None)
    c.get("output", {}).pop("progress", None)
    c.get("output", {}).pop("flush_every", None)
    c.get("output", {}).get("flux", {}).pop("radii", None)  # checked by _resume_point
    c.get("output", {}).get("flux", {}).pop("average_every", None)  # a measurement's cadence
    solver = c.get("solver", {})
    # the cap on the implicit clusters' growth decides only how a substep in trouble is
    # remedied (more implicit or a shorter substep), as the stepper's other internal limits
    # do: a long run may raise it when it resumes
    solver.pop("merge", None)
    solver.pop("backend", None)  # the same sums on another device: a run may move
    for key, integrator in _READ_ONLY_BY.items():
        if solver.get("integrator") != integrator:
            solver.pop(key, None)  # a default that changed since cannot change the run
    return c


_READ_ONLY_BY = {
    "block": "implicit",
    "refresh": "implicit",
    "tolerance": "adaptive",
}


def _bundled_since(output: str | Path, t_resume: float, config: Config) -> float | None:
    """When the tips of a resumed run last came together, from its frames before
    ``t_resume`` (s), as :class:`BundleStop` saw them."""
    with xr.open_dataset(output, engine="h5netcdf") as ds:
        kept = ds.time.values < t_resume - 1e-9 * config.solver.dt
        t, tips = ds.time.values[kept], ds.tip.values[kept]
    return bundled_since(t, tips, config.stop.bundle_distance)


def _killed_before_first_batch(output: str | Path) -> bool:
    """Whether ``output`` was created but holds no frame and no checkpoint."""
    if checkpoint_path(output).exists():
        return False
    try:
        with xr.open_dataset(output, engine="h5netcdf") as ds:
            return ds.sizes.get("time", 0) == 0
    except (OSError, ValueError):
        return False  # not a result of ours: leave it to the refusal below


def _resume_point(output: str | Path, config_yaml: str):
    ckpt = checkpoint_path(output)
    if not ckpt.exists():
        raise ConfigError(f"cannot resume {output}: no checkpoint {ckpt} beside it")
    changed = _changes(_stored_config(output), config_yaml)
    if changed:
        raise ConfigError(
            f"cannot resume {output}: it was made with a different configuration ({changed}; "
            "on resume only t_end, stop, output.flush_every and solver.merge may change, and "
            "output.flux.radii be set where none were recorded): set those keys as they were, "
            "or start afresh"
        )
    return load_checkpoint(ckpt)


def _branch(source: str | Path, output: str | Path, config_yaml: str, scene):
    """Start ``output`` as a copy of the run ``source`` (a job directory or result file) up
    to its checkpoint, and return that checkpoint.  The two runs must be the same but for
    polymorph and motor schedules, and a schedule that differs must begin after the
    checkpoint in both: then the copy is exactly what this run would have computed."""
    src = Path(source)
    if src.is_dir():
        src = src / Path(output).name
    ckpt = checkpoint_path(src)
    if not (src.exists() and ckpt.exists()):
        raise ConfigError(
            f"branch_from={source}: no result with a checkpoint there ({src} and {ckpt})"
        )
    stored = _stored_config(src)
    changed = _changes(stored, config_yaml, free=_SCHEDULES)
    if changed:
        raise ConfigError(
            f"branch_from={source}: that run differs in more than its schedules ({changed}; "
            "a branch may change only polymorph.* and motor.schedule, follow_polymorph)"
        )
    step, X, D, P, memory = load_checkpoint(ckpt)
    their_config = to_config(OmegaConf.create(stored))
    t = step * their_config.solver.dt
    theirs = build_scene_from(their_config).flagella
    for i, (a, b) in enumerate(zip(theirs, scene.flagella, strict=True)):
        events = (_schedules(a), _schedules(b))
        first = min(_first_event(a), _first_event(b))
        if events[0] != events[1] and first <= t:
            raise ConfigError(
                f"branch_from={source}: flagellum {i}'s polymorph or motor schedule differs "
                f"from that run's and begins at {first:g} s, not after its checkpoint at "
                f"{t:g} s: branch from a run checkpointed before {first:g} s"
            )
    Path(output).parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(src, output)
    shutil.copyfile(ckpt, checkpoint_path(output))
    log.info("branched from %s at t = %g s", src, t)
    return step, X, D, P, memory


# the keys of what happens at set times: a branch may change them where they begin later
_SCHEDULES = ("polymorph", "motor.schedule", "motor.follow_polymorph")


def _schedules(flagellum) -> tuple:
    motor = flagellum.motor.schedule if flagellum.motor is not None else ()
    return flagellum.polymorph, motor


def _first_event(flagellum) -> float:
    """When the first of a flagellum's polymorph and motor steps begins (s; inf: none)."""
    polymorph, motor = _schedules(flagellum)
    times = [t for t, _ in motor] + list(polymorph.times if polymorph is not None else ())
    return min(times, default=math.inf)


def _stored_config(result: str | Path) -> str:
    with xr.open_dataset(result, engine="h5netcdf") as ds:
        return ds.attrs.get("config", "")


def _changes(stored: str, config_yaml: str, free: tuple[str, ...] = ()) -> str:
    """What differs between a stored config and this one ('' if nothing) where it decides
    how a run steps, leaving out the dotted keys ``free``."""
    was, now = _comparable(stored), _comparable(config_yaml)
    radii = [_full(c)["output"]["flux"]["radii"] for c in (stored, config_yaml)]
    if radii[0] and radii[0] != radii[1]:  # a result that records none may start to
        was["output"]["flux"]["radii"], now["output"]["flux"]["radii"] = radii
    differences = _differences(was, now)
    kept = [d for d in differences if not any(d[0] == k or d[0].startswith(k + ".") for k in free)]
    return ", ".join(f"{k} = {a!r} there, {b!r} now" for k, a, b in kept)


def _differences(a: dict, b: dict, prefix: str = "") -> list[tuple[str, Any, Any]]:
    """(dotted key, value in a, value in b) wherever two nested configs differ."""
    out = []
    for key in sorted(set(a) | set(b), key=str):
        x, y = a.get(key), b.get(key)
        if isinstance(x, dict) and isinstance(y, dict):
            out += _differences(x, y, f"{prefix}{key}.")
        elif x != y:
            out.append((f"{prefix}{key}", x, y))
    return out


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
