"""From configuration to plain model objects: validation and the scene builder.

The physics never sees an OmegaConf object: :func:`to_config` turns whatever the user gave
(a dict, a DictConfig, a :class:`Config`) into a validated :class:`Config` dataclass, and
:func:`build_scene_from` turns that into a :class:`~flagsim.model.scene.Scene`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from flagsim.config.schema import Config, FlagellumSlot
from flagsim.dynamics.integrators import INTEGRATORS
from flagsim.hydro import Disk
from flagsim.kernels.contact import close_pairs
from flagsim.model import layouts
from flagsim.model.flagellum import Flagellum
from flagsim.model.geometry import reference_rod
from flagsim.model.motor import Motor, align_z, cell_body
from flagsim.model.polymorph import TABLE_I, Form, PolymorphSchedule
from flagsim.model.scene import Contact, Fluid, Scene, build_scene

LAYOUTS = ("single", "ring", "parallel", "angled", "central", "list")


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


FORM_KEYS = ("pitch", "radius", "handedness")


def forms_from(c: Config) -> dict[str, Form]:
    """Table I plus the user's forms (polymorph.forms), by name (pitch omitted: .inf)."""
    custom = {
        name: Form(name, float(f.get("pitch", math.inf)), float(f["radius"]), int(f["handedness"]))
        for name, f in c.polymorph.forms.items()
    }
    return {**TABLE_I, **custom}


def _check_form(name: str, f: Any, errors: list[str]) -> None:
    key = f"polymorph.forms.{name}"
    if not isinstance(f, dict):
        errors.append(f"{key} must be a mapping {{pitch, radius, handedness}}, got {f!r}")
        return
    for k in sorted(set(f) - set(FORM_KEYS)):
        errors.append(f"{key}: unknown key {k!r}; a form has {', '.join(FORM_KEYS)}")
    for k in ("radius", "handedness"):
        if k not in f:
            errors.append(f"{key}.{k} is missing")
    radius, pitch = f.get("radius", 0.0), f.get("pitch", math.inf)
    numbers = all(isinstance(v, int | float) and not isinstance(v, bool) for v in (radius, pitch))
    if not numbers or not (math.isfinite(radius) and radius >= 0):
        errors.append(f"{key}.radius must be a number >= 0 (0: straight), got {radius!r}")
    elif not pitch > 0:
        errors.append(f"{key}.pitch must be a positive number (or .inf), got {pitch!r}")
    elif radius > 0 and not math.isfinite(pitch):
        errors.append(f"{key}.pitch must be finite for a helix (radius {radius} um > 0)")
    if f.get("handedness", -1) not in (-1, 1):
        errors.append(f"{key}.handedness must be -1 or +1, got {f['handedness']!r}")


def n_flagella(c: Config) -> int:
    layout = c.scene.layout
    return {"single": 1, "ring": c.scene.n, "parallel": 2, "angled": 2, "central": 4}.get(
        layout, len(c.scene.flagella)
    )


