"""What is recorded at output cadence: the variables of the dataset and one frame of them.

:class:`FrameSpec` knows the dataset's layout for a scene (dimensions, units, long names)
and computes one frame from a simulation; the writers in :mod:`flagsim.simulation.output`
store frames in memory or append them to a file.  Per-flagellum arrays are padded to the
longest flagellum (NaN, or -1 for integers).
"""

from __future__ import annotations

import numpy as np

from flagsim.hydro import Disk, disk_flux, disk_quadrature, rs_velocity
from flagsim.model.scene import Scene, hook_segments

ENERGY_KINDS = ("bend", "twist", "shear", "stretch")

# stepper attribute -> (variable, dtype, attrs); counts are of the whole run, resumes included
STEPPER_COUNTS = {
    "accepted": ("substeps", "i8", {"long_name": "substeps taken since the run started"}),
    "rejected": (
        "substeps_rejected",
        "i8",
        {"long_name": "substeps rejected (and retried) since the run started"},
    ),
    "factorizations": (
        "factorizations",
        "i8",
        {"long_name": "factorizations of the implicit matrix since the run started"},
    ),
    "h": ("substep", "f8", {"units": "s", "long_name": "substep in force (inf: the step dt)"}),
    "cluster_blocks": (
        "cluster_blocks",
        "i8",
        {"long_name": "blocks of nodes an implicit cluster may hold"},
    ),
}


