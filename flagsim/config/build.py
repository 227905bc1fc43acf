"""From configuration to plain model objects: validation and the scene builder.

The physics never sees an OmegaConf object: :func:`to_config` turns whatever the user gave
(a dict, a DictConfig, a :class:`Config`) into a validated :class:`Config` dataclass, and
:func:`build_scene_from` turns that into a :class:`~flagsim.model.scene.Scene`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from flagsim.config.layouts import LAYOUTS
from flagsim.config.schema import Config, FlagellumSlot
from flagsim.hydro import Disk
from flagsim.kernels.contact import close_pairs
from flagsim.model.body import Body, Mount, check_mount, check_outside
from flagsim.model.flagellum import Flagellum
from flagsim.model.geometry import reference_rod
from flagsim.model.motor import Motor, align_z, align_z_quaternion, cell_body
from flagsim.model.polymorph import Form, PolymorphSchedule
from flagsim.model.scene import Contact, Fluid, Scene, build_scene, moved


class ConfigError(ValueError):
    """A configuration that cannot run; the message names every offending key."""


def _plain(value: Any) -> Any:
    """numpy scalars and arrays inside a dict config -> Python numbers and lists."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    return value


def to_config(cfg: Config | DictConfig | dict[str, Any] | None = None) -> Config:
    """Merge ``cfg`` over the schema defaults and validate it."""
    base = OmegaConf.structured(Config)
    try:
        if cfg is not None:
            if isinstance(cfg, Config):
                cfg = OmegaConf.structured(cfg)
            elif isinstance(cfg, DictConfig):
                # plain data: a key Hydra's +key=value added beside the schema's is then
                # refused by the merge, naming it, instead of riding along unread
                cfg = OmegaConf.to_container(cfg, resolve=True)
            else:
                cfg = _plain(cfg)
            base = OmegaConf.merge(base, cfg)
        config = OmegaConf.to_object(base)
    except OmegaConfBaseException as e:
        raise ConfigError(f"invalid configuration: {e}") from None
    check(config)
    return config


def check(c: Config) -> None:
    """Raise :class:`ConfigError` listing every value that cannot make a valid run."""
    errors = c.problems()
    if errors:
        raise ConfigError("invalid configuration:\n  - " + "\n  - ".join(errors))


def _schedule(c: Config, forms: dict[str, Form]) -> PolymorphSchedule | None:
    pm = c.polymorph
    if pm.times is not None:
        times = list(pm.times)
    elif pm.start is not None:
        times = [pm.start + i * pm.interval for i in range(len(pm.sequence))]
    else:
        return None
    return PolymorphSchedule(
        tuple((t, forms[name]) for t, name in zip(times, pm.sequence, strict=True)),
        kink_speed=pm.kink_speed,
    )


def _motor_schedule(c: Config, rate: float, rest: Form, poly: PolymorphSchedule | None):
    """The motor's steps: of its rate, or of a constant-torque motor's torque (``rate`` is
    then that torque, g um^2/s^2)."""
    if c.motor.schedule:
        return tuple((st.time, st.rate) for st in c.motor.schedule)
    if poly is not None and c.motor.follow_polymorph:
        return tuple((t, rate * f.handedness / rest.handedness) for t, f in poly.transitions)
    return ()


def placements_from(c: Config, rest: Flagellum) -> list:
    """(position, axis) of each motor from the layout, then the per-flagellum entries."""
    sc = c.scene

    def tip():  # the reference flagellum's free end in its motor frame
        d = c.discretization
        ref = reference_rod(
            rest.form, rest.hook_length, rest.filament_length, d.ds, rest.ramp, d.hook_ds
        )
        return ref.X[-1]

    try:
        places = LAYOUTS[sc.layout].place(sc, tip, lambda: c.body)
    except ValueError as e:
        raise ConfigError(str(e)) from None
    out = []
    for i, (pos, axis) in enumerate(places):
        slot = sc.flagella[i] if i < len(sc.flagella) else None
        if slot is not None and slot.position is not None:
            pos = tuple(slot.position)
        if slot is not None and slot.axis is not None:
            axis = tuple(np.asarray(slot.axis, float) / np.linalg.norm(slot.axis))
        out.append((pos, axis))
    return out


def flagella_from(c: Config) -> list[Flagellum]:
    """The plain flagellum descriptions of the scene."""
    fil, hook = c.flagellum.filament, c.flagellum.hook
    forms = c.polymorph.all_forms()
    shared = Flagellum(
        form=forms[fil.form],
        filament_length=fil.length,
        hook_length=hook.length,
        bend=fil.bend,
        twist=fil.twist,
        shear=fil.shear,
        stretch=fil.stretch,
        hook_bend=fil.bend * hook.bend_ratio,
        hook_twist=fil.twist * hook.twist_ratio,
        ramp=fil.ramp,
    )
    poly = _schedule(c, forms)
    cycling = (
        set(range(c.scene.count())) if c.polymorph.flagella is None else set(c.polymorph.flagella)
    )
    flagella = []
    for i, (pos, axis) in enumerate(placements_from(c, shared)):
        slot = c.scene.flagella[i] if i < len(c.scene.flagella) else FlagellumSlot()
        form = forms[slot.form] if slot.form is not None else shared.form
        rate = slot.rate if slot.rate is not None else c.motor.rate
        mine = poly if i in cycling else None
        torque = None if c.motor.torque is None else PN_NM * c.motor.torque
        motor = Motor(
            position=tuple(float(x) for x in pos),
            axis=tuple(float(x) for x in axis),
            rate=0.0 if rate is None else rate,  # a constant-torque motor starts at rest
            tether_reaction_on_fluid=c.motor.tether_reaction_on_fluid,
            body_radius=c.motor.body_radius,
            schedule=_motor_schedule(c, rate if torque is None else torque, form, mine),
            torque=torque,
            response_time=c.motor.response_time,
        )
        flagella.append(
            dataclasses.replace(
                shared,
                form=form,
                filament_length=_pick(slot.filament_length, shared.filament_length),
                hook_length=_pick(slot.hook_length, shared.hook_length),
                hook_bend=fil.bend * _pick(slot.hook_bend_ratio, hook.bend_ratio),
                motor=motor,
                polymorph=mine,
            )
        )
    return flagella


