"""Typed configuration schema (registered with Hydra's ConfigStore).

Every field has a type, a default from the paper (Table II) and its unit, so a misspelt key
or a wrong type fails at start-up naming the key.  Each section checks its own values
(its ``problems()``: messages naming the key), :meth:`Config.problems` those that span
sections.  Units: um, s, g.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from flagsim.config.checks import nonzero_vector, positive, vector
from flagsim.config.layouts import LAYOUTS
from flagsim.config.solver import solver_errors
from flagsim.dynamics.implicit import ImplicitControl
from flagsim.dynamics.integrators import INTEGRATORS
from flagsim.dynamics.operator import OperatorSettings
from flagsim.model.body import Body, Mount, Sphere, Spherocylinder, Spheroid, check_blob
from flagsim.model.motor import align_z
from flagsim.model.polymorph import TABLE_I, Form
from flagsim.simulation.stops import BUNDLE_UM

FORM_KEYS = ("pitch", "radius", "handedness")


@dataclass
class FilamentConfig:
    form: str = "normal"  # polymorphic form at rest: normal | semicoiled | curly1 (Table I)
    length: float = 9.0  # L_f, um
    bend: float = 0.0035  # a_1 = a_2, g um^3/s^2
    twist: float = 0.0035  # a_3, g um^3/s^2
    shear: float = 0.8  # b_1 = b_2, g um/s^2
    stretch: float = 0.8  # b_3, g um/s^2
    ramp: float = 2.0  # c of Eq. (2): helical radius ramps as R(1 - exp(-c (s - L_h)^2)), 1/um^2

    def problems(self) -> list[str]:
        keys = ("length", "bend", "twist", "shear", "stretch", "ramp")
        return [m for k in keys for m in positive(f"flagellum.filament.{k}", getattr(self, k))]


@dataclass
class HookConfig:
    length: float = 0.06  # L_h, um
    bend_ratio: float = 0.05  # hook bending modulus / filament's (paper: 1/20)
    twist_ratio: float = 1.0  # hook twist modulus / filament's (paper: 1)

    def problems(self) -> list[str]:
        keys = ("length", "bend_ratio", "twist_ratio")
        return [m for k in keys for m in positive(f"flagellum.hook.{k}", getattr(self, k))]


@dataclass
class FlagellumConfig:
    filament: FilamentConfig = field(default_factory=FilamentConfig)
    hook: HookConfig = field(default_factory=HookConfig)

    def problems(self) -> list[str]:
        out = self.filament.problems() + self.hook.problems()
        if self.hook.length >= self.filament.length:
            out.append(
                f"flagellum.hook.length ({self.hook.length} um) must be shorter than "
                f"flagellum.filament.length ({self.filament.length} um)"
            )
        return out


@dataclass
class PolymorphConfig:
    """Prescribed polymorphic transformations (Sec. II B).  No schedule while start and
    times are both null.  Transition i starts at start + i * interval (or at times[i])
    and turns the filament into sequence[i], behind a kink running at kink_speed."""

    start: float | None = None  # s, t_ns of the paper
    interval: float = 0.1  # s, t_sc - t_ns = t_cn - t_sc
    times: list[float] | None = None  # s, explicit start times (instead of start/interval)
    sequence: list[str] = field(default_factory=lambda: ["semicoiled", "curly1", "normal"])
    kink_speed: float = 90.0  # v_k, um/s
    flagella: list[int] | None = None  # indices (from 0) of the flagella that cycle; null: all
    # Extra forms by name, each {pitch: um, radius: um, handedness: -1 | +1}; radius 0 is a
    # straight filament, whose pitch (the period of its intrinsic twist) may be omitted or
    # .inf: no intrinsic twist.  Checked by form_problems (untyped here so that a new form
    # can also be given on the command line, +polymorph.forms.NAME={...}).
    forms: dict[str, Any] = field(default_factory=dict)

    def form_problems(self) -> list[str]:
        """What is wrong with the user's forms (the other checks need them well formed)."""
        return [m for name, f in self.forms.items() for m in _form_problems(name, f)]

    def all_forms(self) -> dict[str, Form]:
        """Table I plus the user's forms, by name (pitch omitted: .inf)."""
        custom = {
            name: Form(
                name, float(f.get("pitch", math.inf)), float(f["radius"]), int(f["handedness"])
            )
            for name, f in self.forms.items()
        }
        return {**TABLE_I, **custom}

    @property
    def scheduled(self) -> bool:
        return self.start is not None or self.times is not None

    def problems(self, forms: dict[str, Form], n_flagella: int) -> list[str]:
        out = positive("polymorph.kink_speed", self.kink_speed)
        out += positive("polymorph.interval", self.interval)
        for i, name in enumerate(self.sequence):
            out += known_form(f"polymorph.sequence[{i}]", name, forms)
        if self.times is not None:
            if len(self.times) != len(self.sequence):
                out.append(
                    f"polymorph.times has {len(self.times)} entries for {len(self.sequence)} "
                    "forms in polymorph.sequence"
                )
            if list(self.times) != sorted(self.times):
                out.append(f"polymorph.times must increase, got {list(self.times)}")
        for i in self.flagella or []:
            if not 0 <= i < n_flagella:
                out.append(
                    f"polymorph.flagella: index {i} is not one of the {n_flagella} flagella "
                    "(from 0)"
                )
        return out