def check(c: Config) -> None:
    """Raise :class:`ConfigError` listing every value that cannot make a valid run."""
    errors: list[str] = []

    def positive(key: str, value: float) -> None:
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            errors.append(f"{key} must be a positive number, got {value!r}")

    def vector(key: str, v) -> None:
        if v is not None and (len(v) != 3 or not all(math.isfinite(x) for x in v)):
            errors.append(f"{key} must have 3 finite components, got {list(v)}")

    fil, hook = c.flagellum.filament, c.flagellum.hook
    for key in ("length", "bend", "twist", "shear", "stretch", "ramp"):
        positive(f"flagellum.filament.{key}", getattr(fil, key))
    for key in ("length", "bend_ratio", "twist_ratio"):
        positive(f"flagellum.hook.{key}", getattr(hook, key))
    for name, f in c.polymorph.forms.items():
        _check_form(name, f, errors)
    if errors:  # the forms below need well-formed entries
        raise ConfigError("invalid configuration:\n  - " + "\n  - ".join(errors))
    forms = forms_from(c)

    def known_form(key: str, name: str) -> None:
        if name not in forms:
            errors.append(f"{key}: unknown form {name!r}; known: {', '.join(forms)}")

    known_form("flagellum.filament.form", fil.form)
    scheduled = c.polymorph.start is not None or c.polymorph.times is not None
    if scheduled and fil.form in forms and forms[fil.form].radius == 0:
        errors.append(
            f"polymorph: a schedule scales the rest form's curvature, but the rest form "
            f"{fil.form!r} (flagellum.filament.form) is straight; start from a helical form"
        )
    if hook.length >= fil.length:
        errors.append(
            f"flagellum.hook.length ({hook.length} um) must be shorter than "
            f"flagellum.filament.length ({fil.length} um)"
        )
    if not (math.isfinite(c.motor.body_radius) and c.motor.body_radius >= 0):
        errors.append(f"motor.body_radius must be >= 0 um, got {c.motor.body_radius!r}")
    elif c.motor.body_radius > 0 and not c.motor.tether_reaction_on_fluid:
        errors.append(
            "motor.body_radius puts the tether's reaction into the fluid at a cell body, but "
            "motor.tether_reaction_on_fluid=false keeps it out: set one of them"
        )
    if not math.isfinite(c.motor.rate):
        errors.append(f"motor.rate must be finite, got {c.motor.rate!r}")
    times = [st.time for st in c.motor.schedule]
    if times != sorted(times):
        errors.append(f"motor.schedule times must increase, got {times}")

    sc = c.scene
    if sc.layout not in LAYOUTS:
        errors.append(f"scene.layout: unknown layout {sc.layout!r}; known: {', '.join(LAYOUTS)}")
    if sc.layout == "ring" and sc.n < 1:
        errors.append(f"scene.n must be at least 1, got {sc.n}")
    if sc.layout == "ring":
        positive("scene.radius", sc.radius)
    if sc.layout in ("parallel", "angled"):
        positive("scene.separation", sc.separation)
    if sc.layout == "angled" and not abs(sc.half_angle) < 90:
        errors.append(f"scene.half_angle must lie within (-90, 90) degrees, got {sc.half_angle}")
    if sc.layout == "central":
        positive("scene.tip_distance", sc.tip_distance)
    if sc.layout == "list" and not sc.flagella:
        errors.append("scene.layout = list needs scene.flagella: one entry per flagellum")
    n = n_flagella(c)
    if sc.layout != "list" and len(sc.flagella) > n:
        errors.append(
            f"scene.flagella has {len(sc.flagella)} entries but layout {sc.layout!r} places {n}"
        )
    for i, slot in enumerate(sc.flagella):
        key = f"scene.flagella[{i}]"
        vector(f"{key}.position", slot.position)
        vector(f"{key}.axis", slot.axis)
        if slot.axis is not None and not any(slot.axis):
            errors.append(f"{key}.axis must be a non-zero vector")
        if sc.layout == "list" and (slot.position is None or slot.axis is None):
            errors.append(f"{key} needs a position and an axis with layout = list")
        if slot.form is not None:
            known_form(f"{key}.form", slot.form)
        for name in ("filament_length", "hook_length", "hook_bend_ratio"):
            if getattr(slot, name) is not None:
                positive(f"{key}.{name}", getattr(slot, name))
        h = slot.hook_length if slot.hook_length is not None else hook.length
        L = slot.filament_length if slot.filament_length is not None else fil.length
        if h >= L:
            errors.append(f"{key}: hook ({h} um) must be shorter than the filament ({L} um)")

    pm = c.polymorph
    positive("polymorph.kink_speed", pm.kink_speed)
    positive("polymorph.interval", pm.interval)
    for i, name in enumerate(pm.sequence):
        known_form(f"polymorph.sequence[{i}]", name)
    if pm.times is not None:
        if len(pm.times) != len(pm.sequence):
            errors.append(
                f"polymorph.times has {len(pm.times)} entries for {len(pm.sequence)} forms in "
                "polymorph.sequence"
            )
        if list(pm.times) != sorted(pm.times):
            errors.append(f"polymorph.times must increase, got {list(pm.times)}")
    for i in pm.flagella or []:
        if not 0 <= i < n:
            errors.append(f"polymorph.flagella: index {i} is not one of the {n} flagella (from 0)")

    positive("contact.stiffness", c.contact.stiffness)
    positive("contact.distance", c.contact.distance)
    if c.tracers.count < 0:
        errors.append(f"tracers.count must be >= 0, got {c.tracers.count}")
    positive("tracers.radius", c.tracers.radius)
    for i, p in enumerate(c.tracers.points or []):
        vector(f"tracers.points[{i}]", p)
    positive("fluid.viscosity", c.fluid.viscosity)
    positive("fluid.drag", c.fluid.drag)
    d = c.discretization
    positive("discretization.ds", d.ds)
    positive("discretization.eps_over_ds", d.eps_over_ds)
    if d.eps is not None:
        positive("discretization.eps", d.eps)
    if d.hook_ds is not None:
        positive("discretization.hook_ds", d.hook_ds)
    if d.ds > 0 and d.ds > 0.5 * (fil.length + hook.length):
        errors.append(
            f"discretization.ds ({d.ds} um) leaves fewer than two segments on "
            f"a {fil.length + hook.length} um flagellum"
        )
    eps = blob_size(c)
    if 0 < c.motor.body_radius < eps:
        errors.append(
            f"motor.body_radius ({c.motor.body_radius} um) is smaller than the blob (eps = "
            f"{eps:.3g} um): a body smaller than the blob of the nodes it carries is not "
            "resolved (under a 0.8 um blob a 0.5 um body blew up at every step tried; "
            "docs/modelling.md, 'A cell body'): use motor.body_radius >= "
            f"{eps:.3g} or a smaller blob (discretization.eps_over_ds)"
        )
    positive("solver.dt", c.solver.dt)
    if c.solver.integrator not in INTEGRATORS:
        errors.append(
            f"solver.integrator: unknown {c.solver.integrator!r}; known: {', '.join(INTEGRATORS)}"
        )
    positive("solver.tolerance", c.solver.tolerance)
    if c.solver.block < 2:
        errors.append(f"solver.block must be at least 2 nodes, got {c.solver.block}")
    if c.solver.refresh < 1:
        errors.append(f"solver.refresh must be at least 1 step, got {c.solver.refresh}")
    if c.solver.merge < 1:
        errors.append(f"solver.merge must be at least 1 block, got {c.solver.merge}")
    if c.solver.precision not in ("float64", "float32"):
        errors.append(f"solver.precision: {c.solver.precision!r} is not float64 or float32")
    if c.solver.backend not in ("auto", "cpu", "cuda"):
        errors.append(f"solver.backend: {c.solver.backend!r} is not auto, cpu or cuda")
    if not (math.isfinite(c.t_end) and c.t_end >= 0):
        errors.append(f"t_end must be a non-negative number of seconds, got {c.t_end!r}")
    positive("output.every", c.output.every)
    positive("output.flux.radius", c.output.flux.radius)
    for r in c.output.flux.radii:
        positive("output.flux.radii", r)
    if c.output.flux.average_every is not None:
        positive("output.flux.average_every", c.output.flux.average_every)
    vector("output.flux.center", c.output.flux.center)
    vector("output.flux.normal", c.output.flux.normal)
    if c.output.flux.normal is not None and not any(c.output.flux.normal):
        errors.append("output.flux.normal must be a non-zero vector")
    if c.stop.bundled_for is not None:
        positive("stop.bundled_for", c.stop.bundled_for)
    positive("stop.bundle_distance", c.stop.bundle_distance)
    if errors:
        raise ConfigError("invalid configuration:\n  - " + "\n  - ".join(errors))


