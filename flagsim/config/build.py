"""From configuration to plain model objects: validation and the scene builder.

The physics never sees an OmegaConf object: :func:`to_config` turns whatever the user gave
(a dict, a DictConfig, a :class:`Config`) into a validated :class:`Config` dataclass, and
:func:`build_scene_from` turns that into a :class:`~flagsim.model.scene.Scene`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from flagsim.config.schema import Config
from flagsim.dynamics.steppers import STEPPERS
from flagsim.hydro import Disk
from flagsim.model.flagellum import Flagellum
from flagsim.model.motor import Motor
from flagsim.model.polymorph import TABLE_I
from flagsim.model.scene import Fluid, Scene, build_scene

LAYOUTS = ("single",)


class ConfigError(ValueError):
    """A configuration that cannot run; the message names every offending key."""


def to_config(cfg: Config | DictConfig | dict[str, Any] | None = None) -> Config:
    """Merge ``cfg`` over the schema defaults and validate it."""
    base = OmegaConf.structured(Config)
    try:
        if cfg is not None:
            if isinstance(cfg, Config):
                cfg = OmegaConf.structured(cfg)
            base = OmegaConf.merge(base, cfg)
        config = OmegaConf.to_object(base)
    except OmegaConfBaseException as e:
        raise ConfigError(f"invalid configuration: {e}") from None
    check(config)
    return config


def check(c: Config) -> None:
    """Raise :class:`ConfigError` listing every value that cannot make a valid run."""
    errors: list[str] = []

    def positive(key: str, value: float) -> None:
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            errors.append(f"{key} must be a positive number, got {value!r}")

    fil, hook = c.flagellum.filament, c.flagellum.hook
    for key in ("length", "bend", "twist", "shear", "stretch", "ramp"):
        positive(f"flagellum.filament.{key}", getattr(fil, key))
    for key in ("length", "bend_ratio", "twist_ratio"):
        positive(f"flagellum.hook.{key}", getattr(hook, key))
    if fil.form not in TABLE_I:
        errors.append(
            f"flagellum.filament.form: unknown form {fil.form!r}; known: {', '.join(TABLE_I)}"
        )
    if hook.length >= fil.length:
        errors.append(
            f"flagellum.hook.length ({hook.length} um) must be shorter than "
            f"flagellum.filament.length ({fil.length} um)"
        )
    if not math.isfinite(c.motor.rate):
        errors.append(f"motor.rate must be finite, got {c.motor.rate!r}")
    if c.scene.layout not in LAYOUTS:
        errors.append(
            f"scene.layout: unknown layout {c.scene.layout!r}; known: {', '.join(LAYOUTS)}"
        )
    positive("fluid.viscosity", c.fluid.viscosity)
    positive("fluid.drag", c.fluid.drag)
    positive("discretization.ds", c.discretization.ds)
    positive("discretization.eps_over_ds", c.discretization.eps_over_ds)
    if c.discretization.eps is not None:
        positive("discretization.eps", c.discretization.eps)
    if c.discretization.ds > 0 and c.discretization.ds > 0.5 * (fil.length + hook.length):
        errors.append(
            f"discretization.ds ({c.discretization.ds} um) leaves fewer than two segments on "
            f"a {fil.length + hook.length} um flagellum"
        )
    positive("solver.dt", c.solver.dt)
    if c.solver.integrator not in STEPPERS:
        errors.append(
            f"solver.integrator: unknown {c.solver.integrator!r}; known: {', '.join(STEPPERS)}"
        )
    if not (math.isfinite(c.t_end) and c.t_end >= 0):
        errors.append(f"t_end must be a non-negative number of seconds, got {c.t_end!r}")
    positive("output.every", c.output.every)
    positive("output.flux.radius", c.output.flux.radius)
    for key in ("center", "normal"):
        v = getattr(c.output.flux, key)
        if v is not None and len(v) != 3:
            errors.append(f"output.flux.{key} must have 3 components, got {list(v)}")
    if c.output.flux.normal is not None and not np.any(np.asarray(c.output.flux.normal)):
        errors.append("output.flux.normal must be a non-zero vector")
    if errors:
        raise ConfigError("invalid configuration:\n  - " + "\n  - ".join(errors))


def blob_size(c: Config) -> float:
    """eps in um: discretization.eps if given, else eps_over_ds * ds."""
    d = c.discretization
    return d.eps if d.eps is not None else d.eps_over_ds * d.ds


def flagella_from(c: Config) -> list[Flagellum]:
    """The plain flagellum descriptions of the scene."""
    fil, hook = c.flagellum.filament, c.flagellum.hook
    motor = Motor(rate=c.motor.rate, tether_reaction_on_fluid=c.motor.tether_reaction_on_fluid)
    return [
        Flagellum(
            form=TABLE_I[fil.form],
            filament_length=fil.length,
            hook_length=hook.length,
            bend=fil.bend,
            twist=fil.twist,
            shear=fil.shear,
            stretch=fil.stretch,
            hook_bend=fil.bend * hook.bend_ratio,
            hook_twist=fil.twist * hook.twist_ratio,
            ramp=fil.ramp,
            motor=motor,
        )
    ]


def build_scene_from(c: Config) -> Scene:
    """The packed scene the configuration describes."""
    return build_scene(
        flagella_from(c),
        ds=c.discretization.ds,
        eps=blob_size(c),
        fluid=Fluid(viscosity=c.fluid.viscosity, drag=c.fluid.drag),
    )


def flux_disk(c: Config, scene: Scene) -> Disk:
    """The flux disk: configured, or centred on the mean motor axis beyond the reference tip."""
    f = c.output.flux
    motors = [fl.motor for fl in scene.flagella if fl.motor is not None]
    axis = np.mean([m.axis for m in motors], axis=0) if motors else np.array([0.0, 0.0, 1.0])
    normal = np.asarray(f.normal if f.normal is not None else axis, float)
    normal /= np.linalg.norm(normal)
    if f.center is not None:
        center = np.asarray(f.center, float)
    else:
        base = np.mean([m.position for m in motors], axis=0) if motors else scene.X0[0]
        reach = np.max((scene.X0 - base) @ normal)
        center = base + (reach + f.offset) * normal
    return Disk(center=tuple(center), normal=tuple(normal), radius=f.radius)