def known_form(key: str, name: str, forms: dict[str, Form]) -> list[str]:
    if name in forms:
        return []
    return [f"{key}: unknown form {name!r}; known: {', '.join(forms)}"]


def _form_problems(name: str, f: Any) -> list[str]:
    key = f"polymorph.forms.{name}"
    if not isinstance(f, dict):
        return [f"{key} must be a mapping {{pitch, radius, handedness}}, got {f!r}"]
    out = [
        f"{key}: unknown key {k!r}; a form has {', '.join(FORM_KEYS)}"
        for k in sorted(set(f) - set(FORM_KEYS))
    ]
    out += [f"{key}.{k} is missing" for k in ("radius", "handedness") if k not in f]
    radius, pitch = f.get("radius", 0.0), f.get("pitch", math.inf)
    numbers = all(isinstance(v, int | float) and not isinstance(v, bool) for v in (radius, pitch))
    if not numbers or not (math.isfinite(radius) and radius >= 0):
        out.append(f"{key}.radius must be a number >= 0 (0: straight), got {radius!r}")
    elif not pitch > 0:
        out.append(f"{key}.pitch must be a positive number (or .inf), got {pitch!r}")
    elif radius > 0 and not math.isfinite(pitch):
        out.append(f"{key}.pitch must be finite for a helix (radius {radius} um > 0)")
    if f.get("handedness", -1) not in (-1, 1):
        out.append(f"{key}.handedness must be -1 or +1, got {f['handedness']!r}")
    return out


@dataclass
class MotorStepConfig:
    time: float = MISSING  # s
    rate: float = MISSING  # Hz from this time on


