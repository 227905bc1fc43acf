"""Probes of a saved state: a run's checkpoint (its job directory) or a stored state (an
.npz with X, D, t and the overrides of the run it came from), measured again or stepped
on from, each returning a pandas DataFrame (``flagsim-probe`` prints them).

- :func:`flux_disks`, :func:`flux_parts`: where a disk is put, and which loads drive it,
  decide what "the flux" of several flagella is (docs/results.md);
- :func:`lateral_flow`: the flow beside a flagellum, its motor's reaction apart;
- :func:`rotation_resistance`: the shape turned rigidly at several spacings;
- :func:`step_map`: the largest eigenvalues of the step map there (ARPACK);
- :func:`step_convergence`, :func:`refresh`, :func:`bundle_motion`: the run's stepper on
  from there at other steps, factorization ages or overrides.

Units: um, s, g; forces in pN, torques in pN nm where a column says so.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from flagsim.config import compose
from flagsim.config.build import build_scene_from, flux_disk, to_config
from flagsim.config.schema import Config
from flagsim.config.solver import stepper_from
from flagsim.dynamics.body import BodyState
from flagsim.dynamics.implicit import held_step, with_settings
from flagsim.dynamics.rhs import Model, State
from flagsim.hydro import Disk, disk_flux
from flagsim.kernels.contact import close_pairs
from flagsim.kernels.rod import rotate_frames
from flagsim.simulation.checkpoint import checkpoint_path
from flagsim.simulation.diagnostics import stepper_counts
from flagsim.simulation.progress import remedy_counts

# Above this eps/ds the dense resistance solve stops converging in ds: a 2.94 um rod at
# eps 0.35 um gives the same flux to 0.3 % at eps/ds 2.3-4.4, 4 % off at 5.
MAX_EPS_OVER_DS = 4.5


@dataclass
class RunState:
    """A run's scene at a state: its config, a model of it, the state (X um, D) at time t
    (s) with what it carries beside its nodes (a cell body's pose, the constant-torque
    motors' ``drive``), and what its stepper kept there (``memory``; empty for a state
    without)."""

    config: Config
    model: Model
    X: np.ndarray
    D: np.ndarray
    t: float
    memory: dict[str, np.ndarray] = field(default_factory=dict)
    body: BodyState | None = None
    drive: np.ndarray | None = None

    def state(self) -> State:
        """A copy of the state, without tracers."""
        body = None if self.body is None else dataclasses.replace(self.body)
        drive = None if self.drive is None else self.drive.copy()
        return State(self.X.copy(), self.D.copy(), np.zeros((0, 3)), body, drive)


def run_state(
    run: str | Path,
    state: str | Path | None = None,
    precision: str | None = None,
    overrides: list[str] | tuple[str, ...] = (),
) -> RunState:
    """The state of a job directory ``run`` (its .hydra/config.yaml, with dotlist
    ``overrides`` such as ``solver.refresh=100``) at its checkpoint or at ``state`` (an
    .npz with X, D, t); the sums in ``precision`` (None: the run's).  ``run`` may also be
    a stored state itself (tests/data/NAME.npz: X, D, t and the command-line ``overrides``
    of the run it came from, to which ``overrides`` are added), so that a measurement on
    it needs no job directory."""
    run = str(run)
    if run.endswith(".npz"):
        with np.load(run) as z:
            stored = z["overrides"].tolist()
        run_dt = compose(stored).solver.dt
        cfg = OmegaConf.to_container(compose([*stored, *overrides]), resolve=True)
        state = state or run
    else:
        stored = OmegaConf.load(f"{run}/.hydra/config.yaml")
        run_dt = stored.solver.dt
        cfg = OmegaConf.to_container(
            OmegaConf.merge(stored, OmegaConf.from_dotlist(list(overrides))), resolve=True
        )
    cfg.pop("hydra", None)
    config = to_config(cfg)
    model = Model(build_scene_from(config), precision or config.solver.precision)
    with np.load(state or checkpoint_path(f"{run}/result.h5")) as data:
        # a checkpoint counts the run's own steps: an overridden solver.dt must not rescale them
        t = float(data["t"]) if "t" in data.files else int(data["step"]) * float(run_dt)
        memory = {
            k.removeprefix("stepper_"): data[k] for k in data.files if k.startswith("stepper_")
        }
        pose = {k.removeprefix("body_"): data[k] for k in data.files if k.startswith("body_")}
        if model.mobility is not None and not pose:
            raise ValueError(f"{state or run}: the scene has a cell body, the state no pose")
        body = BodyState(**pose) if pose else None
        drive = data["drive"] if "drive" in data.files else model.initial_state().drive
        return RunState(config, model, data["X"], data["D"], t, memory, body, drive)


def _loaded(run: str | Path, state: str | Path | None):
    """(run state, disk centre, disk normal), the model holding that state's loads
    (model.g, model.m, model.g_contact) as a frame's flux sees them."""
    import h5py

    rs = run_state(run, state)
    rs.model.energy(rs.state(), rs.t)
    with h5py.File(f"{run}/result.h5", "r") as f:
        centre, normal = np.asarray(f.attrs["flux_disk_center_um"]), f.attrs["flux_disk_normal"]
    return rs, centre, np.asarray(normal)


def flux_disks(
    run: str | Path, state: str | Path | None, radii: list[float], heights: list[float]
) -> pd.DataFrame:
    """The flux (um^3/s) through disks of several radii (um) at several heights (um along
    the normal from the run's own disk), all normal to it and centred on its axis: a row
    per height, a column per radius."""
    rs, centre, normal = _loaded(run, state)
    sources, mu = rs.model.sources(rs.X), rs.model.scene.fluid.viscosity
    rows = []
    for h in heights:
        row = {"t_s": rs.t, "height_um": h}
        for r in radii:
            disk = Disk(tuple(centre + h * normal), tuple(normal), r)
            row[f"radius_{r:g}_um"] = sum(disk_flux(disk, *src, mu) for src in sources)
        rows.append(row)
    return pd.DataFrame(rows)


def flux_parts(run: str | Path, state: str | Path | None, radii: list[float]) -> pd.DataFrame:
    """The flux through the run's disk and concentric ones of ``radii`` split by the part of
    each flagellum whose loads drive it (:meth:`~flagsim.dynamics.rhs.Model.load_parts`),
    with each part's net force along the disk's normal (pN): what a point motor's tether
    reaction adds (docs/results.md); with a cell body, its part ("body") is the motors'
    reaction, which the motor nodes then no longer carry."""
    rs, centre, normal = _loaded(run, state)
    model, X = rs.model, rs.X
    sc = model.scene
    sources = model.sources(X)
    parts = {name: [(X, g, m, sc.eps)] for name, (g, m) in model.load_parts().items()}
    parts |= {"body": sources[1:]} if len(sources) > 1 else {}
    rows = []
    for name, srcs in (parts | {"all": sources}).items():
        force = sum(g.sum(0) for _, g, _, _ in srcs) @ normal
        row = {"t_s": rs.t, "part": name, "force_along_normal_pN": float(force * 1e3)}
        for r in radii:
            disk = Disk(tuple(centre), tuple(normal), r)
            row[f"radius_{r:g}_um"] = sum(disk_flux(disk, *s, sc.fluid.viscosity) for s in srcs)
        rows.append(row)
    return pd.DataFrame(rows)


def rotation_resistance(
    run: str | Path, state: str | Path | None, spacings: list[float]
) -> pd.DataFrame:
    """A run's shape frozen and turned rigidly at 100 Hz about its disk's normal through the
    filaments' centroid, its filaments resampled at each of ``spacings`` (um; the hooks'
    nodes kept): the thrust (pN along the normal), torque (pN nm) and flux (um^3/s, the
    run's disk) of the loads that motion needs, for all the flagella and for the first
    alone.  Equal rows say the discrete hydrodynamics of this geometry is converged in the
    spacing, so a gap between runs at two spacings is in their dynamics (docs/accuracy.md,
    "A bundle's flux and the step")."""
    from flagsim.analysis.flow import resampled, rigid_rotation_loads

    rs = run_state(run, state, "float64")
    sc, X = rs.model.scene, rs.X
    disk = flux_disk(rs.config, sc)
    normal = np.asarray(disk.normal, float)
    if min(spacings) < sc.eps / MAX_EPS_OVER_DS:
        raise ValueError(
            f"spacing {min(spacings):g} um is under eps/{MAX_EPS_OVER_DS:g} = "
            f"{sc.eps / MAX_EPS_OVER_DS:.3g} um: a resistance problem on blobs that much wider "
            "than their spacing is ill-conditioned (its loads turn to noise); use coarser spacings"
        )
    rods = [(sc.view(sc.s, f), sc.view(X, f), fl.hook_length) for f, fl in enumerate(sc.flagella)]
    middle = np.concatenate([x[s > 0.25 * s[-1]] for s, x, _ in rods]).mean(0)
    rows = []
    for ds in spacings:
        for name, chosen in (("all", rods), ("first alone", rods[:1])):
            P = np.concatenate([resampled(s, x, hook, ds) for s, x, hook in chosen])
            g, m = rigid_rotation_loads(P, sc.eps, sc.fluid.viscosity, middle, normal, 100.0)
            torque = np.cross(P - middle, g).sum(0) + m.sum(0)
            rows.append(
                {
                    "t_s": rs.t,
                    "filament_ds_um": ds,
                    "flagella": name,
                    "nodes": P.shape[0],
                    "thrust_pN": float(g.sum(0) @ normal * 1e3),
                    "torque_pN_nm": float(torque @ normal * 1e6),
                    "flux_um3_s": disk_flux(disk, P, g, m, sc.eps, sc.fluid.viscosity),
                }
            )
    finest = {r["flagella"]: r for r in rows if r["filament_ds_um"] == min(spacings)}
    for r in rows:
        f = finest[r["flagella"]]
        r["flux_vs_finest_pct"] = f"{100 * (r['flux_um3_s'] / f['flux_um3_s'] - 1):+.3f}"
        r["thrust_vs_finest_pct"] = f"{100 * (r['thrust_pN'] / f['thrust_pN'] - 1):+.3f}"
    return pd.DataFrame(rows)


def lateral_flow(
    run: str | Path, state: str | Path | None, radius: float, heights: list[float]
) -> tuple[dict, pd.DataFrame]:
    """The flow a run's first flagellum drives beside it (:func:`flagsim.analysis.flow.
    lateral_flow`), with the rod's axial force on the fluid (pN, the reaction left out) and
    the motor torque (pN nm): how a motor model acts on a neighbour's hook."""
    from flagsim.analysis import flow

    rs, _, _ = _loaded(run, state)
    summary = {
        "t_s": rs.t,
        "rod_axial_force_pN": flow.rod_axial_force(rs.model),
        "motor_torque_pN_nm": flow.motor_torque(rs.model),
    }
    return summary, pd.DataFrame(flow.lateral_flow(rs.model, rs.X, radius, heights))


def step_map_eigenvalues(model, start: State, step, k: int = 4) -> np.ndarray:
    """The ``k`` largest eigenvalues (by modulus) of the linearization of ``step`` (State ->
    State) at ``start``'s nodes: central differences of 1e-6 (um, rad) handed to ARPACK,
    motor nodes held (and what the state carries beside its nodes).  |eigenvalue| > 1: the
    step amplifies a perturbation there."""
    import scipy.sparse.linalg as sla

    X, D = start.X, start.D
    n = X.shape[0]
    free = np.ones(n, dtype=bool)
    free[model.motor_increments(0.0, 0.0)[0]] = False

    def shifted(v, a):
        v = v.reshape(n, 6)
        turned = np.empty_like(D)
        rotate_frames(D, a * v[:, 3:], 1.0, turned)
        return dataclasses.replace(start, X=X + a * v[:, :3], D=turned)

    def apply(v):
        a, b = step(shifted(v, 1e-6)), step(shifted(v, -1e-6))
        turn = np.einsum("kij,kil->kjl", a.D, b.D)
        axial = turn[:, [2, 0, 1], [1, 2, 0]] - turn[:, [1, 2, 0], [2, 0, 1]]
        out = np.hstack([a.X - b.X, axial / 2]) / 2e-6
        out[~free] = 0.0
        return out.ravel()

    op = sla.LinearOperator((6 * n, 6 * n), matvec=apply, dtype=float)
    ev = sla.eigs(op, k=k, which="LM", tol=1e-3, maxiter=300, return_eigenvectors=False)
    return ev[np.argsort(-np.abs(ev))]


def step_map(
    run: str | Path, state: str | Path | None, dt: float, blocks: list[int]
) -> pd.DataFrame:
    """The largest eigenvalues of the step map of a run's scene at a state
    (:func:`step_map_eigenvalues`): forward Euler at 1e-7 s and the implicit stepper at
    ``dt`` per block size.  Float64 sums (float32 would be noise in the differences)."""
    from flagsim.dynamics.steppers import euler

    rs = run_state(run, state, "float64")
    model, start, t = rs.model, rs.state(), rs.t
    model.loads(start.X, start.D, t)
    pairs = model.contact_pairs
    cases = [("euler", 1e-7, lambda y: euler(model, y, t, 1e-7))]
    cases += [(f"implicit, block {b}", dt, held_step(model, start, t, dt, block=b)) for b in blocks]
    rows = []
    for name, h, step in cases:
        ev = step_map_eigenvalues(model, start, step)
        rows.append(
            {
                "t_s": t,
                "contact_pairs": pairs,
                "stepper": name,
                "dt_s": h,
                "largest_abs_eigenvalue": float(np.abs(ev[0])),
                "eigenvalues": " ".join(f"{z.real:.3g}{z.imag:+.2g}j" for z in ev),
            }
        )
    return pd.DataFrame(rows)


def _stepper(config: Config, model, integrator: str, dt: float, refresh=None, memory=None):
    """A stepper of the run's solver settings (``refresh`` steps between refreshes: the
    run's when None), its memory recalled from ``memory``."""
    sol = dataclasses.replace(
        config.solver, integrator=integrator, refresh=refresh or config.solver.refresh
    )
    stepper = stepper_from(sol, model.scene.eps, dt)
    if memory and hasattr(stepper, "recall"):
        stepper.recall(memory)
    return stepper


def step_convergence(
    run: str | Path,
    state: str | Path | None,
    span: float,
    dts: list[float],
    every: float,
    overrides: list[str] | tuple[str, ...] = (),
    euler: bool = False,
    stepper_settings: dict | None = None,
    variants: list[dict] | tuple[dict, ...] = ({},),
) -> pd.DataFrame:
    """The run's stepper (its solver config with ``overrides``, step control on) from a
    run's state for ``span`` s at each step of ``dts``, and with ``euler`` the paper's
    scheme too (forward Euler at 1e-7 s, float64 sums): every flagellum's tip against the
    finest run's (the last row's) at each output time (``every`` s), the mean flux through
    the run's disk at those times against the finest run's, the closest approach of two
    flagella (um; inf: none within 2 D_m) and the largest shear/stretch strain at those
    times, and what each cost.  ``stepper_settings``: implicit stepper settings by field
    name (those of ``solver.implicit.*`` and ``solver.operator.*``: ``wobble``,
    ``first_merge``, ``hold`` ...), over the run's, to measure what each buys; each of
    ``variants`` (more such settings on top) is run at each step, in the order given, or
    at its own step where it names one (``dt``)."""
    if every > span:
        raise ValueError(f"--every {every} s is longer than --span {span} s: no tip to match")
    cases = []
    for v in variants:
        own = {k: x for k, x in v.items() if k != "dt"}
        steps = [float(v["dt"])] if "dt" in v else sorted(dts, reverse=True)
        cases += [(None, dt, None, own) for dt in steps]
    cases.sort(key=lambda case: -case[1])  # the finest last
    cases += [("euler", 1e-7, "float64", {})] if euler else []
    tips, fluxes, rows = [], [], []
    for integrator, dt, precision, variant in cases:
        rs = run_state(run, state, precision, overrides)
        model = rs.model
        integrator = integrator or rs.config.solver.integrator
        stepper = _stepper(rs.config, model, integrator, dt)
        if integrator == "implicit":
            stepper = with_settings(stepper, {**(stepper_settings or {}), **variant})
        st, per = rs.state(), round(every / dt)
        sc = model.scene
        ends, disk = sc.offsets[1:] - 1, flux_disk(rs.config, sc)
        tips.append([])
        fluxes.append([])
        closest, strain, spent = math.inf, 0.0, 0.0
        for i in range(round(span / dt)):
            start = time.perf_counter()
            st = stepper(model, st, rs.t + i * dt, dt)
            spent += time.perf_counter() - start
            if (i + 1) % per == 0:
                t = rs.t + (i + 1) * dt
                tips[-1].append(st.X[ends].copy())
                model.loads(st.X, st.D, t)
                srcs = model.sources(st.X)
                fluxes[-1].append(sum(disk_flux(disk, *p, sc.fluid.viscosity) for p in srcs))
                strain = max(strain, float(np.abs(model.sigma).max()))
                closest = min(closest, _closest(st.X, sc))
        counts = stepper_counts(stepper)
        rows.append(
            {
                "t0_s": rs.t,
                "integrator": integrator,
                "dt_s": dt,
                **(
                    {"variant": " ".join(f"{k}={v}" for k, v in variant.items())}
                    if any(variants)
                    else {}
                ),
                "substeps": counts.get("accepted", round(span / dt)),
                "rejected": counts.get("rejected", 0),
                "factorizations": counts.get("factorizations", 0),
                "step_control": remedy_counts(counts["remedies"]).removeprefix("; step control: ")
                if "remedies" in counts
                else "",
                "wall_s": round(spent, 1),
                "closest_um": closest,
                "max_strain": strain,
            }
        )
    finest, finest_flux = np.array(tips[-1]), np.mean(fluxes[-1])
    for row, tip, flux in zip(rows, tips, fluxes, strict=True):
        gap = np.linalg.norm(np.array(tip) - finest, axis=-1)
        row["tip_vs_finest_um"] = " ".join(f"{g:.3g}" for g in gap.max(axis=-1))
        row["flux_mean_um3_s"] = float(np.mean(flux))
        row["flux_vs_finest"] = float(np.mean(flux) / finest_flux - 1)
    return pd.DataFrame(rows)


def _closest(X: np.ndarray, sc) -> float:
    """The least distance between points of two flagella (um), inf beyond 2 D_m."""
    if sc.n_flagella < 2:
        return math.inf
    pairs = close_pairs(X, sc.owner, 2 * sc.contact.distance)
    if len(pairs) == 0:
        return math.inf
    return float(np.linalg.norm(X[pairs[:, 0]] - X[pairs[:, 1]], axis=1).min())


def refresh(
    run: str | Path,
    state: str | Path | None,
    span: float,
    refreshes: list[int],
    euler_dt: float,
    skip: int = 10,
) -> pd.DataFrame:
    """The flux (um^3/s, the run's disk) after every step of the run's implicit stepper,
    its memory recalled, for ``span`` s from the run's checkpoint (or ``state``) at each
    factorization age limit of ``refreshes`` (steps between refreshes), against forward
    Euler at ``euler_dt`` s (float64 sums) at the same times: its mean, its mean gap to
    Euler's over all steps, one step after and on the step before a scheduled refresh, its
    largest gap, and the largest distance of a node from Euler's at the end (um); the
    first ``skip`` steps, where a stored state (a checkpoint falls just before a refresh)
    snaps back to the slow manifold, left out of the flux columns.  In a bundle the
    factorization's age showed as a sawtooth until the contacts were taken apart from the
    co-rotated rod operator (docs/accuracy.md, "The implicit operator between refreshes")."""

    def trajectory(integrator, dt, precision, refresh, stride):
        rs = run_state(run, state, precision)
        config, model = rs.config, rs.model
        t0 = round(rs.t / config.solver.dt) * config.solver.dt  # the run's own steps
        disk, mu = flux_disk(config, model.scene), model.scene.fluid.viscosity
        stepper = _stepper(config, model, integrator, dt, refresh, rs.memory)
        done = stepper_counts(stepper).get("factorizations", 0)
        st, fluxes, start = rs.state(), [], time.perf_counter()
        for i in range(round(span / dt)):
            st = stepper(model, st, t0 + i * dt, dt)
            if (i + 1) % stride == 0:
                model.energy(st, t0 + (i + 1) * dt)  # leaves the state's loads in the model
                fluxes.append(sum(disk_flux(disk, *src, mu) for src in model.sources(st.X)))
        wall = time.perf_counter() - start
        factored = stepper_counts(stepper).get("factorizations", 0) - done
        return np.array(fluxes), st.X, factored, wall

    dt = OmegaConf.load(f"{run}/.hydra/config.yaml").solver.dt
    euler, X_euler, _, wall = trajectory("euler", euler_dt, "float64", 1, round(dt / euler_dt))
    rows = []
    for every in refreshes:
        f, X, factored, wall_i = trajectory("implicit", dt, None, every, 1)
        steps = np.arange(1, f.size + 1)  # the state after step k
        kept = steps > skip
        gap = (f - euler)[kept]
        after = steps[kept] % every == 1 % every
        before = steps[kept] % every == 0
        rows.append(
            {
                "stepper": f"implicit {dt:g} s, refresh {every}",
                "mean_flux": round(float(f[kept].mean()), 2),
                "gap_mean": round(float(gap.mean()), 2),
                "gap_after_refresh": round(float(gap[after].mean()), 2),
                "gap_before_refresh": round(float(gap[before].mean()), 2),
                "largest_gap": round(float(np.abs(gap).max()), 2),
                "node_gap_um": float(f"{np.linalg.norm(X - X_euler, axis=1).max():.2g}"),
                "factorizations": factored,
                "wall_s": round(wall_i, 1),
            }
        )
    euler_row = {k: "" for k in rows[0]} | {"stepper": f"euler {euler_dt:g} s, float64"}
    euler_row["mean_flux"] = round(float(euler[skip:].mean()), 2)
    return pd.DataFrame([euler_row | {"wall_s": round(wall, 1)}, *rows])


def _forward(state: State, rates) -> dict:
    """A cell body's velocity along its axis (um/s), as a sample's column; none without."""
    if state.body is None:
        return {}
    return {"body_forward_um_s": float(rates.carried[:3] @ state.body.rotation[:, 2])}


def bundle_motion(
    run: str | Path,
    state: str | Path | None,
    span: float,
    every: float,
    skip: float,
    overrides: list[str] | tuple[str, ...] = (),
    every_sample: bool = False,
) -> pd.DataFrame:
    """How a run's flagella move, every ``every`` s over ``span`` s of its own stepper from
    its checkpoint or a state (the first ``skip`` s, where a stored state settles, left
    out): the flux (um^3/s, its disk), the rigid motion closest to the velocities of the
    filaments' nodes (s > a quarter of each filament; :func:`~flagsim.analysis.metrics.
    rigid_motion`) as a turn about the disk's normal (Hz) and the tilt of its axis (deg),
    the root-mean-square node speed and the part of it no rigid motion explains (um/s),
    the filaments' elastic thrust along the normal (pN), the contact pairs and the sum of
    the contact forces' magnitudes on the nodes (pN), and with a cell body its velocity
    along its axis (um/s, > 0 forward): medians and 10-90 % ranges over the span.
    ``overrides``: config changes (e.g. ``solver.dt=2.5e-6``, to see what the step
    decides); ``every_sample``: a row per sample instead, to pair runs at other steps
    sample by sample."""
    from flagsim.analysis.metrics import rigid_motion

    rs = run_state(run, state, None, overrides)
    config, model, t0 = rs.config, rs.model, rs.t
    sc, dt = model.scene, config.solver.dt
    stepper = _stepper(config, model, config.solver.integrator, dt, None, rs.memory)
    disk = flux_disk(config, sc)
    normal = np.asarray(disk.normal, float)
    filament = np.concatenate(
        [sc.view(sc.s, f) > 0.25 * sc.view(sc.s, f)[-1] for f in range(sc.n_flagella)]
    )
    st, per, samples = rs.state(), round(every / dt), []
    for i in range(round(span / dt)):
        st = stepper(model, st, t0 + i * dt, dt)
        t = t0 + (i + 1) * dt
        if (i + 1) % per or t - t0 < skip - 1e-12:
            continue
        rates = model.rates(st, t)
        V = rates.V
        _, omega, rest = rigid_motion(st.X[filament], V[filament])
        elastic = (model.g - model.g_contact)[filament].sum(0)
        samples.append(
            {
                "t_s": f"{t:.6f}",
                "flux_um3_s": sum(
                    disk_flux(disk, *src, sc.fluid.viscosity) for src in model.sources(st.X)
                ),
                "turn_Hz": omega @ normal / (2 * np.pi),
                "turn_axis_tilt_deg": np.degrees(
                    np.arccos(abs(omega @ normal) / np.linalg.norm(omega))
                ),
                "node_speed_um_s": np.sqrt((V[filament] ** 2).sum(1).mean()),
                "not_rigid_um_s": np.sqrt((rest**2).sum(1).mean()),
                "thrust_pN": elastic @ normal * 1e3,
                "contact_pairs": float(model.contact_pairs),
                "contact_pN": np.linalg.norm(model.g_contact, axis=1).sum() * 1e3,
            }
            | _forward(st, rates)
        )
    if not samples:
        raise ValueError(
            f"no sample: --span {span} s is not past --skip {skip} s by --every {every} s"
        )
    if every_sample:
        return pd.DataFrame(samples)
    rows, kept = [], [k for k in samples[0] if k != "t_s"]
    for name, q in (("median", 50), ("10 %", 10), ("90 %", 90)):
        row = {"t_s": f"{t0:g}-{t0 + span:g}", "samples": len(samples), "": name}
        rows.append(row | {k: float(np.percentile([r[k] for r in samples], q)) for k in kept})
    return pd.DataFrame(rows)