class FrameSpec:
    """Dataset layout of a scene and the frame computation."""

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
        # what the stepper did, where it keeps count (the adaptive and implicit ones)
        self._stepper_keys = [k for k in STEPPER_COUNTS if hasattr(stepper, k)]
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
        self._nodes = _padding(scene.offsets, self.n_points)
        seg_offsets = scene.offsets - np.arange(scene.n_flagella + 1)
        self._segs = _padding(seg_offsets, self.n_points - 1)
        self._tips = scene.offsets[1:] - 1
        self._first_segs = seg_offsets[:-1]
        self._has_motor = np.array([fl.motor is not None for fl in scene.flagella])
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
                {"radius": (("radius",), self.radii, {"units": "um", "long_name": "disk radius"})}
                if self.radii.size
                else {}
            ),
        }

    def variables(self) -> dict[str, tuple]:
        """Per-frame variables: name -> (dims after time, dtype, attrs)."""
        v = {
            "X": (
                ("flagellum", "point", "xyz"),
                "f8",
                {"units": "um", "long_name": "centreline position"},
            ),
            "tip": (
                ("flagellum", "xyz"),
                "f8",
                {"units": "um", "long_name": "position of the free end"},
            ),
            "torsion": (
                ("flagellum", "segment"),
                "f8",
                {"units": "um-1", "long_name": "torsion dD1/ds . D2 (< 0 left-handed)"},
            ),
            "motor_rate": (
                ("flagellum",),
                "f8",
                {"units": "Hz", "long_name": "motor rate (> 0 counterclockwise)"},
            ),
            "motor_torque": (
                ("flagellum",),
                "f8",
                {
                    "units": "g um2 s-2",
                    "long_name": "torque the motor delivers about its axis, "
                    "-a3 (omega3 - omega3_rest) of the first segment, at the motor (> 0 turning "
                    "counterclockwise; 1 g um2 s-2 = 1e6 pN nm)",
                },
            ),
            "energy": (
                ("kind",),
                "f8",
                {"units": "g um2 s-2", "long_name": "elastic energy, Eq. (11)"},
            ),
            "flux": (
                (),
                "f8",
                {
                    "units": "um3 s-1",
                    "long_name": "volumetric flux through the disk along its normal",
                },
            ),
        }
        if self.average is not None:
            v["flux_mean"] = (
                (),
                "f8",
                {
                    "units": "um3 s-1",
                    "long_name": "flux through the disk averaged over the frame's interval "
                    "(samples every `flux_sample_interval_s`, the frame's own the last)",
                },
            )
        if self.triads:
            v["D"] = (
                ("flagellum", "point", "director", "xyz"),
                "f8",
                {"long_name": "material triad: D[..., i, :] is the director D^(i+1)"},
            )
        if self.scene.n_flagella > 1:
            v["contact_force"] = (
                ("flagellum",),
                "f8",
                {
                    "units": "g um s-2",
                    "long_name": "sum of the magnitudes of the repulsive forces on the "
                    "flagellum's points (1 g um s-2 = 1000 pN)",
                },
            )
        if self.has_polymorph:
            v["polymorph"] = (
                ("flagellum", "segment"),
                "i8",
                {"long_name": "polymorph state: 0 rest form, i after transition i"},
            )
        if self.n_tracers:
            v["tracers"] = (
                ("tracer", "xyz"),
                "f8",
                {"units": "um", "long_name": "passive tracer position"},
            )
        for key in self._stepper_keys:
            name, dtype, attrs = STEPPER_COUNTS[key]
            v[name] = ((), dtype, attrs)
        if self.radii.size:
            v["flux_by_radius"] = (
                ("radius",),
                "f8",
                {
                    "units": "um3 s-1",
                    "long_name": "flux through disks concentric with the flux disk, of radius "
                    "`radius` (output.flux.radii)",
                },
            )
        return v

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
            **({"radius": self.radii.size} if self.radii.size else {}),
        }

    def frame(self, sim) -> dict[str, np.ndarray]:
        """The per-frame variables at the simulation's current state."""
        model, state = sim.model, sim.state
        sc = self.scene
        e = model.energy(state, sim.t)  # leaves this state's loads and strains in the model
        j = self._first_segs
        sources = model.sources(state.X)  # the nodes' and a cell body's
        mu = sc.fluid.viscosity
        flux = self.flux(model, state.X)
        out = {
            "X": _pad(state.X, self._nodes),
            "tip": state.X[self._tips],
            "torsion": _pad(model.omega[:, 2], self._segs),
            "motor_rate": np.array(
                [fl.motor.rate_at(sim.t) if fl.motor else 0.0 for fl in sc.flagella]
            ),
            "motor_torque": np.where(
                self._has_motor, sc.a[j, 2] * (model.omega0[j, 2] - model.omega[j, 2]), np.nan
            ),
            "energy": e.sum(axis=0),
            "flux": np.array(flux),
        }
        if self.average is not None:
            out["flux_mean"] = np.array(self.average.take())
        if self.triads:
            out["D"] = _pad(state.D, self._nodes)
        if sc.n_flagella > 1:
            norms = np.sqrt((model.g_contact**2).sum(axis=1))
            out["contact_force"] = np.add.reduceat(norms, sc.offsets[:-1])
        if self.has_polymorph:
            out["polymorph"] = _pad(model.polymorph_state(), self._segs, fill=-1)
        if self.n_tracers:
            out["tracers"] = state.P.copy()
        for key in self._stepper_keys:
            name, dtype, _ = STEPPER_COUNTS[key]
            out[name] = np.array(getattr(sim.stepper, key), dtype=dtype)
        if self.radii.size:
            pts, weights, normal = self._radii_quad
            along = sum(rs_velocity(pts, *src, mu) for src in sources) @ normal
            ends = np.cumsum([0] + [w.size for w in weights])
            out["flux_by_radius"] = np.array(
                [w @ along[a:b] for w, a, b in zip(weights, ends[:-1], ends[1:], strict=True)]
            )
        return out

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
    anew.  It runs before the writer, so a frame's own sample is its interval's last.

    A checkpoint keeps the last take's sums (:meth:`memory`), so that a resumed run, which
    recomputes its checkpoint's frame, gives it the same mean (:meth:`resume`)."""

    def __init__(self, every: int, interval: float, spec_flux):
        self.every = every
        self.interval = interval
        self._flux = spec_flux  # (model, X) -> um^3/s
        self._sum, self._count, self._taken = 0.0, 0, (np.nan, 0)
        self._skip_through = -1  # steps already in the sums (a resumed run's first)

    def __call__(self, sim) -> None:
        if sim.step <= self._skip_through:
            return
        sim.model.loads(sim.state.X, sim.state.D, sim.t)
        self._sum += self._flux(sim.model, sim.state.X)
        self._count += 1

    def take(self) -> float:
        """Mean flux (um^3/s) of the samples since the last take (NaN: none)."""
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