@dataclass
class MotorConfig:
    # Hz; > 0 counterclockwise seen from the filament looking at the motor; null with torque
    rate: float | None = 100.0
    # pN nm; set (with rate null): a constant-torque motor, > 0 counterclockwise; its rate
    # follows the load so that the hook takes this torque (flagsim.model.motor.Motor)
    torque: float | None = None
    # s: how fast a constant-torque motor's rate follows its load (at most; its flagellum's
    # drag shortens it)
    response_time: float = 5.0e-3
    # True: the motor node's load goes into the fluid (flagellum force- and torque-free);
    # False: the tether absorbs it (the fluid feels the motor's net thrust and torque).
    tether_reaction_on_fluid: bool = True
    # um; > 0: the reactions go into the fluid at one cell body of this radius behind the
    # motors (one regularized Stokeslet and rotlet of blob body_radius) instead of at each
    # motor node's own blob; 0: the point motor (docs/modelling.md, "Motor").
    body_radius: float = 0.0
    # With a polymorph schedule the motor reverses with it (Fig. 5): from each transition on
    # it turns at rate x H(form) / H(rest form), i.e. CW while the filament turns
    # right-handed.  An explicit schedule (piecewise-constant steps) replaces that.
    follow_polymorph: bool = True
    schedule: list[MotorStepConfig] = field(default_factory=list)

    def problems(self) -> list[str]:
        out = []
        if not (math.isfinite(self.body_radius) and self.body_radius >= 0):
            out.append(f"motor.body_radius must be >= 0 um, got {self.body_radius!r}")
        elif self.body_radius > 0 and not self.tether_reaction_on_fluid:
            out.append(
                "motor.body_radius puts the tether's reaction into the fluid at a cell body, "
                "but motor.tether_reaction_on_fluid=false keeps it out: set one of them"
            )
        if self.torque is not None and self.rate is not None:
            out.append(
                f"motor.torque ({self.torque} pN nm) and motor.rate ({self.rate} Hz) are both "
                "set: a motor runs at a set torque or at a set rate; with motor.torque set "
                "motor.rate=null (motor=torque does both)"
            )
        elif self.torque is None and self.rate is None:
            out.append("motor.rate is null: give the motor a rate (Hz) or a motor.torque (pN nm)")
        if self.rate is not None and not math.isfinite(self.rate):
            out.append(f"motor.rate must be finite, got {self.rate!r}")
        if self.torque is not None:
            if not math.isfinite(self.torque):
                out.append(f"motor.torque must be finite, got {self.torque!r}")
            out += positive("motor.response_time", self.response_time)
            if self.schedule:
                out.append(
                    "motor.schedule steps the rate of a constant-rate motor, but motor.torque "
                    "is set: leave motor.schedule empty (motor.follow_polymorph reverses the "
                    "torque with a polymorph schedule)"
                )
        times = [st.time for st in self.schedule]
        if times != sorted(times):
            out.append(f"motor.schedule times must increase, got {times}")
        return out


@dataclass
class FlagellumSlot:
    """Per-flagellum settings; null keeps the layout's placement or the shared default."""

    position: list[float] | None = None  # motor position, um
    axis: list[float] | None = None  # motor axis (D^3 of the tethered triad)
    form: str | None = None
    filament_length: float | None = None  # um
    hook_length: float | None = None  # um
    hook_bend_ratio: float | None = None
    rate: float | None = None  # Hz

    def problems(self, key: str, listed: bool, forms: dict, flagellum: FlagellumConfig):
        """``key``: scene.flagella[i]; ``listed``: the layout is list (it needs a position and
        an axis); ``flagellum``: the shared lengths it may override."""
        out = vector(f"{key}.position", self.position) + nonzero_vector(f"{key}.axis", self.axis)
        if listed and (self.position is None or self.axis is None):
            out.append(f"{key} needs a position and an axis with layout = list")
        if self.form is not None:
            out += known_form(f"{key}.form", self.form, forms)
        for name in ("filament_length", "hook_length", "hook_bend_ratio"):
            if getattr(self, name) is not None:
                out += positive(f"{key}.{name}", getattr(self, name))
        h = self.hook_length if self.hook_length is not None else flagellum.hook.length
        L = self.filament_length if self.filament_length is not None else flagellum.filament.length
        if h >= L:
            out.append(f"{key}: hook ({h} um) must be shorter than the filament ({L} um)")
        return out


