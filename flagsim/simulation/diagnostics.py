"""What is recorded at output cadence: every variable of a result declared once, and the
:class:`FrameSpec` that lays out a scene's dataset and computes its frames from them.

Each :class:`Output` says what a variable is (name, dimensions, dtype, units), how it is
computed from a frame's state, how it is taken in time and when a result records it; the
writers in :mod:`flagsim.simulation.output` lay out and fill the dataset from these, and
``docs/reference/generate.py`` writes ``docs/reference/output.md`` from them.  Per-flagellum
arrays are padded to the longest flagellum (NaN, or -1 for integers).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from flagsim.hydro import Disk, disk_flux, disk_quadrature, rs_velocity
from flagsim.model.scene import Scene, hook_segments

ENERGY_KINDS = ("bend", "twist", "shear", "stretch")

# what the adaptive and implicit steppers keep count of, by attribute (counts of the whole
# run, resumes included), and the implicit stepper's remedies by cause
COUNTERS = ("accepted", "rejected", "factorizations", "h", "cluster_blocks")
COUNTS = ("accepted", "rejected", "factorizations")  # the rest: in force at the frame


def stepper_counts(stepper) -> dict[str, Any]:
    """What ``stepper`` keeps count of, by attribute (``COUNTERS`` and ``remedies``); empty
    for a stepper that keeps none (forward Euler, Heun).  The one place that reads them."""
    return {k: getattr(stepper, k) for k in (*COUNTERS, "remedies") if hasattr(stepper, k)}


INSTANT = "the frame's instant"


@dataclass(frozen=True)
class Frame:
    """What a frame's outputs are computed from: the simulation (its model holding the
    frame state's loads and strains), the frame's layout and the energies by kind."""

    spec: FrameSpec
    sim: Any
    energy: np.ndarray  # (segments, kind), Eq. (11)


@dataclass(frozen=True)
class Output:
    """One variable of a result.  ``dims`` follow ``time``; ``compute(frame)`` gives its
    value at a frame; ``method``: how, in words; ``time``: how it is taken in time;
    ``recorded``: when a result has it, in words, and ``when(spec)`` decides it (with
    ``counter``, the stepper attribute it reads: when the stepper keeps that count)."""

    name: str
    dims: tuple[str, ...]
    dtype: str
    units: str | None
    long_name: str
    compute: Callable[[Frame], Any]
    method: str
    time: str = INSTANT
    recorded: str = "always"
    when: Callable[[FrameSpec], bool] = lambda spec: True
    counter: str | None = None

    @property
    def attrs(self) -> dict[str, str]:
        units = {} if self.units is None else {"units": self.units}
        return units | {"long_name": self.long_name}


def _motor_torque(f: Frame) -> np.ndarray:
    sc, model, j = f.spec.scene, f.sim.model, f.spec.first_segments
    return np.where(f.spec.has_motor, sc.a[j, 2] * (model.omega0[j, 2] - model.omega[j, 2]), np.nan)


BODY = "a cell body (body.shape is not none)"


def _has_body(spec: FrameSpec) -> bool:
    return spec.scene.body is not None


def _body_output(name: str, dims: tuple, units: str | None, long_name: str, compute, method):
    return Output(
        name, dims, "f8", units, long_name, compute, method, recorded=BODY, when=_has_body
    )


def _contact_force(f: Frame) -> np.ndarray:
    norms = np.sqrt((f.sim.model.g_contact**2).sum(axis=1))
    return np.add.reduceat(norms, f.spec.scene.offsets[:-1])


def _counted(key: str, name: str, dtype: str, long_name: str, units: str | None = None):
    return Output(
        name,
        (),
        dtype,
        units,
        long_name,
        lambda f: np.array(stepper_counts(f.sim.stepper)[key], dtype=dtype),
        f"the stepper's `{key}`",
        time="a count from the run's start to the frame" if key in COUNTS else INSTANT,
        when=lambda spec: key in spec.counted,
        counter=key,
    )


OUTPUTS: tuple[Output, ...] = (
    Output(
        "X",
        ("flagellum", "point", "xyz"),
        "f8",
        "um",
        "centreline position",
        lambda f: _pad(f.sim.state.X, f.spec.nodes),
        "the state's node positions",
    ),
    Output(
        "tip",
        ("flagellum", "xyz"),
        "f8",
        "um",
        "position of the free end",
        lambda f: f.sim.state.X[f.spec.tips],
        "each flagellum's last node",
    ),
    Output(
        "torsion",
        ("flagellum", "segment"),
        "f8",
        "um-1",
        "torsion dD1/ds . D2 (< 0 left-handed)",
        lambda f: _pad(f.sim.model.omega[:, 2], f.spec.segments),
        "the twist strain omega_3 of each segment from the frame's triads",
    ),
    Output(
        "motor_rate",
        ("flagellum",),
        "f8",
        "Hz",
        "motor rate (> 0 counterclockwise) relative to what holds the motor: its tether, or "
        "the cell body it sits on",
        lambda f: f.sim.model.motor_rates(f.sim.state, f.sim.t),
        "each motor's schedule at the frame's time, a constant-torque motor's state (0: no motor)",
    ),
    Output(
        "motor_torque",
        ("flagellum",),
        "f8",
        "g um2 s-2",
        "torque the motor delivers about its axis, "
        "-a3 (omega3 - omega3_rest) of the first segment, at the motor (> 0 turning "
        "counterclockwise; 1 g um2 s-2 = 1e6 pN nm)",
        _motor_torque,
        "the first segment's twist moment (NaN: no motor)",
    ),
    Output(
        "energy",
        ("kind",),
        "f8",
        "g um2 s-2",
        "elastic energy, Eq. (11)",
        lambda f: f.energy.sum(axis=0),
        "Eq. (11) summed over every segment, by kind",
    ),
    Output(
        "flux",
        (),
        "f8",
        "um3 s-1",
        "volumetric flux through the disk along its normal",
        lambda f: np.array(f.spec.flux(f.sim.model, f.sim.state.X)),
        "the regularized Stokes flow of the frame's loads integrated over the flux disk",
    ),
    Output(
        "flux_mean",
        (),
        "f8",
        "um3 s-1",
        "flux through the disk averaged over the frame's interval "
        "(samples every `flux_sample_interval_s`, the frame's own the last)",
        lambda f: np.array(f.spec.average.take(f.sim)),
        "`flux` at every sample step since the frame before, averaged",
        time="mean over the frame's interval (samples every `flux_sample_interval_s`)",
        recorded="output.flux.average_every is not null (the default)",
        when=lambda spec: spec.average is not None,
    ),
    Output(
        "D",
        ("flagellum", "point", "director", "xyz"),
        "f8",
        None,
        "material triad: D[..., i, :] is the director D^(i+1)",
        lambda f: _pad(f.sim.state.D, f.spec.nodes),
        "the state's node triads",
        recorded="output.triads=true",
        when=lambda spec: spec.triads,
    ),
    Output(
        "contact_force",
        ("flagellum",),
        "f8",
        "g um s-2",
        "sum of the magnitudes of the repulsive forces on the "
        "flagellum's points (1 g um s-2 = 1000 pN)",
        _contact_force,
        "the contact repulsion of the frame's state, summed by flagellum",
        recorded="more than one flagellum",
        when=lambda spec: spec.scene.n_flagella > 1,
    ),
    Output(
        "polymorph",
        ("flagellum", "segment"),
        "i8",
        None,
        "polymorph state: 0 rest form, i after transition i",
        lambda f: _pad(f.sim.model.polymorph_state(), f.spec.segments, fill=-1),
        "each segment's form at the frame's time",
        recorded="a polymorph schedule",
        when=lambda spec: spec.has_polymorph,
    ),
    Output(
        "tracers",
        ("tracer", "xyz"),
        "f8",
        "um",
        "passive tracer position",
        lambda f: f.sim.state.P.copy(),
        "the state's tracer positions",
        recorded="tracers.count > 0 or tracers.points",
        when=lambda spec: spec.n_tracers > 0,
    ),
    _body_output(
        "body_center",
        ("xyz",),
        "um",
        "position of the cell body's centre",
        lambda f: f.sim.state.body.center.copy(),
        "the state's body pose",
    ),
    _body_output(
        "body_quaternion",
        ("quaternion",),
        None,
        "unit quaternion (w, x, y, z) turning the body frame (its axis +z, rear pole at -z "
        "when the run started) into the lab frame",
        lambda f: f.sim.state.body.quaternion.copy(),
        "the state's body pose",
    ),
    _body_output(
        "body_velocity",
        ("xyz",),
        "um s-1",
        "velocity of the cell body's centre",
        lambda f: f.sim.model.body_kinematics[:3].copy(),
        "the body's mobility problem at the frame's state: zero total force and torque "
        "(a body held fixed: 0)",
    ),
    _body_output(
        "body_angular_velocity",
        ("xyz",),
        "rad s-1",
        "angular velocity of the cell body",
        lambda f: f.sim.model.body_kinematics[3:].copy(),
        "as `body_velocity`",
    ),
    _counted("accepted", "substeps", "i8", "substeps taken since the run started"),
    _counted(
        "rejected",
        "substeps_rejected",
        "i8",
        "substeps rejected (and retried) since the run started",
    ),
    _counted(
        "factorizations",
        "factorizations",
        "i8",
        "factorizations of the implicit matrix since the run started",
    ),
    _counted("h", "substep", "f8", "substep in force (inf: the step dt)", units="s"),
    _counted(
        "cluster_blocks", "cluster_blocks", "i8", "blocks of nodes an implicit cluster may hold"
    ),
    Output(
        "flux_by_radius",
        ("radius",),
        "f8",
        "um3 s-1",
        "flux through disks concentric with the flux disk, of radius `radius` (output.flux.radii)",
        lambda f: f.spec.flux_by_radius(f.sim.model, f.sim.state.X),
        "as `flux`, through each disk of `radius`",
        recorded="output.flux.radii=[...]",
        when=lambda spec: spec.radii.size > 0,
    ),
)


class FrameSpec:
    """Dataset layout of a scene (which of :data:`OUTPUTS` it records, their sizes and the
    coordinates) and the frame computation."""

    def __init__(
        self,
        scene: Scene,
        disk: Disk,
        triads: bool = False,
        stepper=None,
        radii=(),
        average: tuple[int, float] | None = None,
    ):
        self.scene = scene
        # (steps, s) between flux samples: a callback sampling it for the frames' flux_mean
        self.average = None if average is None else FluxAverage(*average, self.flux)
        # what the stepper keeps count of (the adaptive and implicit ones)
        self.counted = set(stepper_counts(stepper))
        self.disk = disk
        self.triads = triads
        self._quad = disk_quadrature(disk)
        # disks concentric with the flux disk, their quadratures joined into one sum
        self.radii = np.asarray(radii, float)
        quads = [disk_quadrature(Disk(disk.center, disk.normal, r)) for r in self.radii]
        self._radii_quad = (
            np.concatenate([q[0] for q in quads]) if quads else np.zeros((0, 3)),
            [q[1] for q in quads],
            np.asarray(disk.normal, float) / np.linalg.norm(disk.normal),
        )
        sizes = np.diff(scene.offsets)
        self.n_points = int(sizes.max())
        self.nodes = _padding(scene.offsets, self.n_points)
        seg_offsets = scene.offsets - np.arange(scene.n_flagella + 1)
        self.segments = _padding(seg_offsets, self.n_points - 1)
        self.tips = scene.offsets[1:] - 1
        self.first_segments = seg_offsets[:-1]
        self.has_motor = np.array([fl.motor is not None for fl in scene.flagella])
        self.has_polymorph = any(fl.polymorph is not None for fl in scene.flagella)
        self.n_tracers = scene.tracers0.shape[0]

    def coords(self) -> dict[str, tuple]:
        """Static coordinates: name -> (dims, values, attrs)."""
        sc = self.scene
        s = sc.view(sc.s, int(np.argmax(np.diff(sc.offsets))))
        return {
            "s": (("point",), s, {"units": "um", "long_name": "arc length from the motor"}),
            "s_segment": (
                ("segment",),
                0.5 * (s[1:] + s[:-1]),
                {"units": "um", "long_name": "arc length of segment midpoints"},
            ),
            "kind": (("kind",), np.array(ENERGY_KINDS, dtype=object), {}),
            "xyz": (("xyz",), np.array(["x", "y", "z"], dtype=object), {}),
            "flagellum": (("flagellum",), np.arange(sc.n_flagella), {}),
            **(
                {"quaternion": (("quaternion",), np.array(list("wxyz"), dtype=object), {})}
                if sc.body is not None
                else {}
            ),
            **(
                {"radius": (("radius",), self.radii, {"units": "um", "long_name": "disk radius"})}
                if self.radii.size
                else {}
            ),
        }

    def outputs(self) -> list[Output]:
        """The declarations of the variables this scene's results record."""
        return [o for o in OUTPUTS if o.when(self)]

    def variables(self) -> dict[str, tuple]:
        """Per-frame variables: name -> (dims after time, dtype, attrs)."""
        return {o.name: (o.dims, o.dtype, o.attrs) for o in self.outputs()}

    def sizes(self) -> dict[str, int]:
        sc = self.scene
        return {
            "flagellum": sc.n_flagella,
            "point": self.n_points,
            "segment": self.n_points - 1,
            "xyz": 3,
            "director": 3,
            "kind": len(ENERGY_KINDS),
            "tracer": self.n_tracers,
            **({"quaternion": 4} if sc.body is not None else {}),
            **({"radius": self.radii.size} if self.radii.size else {}),
        }

    def frame(self, sim) -> dict[str, np.ndarray]:
        """The per-frame variables at the simulation's current state."""
        energy = sim.model.energy(sim.state, sim.t)  # leaves the state's loads in the model
        f = Frame(self, sim, energy)
        return {o.name: o.compute(f) for o in self.outputs()}

    def flux_by_radius(self, model, X: np.ndarray) -> np.ndarray:
        """The flux (um^3/s) through each disk of ``radii`` of the loads ``model`` holds."""
        pts, weights, normal = self._radii_quad
        mu = self.scene.fluid.viscosity
        along = sum(rs_velocity(pts, *src, mu) for src in model.sources(X)) @ normal
        ends = np.cumsum([0] + [w.size for w in weights])
        return np.array(
            [w @ along[a:b] for w, a, b in zip(weights, ends[:-1], ends[1:], strict=True)]
        )

    def flux(self, model, X: np.ndarray) -> float:
        """The flux (um^3/s) through the disk of the loads ``model`` holds for positions X."""
        mu = self.scene.fluid.viscosity
        return sum(disk_flux(self.disk, *s, mu, quadrature=self._quad) for s in model.sources(X))

    def attrs(self) -> dict:
        extra = {} if self.average is None else {"flux_sample_interval_s": self.average.interval}
        return extra | {
            "flux_disk_center_um": list(self.disk.center),
            "flux_disk_normal": list(self.disk.normal),
            "flux_disk_radius_um": self.disk.radius,
            "n_points": np.diff(self.scene.offsets).tolist(),
            "n_hook_segments": [hook_segments(self.scene, f) for f in range(self.scene.n_flagella)],
        }


