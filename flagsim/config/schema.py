"""Typed configuration schema (registered with Hydra's ConfigStore).

Every field has a type, a default from the paper (Table II) and its unit, so a misspelt key
or a wrong type fails at start-up naming the key.  Values are checked further by
:func:`flagsim.config.build.check`.  Units: um, s, g.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING  # noqa: F401  (re-exported for YAML authors)


@dataclass
class FilamentConfig:
    form: str = "normal"  # polymorphic form at rest: normal | semicoiled | curly1 (Table I)
    length: float = 9.0  # L_f, um
    bend: float = 0.0035  # a_1 = a_2, g um^3/s^2
    twist: float = 0.0035  # a_3, g um^3/s^2
    shear: float = 0.8  # b_1 = b_2, g um/s^2
    stretch: float = 0.8  # b_3, g um/s^2
    ramp: float = 2.0  # c of Eq. (2): helical radius ramps as R(1 - exp(-c (s - L_h)^2)), 1/um^2


@dataclass
class HookConfig:
    length: float = 0.06  # L_h, um
    bend_ratio: float = 0.05  # hook bending modulus / filament's (paper: 1/20)
    twist_ratio: float = 1.0  # hook twist modulus / filament's (paper: 1)


@dataclass
class FlagellumConfig:
    filament: FilamentConfig = field(default_factory=FilamentConfig)
    hook: HookConfig = field(default_factory=HookConfig)


@dataclass
class MotorConfig:
    rate: float = 100.0  # Hz; > 0 counterclockwise seen from the filament looking at the motor
    # True: the motor node's load goes into the fluid (flagellum force- and torque-free);
    # False: the tether absorbs it (the fluid feels the motor's net thrust and torque).
    tether_reaction_on_fluid: bool = True


@dataclass
class SceneConfig:
    layout: str = "single"  # single: one motor at the origin, axis +z


@dataclass
class FluidConfig:
    viscosity: float = 1.0e-6  # mu, g/(um s) (water)
    drag: float = 1.0 / 120.0  # alpha of Eq. (17), g/(um s)


@dataclass
class DiscretizationConfig:
    ds: float = 0.03  # point spacing along the rod, um (rounded so L is a whole number of ds)
    eps_over_ds: float = 3.5  # blob size eps = eps_over_ds * ds (paper: 3.5) ...
    eps: float | None = None  # ... unless eps is given here, um


@dataclass
class SolverConfig:
    dt: float = 1.0e-7  # time step, s (paper: 1.25e-7 at ds = 0.03, at the edge of stability)
    integrator: str = "euler"  # euler


@dataclass
class FluxConfig:
    # Disk for the flux diagnostic; positive flux = flow along the normal.  Defaults: normal
    # along the motor axis, centred on it, `offset` um beyond the reference tip.
    center: list[float] | None = None  # um
    normal: list[float] | None = None
    radius: float = 1.0  # um
    offset: float = 1.0  # um beyond the tip of the reference shape (when center is null)


@dataclass
class OutputConfig:
    every: float = 1.0e-4  # output cadence, s of simulated time (rounded to whole steps)
    file: str = "result.h5"  # written into the job's output directory
    flux: FluxConfig = field(default_factory=FluxConfig)
    progress: bool | None = None  # progress bar; None: only on an interactive terminal


@dataclass
class Config:
    scene: SceneConfig = field(default_factory=SceneConfig)
    flagellum: FlagellumConfig = field(default_factory=FlagellumConfig)
    motor: MotorConfig = field(default_factory=MotorConfig)
    fluid: FluidConfig = field(default_factory=FluidConfig)
    discretization: DiscretizationConfig = field(default_factory=DiscretizationConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    t_end: float = 0.01  # simulated time, s


def register() -> None:
    """Register the schema so conf/config.yaml can extend it."""
    cs = ConfigStore.instance()
    cs.store(name="flagsim_schema", node=Config)
    cs.store(group="scene", name="scene_schema", node=SceneConfig)