@dataclass
class SceneConfig:
    # single: one motor at the origin, axis +z | ring: n motors on a circle (Fig. 8) |
    # parallel: two, `separation` apart (Fig. 10) | angled: two whose axes make 2 half_angle
    # (Fig. 11) | central: three around a central one (Figs. 12-14; the central is last) |
    # list: one entry of `flagella` per flagellum, each with its position and axis |
    # body: on the cell body (body.*), at its rear pole for n = 1, over its side for more
    layout: str = "single"
    n: int = 4  # ring, body: number of flagella
    radius: float = 0.8644  # ring: radius, um
    separation: float = 1.2  # parallel, angled: distance between the two motors, um
    half_angle: float = 10.0  # angled: phi, degrees (> 0 the axes splay apart)
    tilt: float = 15.0  # central: lean of the outer axes away from the centre, degrees
    tip_distance: float = 2.45  # central: initial distance of each outer tip to the central one, um
    flagella: list[FlagellumSlot] = field(default_factory=list)

    def count(self) -> int:
        """How many flagella the layout places."""
        layout = LAYOUTS.get(self.layout)
        return layout.count(self) if layout is not None else len(self.flagella)

    def problems(self, forms: dict[str, Form], flagellum: FlagellumConfig) -> list[str]:
        layout = LAYOUTS.get(self.layout)
        if layout is None:
            out = [f"scene.layout: unknown layout {self.layout!r}; known: {', '.join(LAYOUTS)}"]
        else:
            out = layout.problems(self)
        n = self.count()
        if self.layout != "list" and len(self.flagella) > n:
            out.append(
                f"scene.flagella has {len(self.flagella)} entries but layout {self.layout!r} "
                f"places {n}"
            )
        for i, slot in enumerate(self.flagella):
            out += slot.problems(f"scene.flagella[{i}]", self.layout == "list", forms, flagellum)
        return out


BODY_SHAPES = ("none", "sphere", "spherocylinder", "spheroid")


@dataclass
class BodyConfig:
    """A rigid cell body carrying every motor (flagsim.model.body): its surface of
    regularized Stokeslets moves rigidly, free of total force and torque with its flagella
    (free = true), or held fixed.  scene.layout = body puts the motors on it; any other
    layout must place them on its surface.  Lengths um."""

    shape: str = "none"  # none | sphere | spherocylinder | spheroid
    radius: float = 1.0  # sphere: radius, um
    length: float = 2.5  # spherocylinder, spheroid: pole to pole, um
    width: float = 0.9  # spherocylinder, spheroid: diameter across the axis, um
    free: bool = True  # true: it swims; false: held fixed (what holds it takes its load)
    # surface point spacing, um (null: the narrowest radius / 3, drags within 1.1 %)
    spacing: float | None = None
    # equivalent sources that stand for the surface at nodes more than three narrowest radii
    # from it (their flow within 1e-3 of the surface's own; flagsim.dynamics.body.far_field),
    # where the surface has at least twice as many points; 0: none.  On ecoli's 314 points and
    # on 1256, 100 cost more than they save (docs/performance.md)
    far_sources: int = 0
    center: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # at t = 0, um
    # at t = 0, the direction from the rear pole to the front (the body frame's +z): the
    # cell, its motors and flagella, turned from +z onto it by the smallest rotation
    axis: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.0])
    # layout = body, n > 1 (motors on a helix over the side, flagsim.model.body.side_mounts):
    # degrees the motors' axes lean from the outward normal toward the rear pole
    tilt: float = 45.0
    span: float = 0.6  # layout = body, n > 1: the middle fraction of the length they spread over
    phase: float = 0.0  # layout = body, n > 1: azimuth of motor k, phase + 360 k / n, degrees
    force: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # external, pN
    torque: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # external, pN nm

    @property
    def present(self) -> bool:
        return self.shape != "none"

    def problems(self) -> list[str]:
        if self.shape not in BODY_SHAPES:
            return [f"body.shape: unknown shape {self.shape!r}; known: {', '.join(BODY_SHAPES)}"]
        out = vector("body.center", self.center) + vector("body.force", self.force)
        out += nonzero_vector("body.axis", self.axis)
        out += vector("body.torque", self.torque)
        if not self.present:
            return out
        if self.shape == "sphere":
            out += positive("body.radius", self.radius)
        else:
            out += positive("body.length", self.length) + positive("body.width", self.width)
            if not out and self.width > self.length:
                out.append(
                    f"body.width ({self.width} um) must not exceed body.length "
                    f"({self.length} um): the body's axis is its long one"
                )
        if self.spacing is not None:
            out += positive("body.spacing", self.spacing)
        if not (isinstance(self.tilt, int | float) and 0.0 <= self.tilt < 90.0):
            out.append(f"body.tilt must lie in [0, 90) degrees, got {self.tilt!r}")
        if not (isinstance(self.span, int | float) and 0.0 <= self.span < 1.0):
            out.append(f"body.span must lie in [0, 1), got {self.span!r}")
        if not out:
            try:
                self.model()
            except ValueError as e:  # the shape's own checks, as body.spacing's
                out.append(str(e))
        return out

    def shape_model(self) -> Sphere | Spherocylinder | Spheroid:
        """The body's shape (flagsim.model.body)."""
        if self.shape == "sphere":
            return Sphere(self.radius)
        kind = Spherocylinder if self.shape == "spherocylinder" else Spheroid
        return kind(self.length, self.width)

    def rotation(self) -> np.ndarray:
        """The (3, 3) turn from the body frame to the lab at t = 0: +z onto body.axis."""
        return align_z(self.axis)

    def model(self, mounts: tuple[Mount, ...] = ()) -> Body:
        """The body with ``mounts`` (body frame)."""
        return Body(self.shape_model(), mounts, self.spacing, far_sources=self.far_sources)