def _padding(offsets: np.ndarray, width: int) -> np.ndarray:
    """Index (F, width) into a packed array, -1 where a flagellum is shorter."""
    idx = np.full((offsets.size - 1, width), -1, dtype=np.int64)
    for f in range(offsets.size - 1):
        n = offsets[f + 1] - offsets[f]
        idx[f, :n] = offsets[f] + np.arange(n)
    return idx


def _pad(packed: np.ndarray, idx: np.ndarray, fill=np.nan) -> np.ndarray:
    out = packed[np.maximum(idx, 0)]
    out = out.astype(np.result_type(out, np.asarray(fill)), copy=False)
    out[idx < 0] = fill
    return out


class FluxAverage:
    """A callback that samples the flux every ``every`` steps (``interval`` s) for a frame's
    flux_mean: :meth:`take` gives the mean of the samples since the last take and starts
    anew.  A frame's own step is a sample step, and its sample its interval's last,
    whichever of this callback and the writer the loop calls first.

    A checkpoint keeps the last take's sums (:meth:`memory`), so that a resumed run, which
    recomputes its checkpoint's frame, gives it the same mean (:meth:`resume`)."""

    def __init__(self, every: int, interval: float, spec_flux):
        self.every = every
        self.interval = interval
        self._flux = spec_flux  # (model, X) -> um^3/s
        self._sum, self._count, self._taken = 0.0, 0, (np.nan, 0)
        self._skip_through = -1  # steps already in the sums (a resumed run's first)
        self._sampled = -1  # the last step sampled

    def __call__(self, sim) -> None:
        if sim.step <= self._skip_through or sim.step == self._sampled:
            return
        sim.model.state_loads(sim.state, sim.t)
        self._sum += self._flux(sim.model, sim.state.X)
        self._count += 1
        self._sampled = sim.step

    def take(self, sim) -> float:
        """Mean flux (um^3/s) of the samples since the last take, this step's the last
        (NaN: none)."""
        self(sim)
        mean = self._sum / self._count if self._count else np.nan
        self._taken = (self._sum, self._count)
        self._sum, self._count = 0.0, 0
        return mean

    def memory(self) -> dict[str, np.ndarray]:
        """The last take's sums, for a checkpoint written after that frame."""
        return {"flux_sum": np.array(self._taken[0]), "flux_count": np.array(self._taken[1])}

    def resume(self, memory: dict, step: int) -> None:
        """Go on from a checkpoint at ``step``: its frame's sums as the pending ones (a
        checkpoint from before flux_mean: NaN for that frame), its sample not taken again."""
        self._sum = float(memory.get("flux_sum", np.nan))
        self._count = int(memory.get("flux_count", 1))
        self._skip_through = step


def sample_every(interval: float, frame_steps: int, dt: float) -> int:
    """Steps between flux samples: the divisor of ``frame_steps`` closest to ``interval``
    s, so every frame's own step is sampled (and a resumed run's first)."""
    target = interval / dt
    divisors = [d for d in range(1, frame_steps + 1) if frame_steps % d == 0]
    return min(divisors, key=lambda d: (abs(d - target), d))
