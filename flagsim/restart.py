"""Where a run into a result file starts: afresh, from that result's checkpoint (resume),
or from another run's (branch); and what a resumed or branched run may change.

A run repeats the uninterrupted one bit for bit from a checkpoint
(:class:`~flagsim.simulation.checkpoint.Checkpoint`) when everything that decides how it
steps is as it was: :func:`starting_point` compares the stored config with this one and
refuses, naming the keys, where they differ.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import shutil
from pathlib import Path
from typing import Any

import xarray as xr
from omegaconf import OmegaConf

from flagsim.config.build import ConfigError, build_scene_from, to_config
from flagsim.config.schema import Config
from flagsim.simulation.checkpoint import Checkpoint, checkpoint_path
from flagsim.simulation.stops import bundled_since as tips_bundled_since

log = logging.getLogger("flagsim")


def starting_point(
    config: Config, output: str | Path, config_yaml: str, scene
) -> tuple[Checkpoint | None, dict]:
    """Where a run into ``output`` starts: (None: at t = 0, or the checkpoint of the result
    it resumes or branches from; the result attributes that say so)."""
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
    point, their_dt = _branch(config.branch_from, output, config_yaml, scene, config.solver.dt)
    t = point.step * config.solver.dt
    more = {"branched_from": str(config.branch_from), "branched_at_s": t}
    return point, more | ({"branched_dt_s": their_dt} if their_dt != config.solver.dt else {})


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
    solver.pop("retries", None)  # how a failure is remedied, not how the run steps
    for key, integrators in _READ_ONLY_BY.items():
        if solver.get("integrator") not in integrators:
            solver.pop(key, None)  # a default that changed since cannot change the run
    return c


_READ_ONLY_BY = {  # the solver keys only these integrators read
    "block": ("implicit",),
    "refresh": ("implicit",),
    "tolerance": ("adaptive",),
    "operator": ("implicit",),
    "implicit": ("implicit",),
}


def bundled_since(output: str | Path, t_resume: float, config: Config) -> float | None:
    """When the tips of a resumed run last came together (s; None: they are apart), from
    its frames before ``t_resume`` (s), as :class:`~flagsim.simulation.stops.BundleStop`
    saw them."""
    with xr.open_dataset(output, engine="h5netcdf") as ds:
        kept = ds.time.values < t_resume - 1e-9 * config.solver.dt
        t, tips = ds.time.values[kept], ds.tip.values[kept]
    return tips_bundled_since(t, tips, config.stop.bundle_distance)


def _killed_before_first_batch(output: str | Path) -> bool:
    """Whether ``output`` was created but holds no frame and no checkpoint."""
    if checkpoint_path(output).exists():
        return False
    try:
        with xr.open_dataset(output, engine="h5netcdf") as ds:
            return ds.sizes.get("time", 0) == 0
    except (OSError, ValueError):
        return False  # not a result of ours: leave it to the refusal below


def _resume_point(output: str | Path, config_yaml: str) -> Checkpoint:
    ckpt = checkpoint_path(output)
    if not ckpt.exists():
        raise ConfigError(f"cannot resume {output}: no checkpoint {ckpt} beside it")
    changed = _changes(_stored_config(output), config_yaml)
    if changed:
        raise ConfigError(
            f"cannot resume {output}: it was made with a different configuration ({changed}; "
            "on resume only t_end, stop, output.flush_every, solver.merge and solver.retries "
            "may change, and output.flux.radii be set where none were recorded): set those "
            "keys as they were, "
            "or start afresh"
        )
    return Checkpoint.load(ckpt)


def _branch(
    source: str | Path, output: str | Path, config_yaml: str, scene, dt: float
) -> tuple[Checkpoint, float]:
    """Start ``output`` as a copy of the run ``source`` (a job directory or result file) up
    to its checkpoint, and return that checkpoint, its step counted in this run's ``dt``
    (s), and the source's dt.  The two runs must be the same but for polymorph and motor
    schedules and the step: a schedule that differs must begin after the checkpoint in
    both, and then the copy is exactly what this run would have computed at the source's
    step.  A step that differs must divide the checkpoint's time: a run that blew up goes
    on from its last checkpoint at a shorter step."""
    src = Path(source)
    if src.is_dir():
        src = src / Path(output).name
    ckpt = checkpoint_path(src)
    if not (src.exists() and ckpt.exists()):
        raise ConfigError(
            f"branch_from={source}: no result with a checkpoint there ({src} and {ckpt})"
        )
    stored = _stored_config(src)
    changed = _changes(stored, config_yaml, free=(*_SCHEDULES, "solver.dt"))
    if changed:
        raise ConfigError(
            f"branch_from={source}: that run differs in more than its schedules and step "
            f"({changed}; a branch may change only polymorph.*, motor.schedule, "
            "motor.follow_polymorph and solver.dt)"
        )
    point = Checkpoint.load(ckpt)
    their_config = to_config(OmegaConf.create(stored))
    their_dt = point.dt or their_config.solver.dt  # a run that went on at a shorter step
    t = point.step * their_dt
    step = round(t / dt)
    if abs(step * dt - t) > 1e-9 * dt:
        raise ConfigError(
            f"branch_from={source}: solver.dt = {dt:g} s does not divide the time of its "
            f"checkpoint, {t:g} s: take a step that does, such as {their_dt / 2:g} s"
        )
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
    return dataclasses.replace(point, step=step, dt=dt), their_dt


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