@dataclass
class ContactConfig:
    stiffness: float = 100.0  # C_s, g/s^2
    distance: float = 0.08  # D_m, um

    def problems(self) -> list[str]:
        return positive("contact.stiffness", self.stiffness) + positive(
            "contact.distance", self.distance
        )


@dataclass
class TracerConfig:
    """Passive fluid markers (gray in Figs. 5, 8): `count` seeded at random (with `seed`) in
    a cylinder of `radius` um about the mean motor axis, from the motors to `height` um
    (null: the reference flagellum's reach); or the explicit `points`."""

    count: int = 0
    radius: float = 1.5  # um
    height: float | None = None  # um
    seed: int = 0
    points: list[list[float]] | None = None  # um

    def problems(self) -> list[str]:
        out = [] if self.count >= 0 else [f"tracers.count must be >= 0, got {self.count}"]
        out += positive("tracers.radius", self.radius)
        for i, p in enumerate(self.points or []):
            out += vector(f"tracers.points[{i}]", p)
        return out


@dataclass
class FluidConfig:
    viscosity: float = 1.0e-6  # mu, g/(um s) (water)
    drag: float = 1.0 / 120.0  # alpha of Eq. (17), g/(um s)

    def problems(self) -> list[str]:
        return positive("fluid.viscosity", self.viscosity) + positive("fluid.drag", self.drag)


@dataclass
class DiscretizationConfig:
    ds: float = 0.03  # point spacing along the rod, um (rounded so L is a whole number of ds)
    eps_over_ds: float = 3.5  # blob size eps = eps_over_ds * ds (paper: 3.5) ...
    eps: float | None = None  # ... unless eps is given here, um
    # point spacing on the hook, um (null: ds).  Lets a coarse filament keep the paper's hook
    # of two segments (hook_ds 0.03 with ds 0.06: docs/accuracy.md, "The presets")
    hook_ds: float | None = None

    def blob(self) -> float:
        """eps in um: eps if given, else eps_over_ds * ds."""
        return self.eps if self.eps is not None else self.eps_over_ds * self.ds

    def problems(self, rod_length: float) -> list[str]:
        """``rod_length``: hook and filament, um."""
        out = positive("discretization.ds", self.ds)
        out += positive("discretization.eps_over_ds", self.eps_over_ds)
        for key in ("eps", "hook_ds"):
            if getattr(self, key) is not None:
                out += positive(f"discretization.{key}", getattr(self, key))
        if self.ds > 0 and self.ds > 0.5 * rod_length:
            out.append(
                f"discretization.ds ({self.ds} um) leaves fewer than two segments on "
                f"a {rod_length} um flagellum"
            )
        return out