def blob_size(c: Config) -> float:
    """eps in um: discretization.eps if given, else eps_over_ds * ds."""
    d = c.discretization
    return d.eps if d.eps is not None else d.eps_over_ds * d.ds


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
    if c.motor.schedule:
        return tuple((st.time, st.rate) for st in c.motor.schedule)
    if poly is not None and c.motor.follow_polymorph:
        return tuple((t, rate * f.handedness / rest.handedness) for t, f in poly.transitions)
    return ()


def placements_from(c: Config, rest: Flagellum) -> list:
    """(position, axis) of each motor from the layout, then the per-flagellum entries."""
    sc = c.scene
    if sc.layout == "single":
        places = layouts.single()
    elif sc.layout == "ring":
        places = layouts.ring(sc.n, sc.radius)
    elif sc.layout == "parallel":
        places = layouts.angled(sc.separation, 0.0)
    elif sc.layout == "angled":
        places = layouts.angled(sc.separation, sc.half_angle)
    elif sc.layout == "central":
        ref = reference_rod(
            rest.form,
            rest.hook_length,
            rest.filament_length,
            c.discretization.ds,
            rest.ramp,
            c.discretization.hook_ds,
        )
        try:
            places = layouts.central(ref.X[-1], sc.tilt, sc.tip_distance)
        except ValueError as e:
            raise ConfigError(str(e)) from None
    else:
        places = [((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))] * len(sc.flagella)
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
    forms = forms_from(c)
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
        set(range(n_flagella(c))) if c.polymorph.flagella is None else set(c.polymorph.flagella)
    )
    flagella = []
    for i, (pos, axis) in enumerate(placements_from(c, shared)):
        slot = c.scene.flagella[i] if i < len(c.scene.flagella) else FlagellumSlot()
        form = forms[slot.form] if slot.form is not None else shared.form
        rate = slot.rate if slot.rate is not None else c.motor.rate
        mine = poly if i in cycling else None
        motor = Motor(
            position=tuple(float(x) for x in pos),
            axis=tuple(float(x) for x in axis),
            rate=rate,
            tether_reaction_on_fluid=c.motor.tether_reaction_on_fluid,
            body_radius=c.motor.body_radius,
            schedule=_motor_schedule(c, rate, form, mine),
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


def build_scene_from(c: Config) -> Scene:
    """The packed scene the configuration describes."""
    scene = build_scene(
        flagella_from(c),
        ds=c.discretization.ds,
        eps=blob_size(c),
        fluid=Fluid(viscosity=c.fluid.viscosity, drag=c.fluid.drag),
        contact=Contact(stiffness=c.contact.stiffness, distance=c.contact.distance),
        hook_ds=c.discretization.hook_ds,
    )
    _check_apart(scene)
    try:
        cell_body([fl.motor for fl in scene.flagella if fl.motor and fl.motor.body_radius > 0])
    except ValueError as e:
        raise ConfigError(
            f"motor.body_radius: {e}; place the motors so they face one way"
        ) from None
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