def _pick(value, default):
    return default if value is None else value


def tracer_points(c: Config, scene: Scene) -> np.ndarray:
    """Initial tracer positions (T, 3) um: explicit, or seeded about the mean motor axis."""
    tr = c.tracers
    if tr.points is not None:
        return np.asarray(tr.points, float).reshape(-1, 3)
    if tr.count == 0:
        return np.zeros((0, 3))
    motors = [fl.motor for fl in scene.flagella if fl.motor is not None]
    base = np.mean([m.position for m in motors], axis=0)
    axis = np.mean([m.axis for m in motors], axis=0)
    axis /= np.linalg.norm(axis)
    height = tr.height if tr.height is not None else float(np.max((scene.X0 - base) @ axis))
    rng = np.random.default_rng(tr.seed)
    r = tr.radius * np.sqrt(rng.random(tr.count))
    th = 2 * np.pi * rng.random(tr.count)
    z = height * rng.random(tr.count)
    Q = align_z(axis)
    local = np.stack([r * np.cos(th), r * np.sin(th), z], axis=1)
    return base + local @ Q.T


PN = 1e-3  # g um/s^2 per pN
PN_NM = 1e-6  # g um^2/s^2 per pN nm


def body_from(c: Config, flagella: list[Flagellum]) -> Body | None:
    """The cell body with a mount under each flagellum's motor (body frame: centred on
    body.center, the lab's axes before the turn onto body.axis), or None without one;
    ConfigError naming the flagellum whose motor is off the body's surface or points into
    it."""
    if not c.body.present:
        return None
    shape = c.body.shape_model()
    center = np.asarray(c.body.center, float)
    mounts = []
    for i, fl in enumerate(flagella):
        mount = Mount(
            tuple((np.asarray(fl.motor.position) - center).tolist()), tuple(fl.motor.axis)
        )
        try:
            check_mount(shape, mount, _motor_key(c, i))
        except ValueError as e:
            raise ConfigError(f"{e}: every motor sits on the cell body (body.*)") from None
        mounts.append(mount)
    return c.body.model(tuple(mounts))


def _motor_key(c: Config, i: int) -> str:
    """What places motor ``i``: its scene.flagella entry, else the layout."""
    slot = c.scene.flagella[i] if i < len(c.scene.flagella) else None
    if slot is not None and slot.position is not None:
        return f"scene.flagella[{i}]"
    return f"flagellum {i} (scene.layout = {c.scene.layout})"


def _check_outside_body(c: Config, scene: Scene) -> None:
    """Refuse flagella whose reference shapes start inside the cell body (their motor
    nodes sit on its surface)."""
    if scene.body is None:
        return
    center = np.asarray(scene.body_center, float)
    for f in range(scene.n_flagella):
        points = scene.view(scene.X0, f)[1:] - center
        try:
            check_outside(scene.body, points, f"flagellum {f}'s points", 1e-9)
        except ValueError as e:
            raise ConfigError(
                f"{e}: place its motor elsewhere on the body ({_motor_key(c, f)}, or "
                "body.tilt) or point its axis further out"
            ) from None


def build_scene_from(c: Config) -> Scene:
    """The packed scene the configuration describes."""
    flagella = flagella_from(c)
    body = c.body
    scene = build_scene(
        flagella,
        ds=c.discretization.ds,
        eps=c.discretization.blob(),
        fluid=Fluid(viscosity=c.fluid.viscosity, drag=c.fluid.drag),
        contact=Contact(stiffness=c.contact.stiffness, distance=c.contact.distance),
        hook_ds=c.discretization.hook_ds,
        body=body_from(c, flagella),
        body_center=tuple(body.center),
        body_free=body.free,
    )
    if scene.body is not None:
        scene = dataclasses.replace(
            scene,
            body_force=tuple(PN * np.asarray(body.force, float)),
            body_torque=tuple(PN_NM * np.asarray(body.torque, float)),
        )
    _check_apart(scene)
    _check_outside_body(c, scene)
    try:
        cell_body([fl.motor for fl in scene.flagella if fl.motor and fl.motor.body_radius > 0])
    except ValueError as e:
        raise ConfigError(
            f"motor.body_radius: {e}; place the motors so they face one way"
        ) from None
    if scene.body is not None:
        scene = moved(scene, align_z(body.axis), align_z_quaternion(body.axis))
    return dataclasses.replace(scene, tracers0=tracer_points(c, scene))


def _check_apart(scene: Scene) -> None:
    """Refuse flagella whose reference shapes come within the contact distance D_m: the
    repulsion would fling them apart on the first steps."""
    if scene.n_flagella < 2:
        return
    dm = scene.contact.distance
    pairs = close_pairs(scene.X0, scene.owner, dm)
    if pairs.shape[0] == 0:
        return
    d = np.linalg.norm(scene.X0[pairs[:, 0]] - scene.X0[pairs[:, 1]], axis=1)
    i, j = pairs[int(np.argmin(d))]
    raise ConfigError(
        f"flagella {scene.owner[i]} and {scene.owner[j]} overlap at the start: points "
        f"{d.min():.3g} um apart, within the contact distance contact.distance = {dm} um.  "
        "Place them further apart (scene.radius, scene.separation, scene.tip_distance or "
        "scene.flagella[i].position)."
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