def mirror(cls: type, name: str, leave_out: tuple[str, ...] = ()) -> type:
    """A mutable dataclass with the fields, types and defaults of the frozen settings
    dataclass ``cls`` (but ``leave_out``, which sit elsewhere in the config): the config
    section the stepper's settings are built from, described once, in ``cls``."""
    hints = typing.get_type_hints(cls)
    made = dataclasses.make_dataclass(
        name,
        [
            (f.name, hints[f.name], field(default=f.default))
            for f in dataclasses.fields(cls)
            if f.name not in leave_out
        ],
    )
    made.__doc__ = cls.__doc__
    made.__module__ = __name__
    made.mirrors = cls
    return made


# the implicit stepper's own settings, under solver.operator and solver.implicit;
# solver.block, solver.refresh and solver.merge stay above
OperatorConfig = mirror(OperatorSettings, "OperatorConfig", ("block",))
ImplicitConfig = mirror(ImplicitControl, "ImplicitConfig", ("refresh", "merge"))


@dataclass
class SolverConfig:
    # time step, s: 5e-6 for the implicit integrator at the paper's physics (flux within 1 %
    # of forward Euler's; docs/accuracy.md); forward Euler needs <= 1.27e-7 there (the
    # paper's 1.25e-7 sits at that edge)
    dt: float = 5.0e-6
    # euler (first order, the paper's) | heun (second order, 2x cost) | adaptive (Heun with an
    # embedded Euler error estimate: substeps within each dt, rejected ones rolled back) |
    # implicit (linearly implicit Euler, the rod's local stiffness implicit through the
    # mobility's blocks of `block` nodes: steps ~100x Euler's limit; flagsim.dynamics.implicit)
    integrator: str = "implicit"
    # implicit: nodes per block of the mobility kept implicit (8 | 16 | 32 ...); 32 holds four
    # flagella in a tight bundle at 5 us, 8 and 16 do not (docs/stability.md, "Step control")
    block: int = 32
    refresh: int = 50  # implicit: steps between refreshes of its Jacobian and factorization
    # implicit: most blocks one cluster of the implicit mobility may hold (blocks of
    # different flagella within 3 eps merge).  Clusters start at 4 blocks and grow, 2x at a
    # time, where the step map goes past -1, before the substep is halved: four flagella in
    # a tight bundle need 8-16 (docs/stability.md, "Step control")
    merge: int = 16
    tolerance: float = 1.0e-4  # adaptive: local position error allowed per substep, um
    # precision of the regularized Stokes sums: float64 | float32 (about 2x faster kernel;
    # the state and the rod mechanics stay float64).  resolution=paper and quick (the
    # flagsim command) choose float32; solver=euler and flagsim.simulate's default float64
    precision: str = "float64"
    # where the regularized Stokes sums run: cpu | cuda (an NVIDIA GPU, through numba-cuda:
    # pip install -e '.[cuda]') | auto (cuda where numba sees a GPU, else cpu; the choice is
    # logged and stored in the result's attributes)
    backend: str = "auto"
    max_strain: float = 1.0  # stop the run if a shear/stretch strain passes this (blow-up guard)
    # implicit, into a result file: how many times a run whose step fails (its step control
    # finds no substep, or the blow-up guard stops it) goes back to its last checkpoint (or
    # its start) and on from there at half the step, recorded in the result (retried_at_s,
    # retried_dt_s); 0: it stops there.  Other integrators stop: their step is the user's
    retries: int = 2
    # dt above the estimated stability limit is refused; true runs it anyway, with a warning
    allow_unstable: bool = False
    operator: OperatorConfig = field(default_factory=OperatorConfig)  # implicit: what it solves
    implicit: ImplicitConfig = field(default_factory=ImplicitConfig)  # implicit: its step control

    def problems(self) -> list[str]:
        out = positive("solver.dt", self.dt)
        if self.integrator not in INTEGRATORS:
            out.append(
                f"solver.integrator: unknown {self.integrator!r}; known: {', '.join(INTEGRATORS)}"
            )
        out += positive("solver.tolerance", self.tolerance)
        if not 0 <= self.retries <= 10:
            out.append(f"solver.retries: {self.retries!r} is not a count from 0 to 10")
        out += solver_errors(self)  # the ranges the stepper's settings check
        if self.precision not in ("float64", "float32"):
            out.append(f"solver.precision: {self.precision!r} is not float64 or float32")
        if self.backend not in ("auto", "cpu", "cuda"):
            out.append(f"solver.backend: {self.backend!r} is not auto, cpu or cuda")
        return out


@dataclass
class FluxConfig:
    """Disk for the flux diagnostic; positive flux = flow along the normal.  Defaults: normal
    along the motor axis, centred on it, `offset` um beyond the reference tip."""

    center: list[float] | None = None  # um
    normal: list[float] | None = None
    radius: float = 1.0  # um
    offset: float = 1.0  # um beyond the tip of the reference shape (when center is null)
    # also the flux through disks of these radii (um), concentric with it: flux_by_radius
    radii: list[float] = field(default_factory=list)
    # s between the samples of flux_mean, the flux averaged over each frame's interval (the
    # frame's `flux` is one instant: frames half a motor turn apart see two phases only);
    # rounded to a whole divisor of the frame's steps; null: no flux_mean
    average_every: float | None = 2.5e-4

    def problems(self) -> list[str]:
        out = positive("output.flux.radius", self.radius)
        for r in self.radii:
            out += positive("output.flux.radii", r)
        if self.average_every is not None:
            out += positive("output.flux.average_every", self.average_every)
        return (
            out
            + vector("output.flux.center", self.center)
            + nonzero_vector("output.flux.normal", self.normal)
        )


@dataclass
class OutputConfig:
    every: float = 1.0e-4  # output cadence, s of simulated time (rounded to whole steps)
    file: str = "result.h5"  # written into the job's output directory
    flush_every: int = 10  # frames between flushes to disk (a killed run keeps what is flushed)
    overwrite: bool = False  # replace an existing result instead of refusing
    triads: bool = False  # also record the triads D(time, flagellum, point, director, xyz)
    flux: FluxConfig = field(default_factory=FluxConfig)
    progress: bool | None = None  # progress bar; None: only on an interactive terminal

    def problems(self) -> list[str]:
        return positive("output.every", self.every) + self.flux.problems()


@dataclass
class StopConfig:
    # end the run early once every pair of free ends (tips) has stayed within
    # `bundle_distance` for this long, s (null: run to t_end).  A bundle that holds is the
    # steady state of Figs. 10-11, and the dearest part of a run: their sweeps stop there.
    # Checked at output frames; a run without two flagella never stops on it
    bundled_for: float | None = None
    # um: a bundle is complete when every pair of tips is this close (docs/reference/metrics.md)
    bundle_distance: float = BUNDLE_UM

    def problems(self) -> list[str]:
        out = [] if self.bundled_for is None else positive("stop.bundled_for", self.bundled_for)
        return out + positive("stop.bundle_distance", self.bundle_distance)


@dataclass
class Config:
    scene: SceneConfig = field(default_factory=SceneConfig)
    flagellum: FlagellumConfig = field(default_factory=FlagellumConfig)
    motor: MotorConfig = field(default_factory=MotorConfig)
    body: BodyConfig = field(default_factory=BodyConfig)
    polymorph: PolymorphConfig = field(default_factory=PolymorphConfig)
    contact: ContactConfig = field(default_factory=ContactConfig)
    tracers: TracerConfig = field(default_factory=TracerConfig)
    fluid: FluidConfig = field(default_factory=FluidConfig)
    discretization: DiscretizationConfig = field(default_factory=DiscretizationConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    stop: StopConfig = field(default_factory=StopConfig)
    t_end: float = 0.01  # simulated time, s
    resume: bool = False  # continue an existing result from its checkpoint (same config)
    # start from the checkpoint of another run (its job directory or result file) that this
    # one repeats up to there: only schedules that begin after it, and solver.dt, may differ
    # (docs/how-to/resume-and-branch.md)
    branch_from: str | None = None

    def _body_problems(self, eps: float) -> list[str]:
        """What the cell body and the other sections say against each other."""
        body = self.body
        if not body.present:
            if self.scene.layout == "body":
                return ["scene.layout = body puts the motors on a cell body: set body.shape"]
            return []
        out = []
        if self.motor.body_radius > 0:
            out.append(
                f"motor.body_radius ({self.motor.body_radius} um) is the tethered cell body; "
                f"body.shape = {body.shape} is a body of its own: set motor.body_radius = 0"
            )
        if not self.motor.tether_reaction_on_fluid:
            out.append(
                "motor.tether_reaction_on_fluid=false keeps the motors' reactions out of the "
                "fluid, but with a cell body (body.shape) they land on the body: set it true"
            )
        if not body.problems():
            try:
                check_blob(body.model(), eps)
            except ValueError as e:
                out.append(f"body: {e}: a body smaller than the blob is not resolved")
        return out

    def problems(self) -> list[str]:
        """Every value that cannot make a valid run, the user's forms first: the other
        checks need them well formed."""
        out = self.flagellum.problems() + self.polymorph.form_problems()
        if out:
            return out
        forms = self.polymorph.all_forms()
        rest = self.flagellum.filament.form
        out += known_form("flagellum.filament.form", rest, forms)
        if self.polymorph.scheduled and rest in forms and forms[rest].radius == 0:
            out.append(
                f"polymorph: a schedule scales the rest form's curvature, but the rest form "
                f"{rest!r} (flagellum.filament.form) is straight; start from a helical form"
            )
        out += self.motor.problems()
        out += self.scene.problems(forms, self.flagellum)
        if self.motor.torque is not None:
            out += [
                f"scene.flagella[{i}].rate is set, but motor.torque makes every motor a "
                "constant-torque one: leave it null"
                for i, slot in enumerate(self.scene.flagella)
                if slot.rate is not None
            ]
        out += self.polymorph.problems(forms, self.scene.count())
        out += self.contact.problems() + self.tracers.problems() + self.fluid.problems()
        rod = self.flagellum.filament.length + self.flagellum.hook.length
        out += self.discretization.problems(rod)
        eps = self.discretization.blob()
        if 0 < self.motor.body_radius < eps:
            out.append(
                f"motor.body_radius ({self.motor.body_radius} um) is smaller than the blob "
                f"(eps = {eps:.3g} um): a body smaller than the blob of the nodes it carries "
                "is not resolved (under a 0.8 um blob a 0.5 um body blew up at every step "
                "tried; docs/modelling.md, 'A cell body'): use motor.body_radius >= "
                f"{eps:.3g} or a smaller blob (discretization.eps_over_ds)"
            )
        out += self.body.problems() + self._body_problems(eps)
        out += self.solver.problems()
        if not (math.isfinite(self.t_end) and self.t_end >= 0):
            out.append(f"t_end must be a non-negative number of seconds, got {self.t_end!r}")
        return out + self.output.problems() + self.stop.problems()


def register() -> None:
    """Register the schema so conf/config.yaml can extend it."""
    cs = ConfigStore.instance()
    cs.store(name="flagsim_schema", node=Config)
