"""``flagsim-bench``: measure on this machine what the solver costs.

    flagsim-bench kernel            # pairs/s of the regularized Stokes kernel (u and w)
    flagsim-bench kernel --numpy    # ... and of a plain vectorized-numpy version, side by side
    flagsim-bench kernel --backend cuda  # ... and of the GPU's (solver.backend=cuda)
    flagsim-bench step              # cost of one time step, and what each feature adds
    flagsim-bench stability         # stability map: largest stable step per integrator,
                                    #   over (ds, eps) and the moduli, vs the estimate
    flagsim-bench split             # one step split into kernel / rod / contact / output
    flagsim-bench stability --implicit  # the implicit stepper's largest stable steps
    flagsim-bench speedup           # wall time per simulated second, implicit against Euler
    flagsim-bench integrators       # error against cost of Euler and Heun
    flagsim-bench step-map RUN      # does a step amplify perturbations at RUN's state?
    flagsim-bench step-convergence RUN  # RUN's stepper at several steps from its state
    flagsim-bench refresh RUN       # RUN's loads between the implicit stepper's refreshes
    flagsim-bench flux-disks RUN    # the flux through disks of several sizes at RUN's state
    flagsim-bench flux-disks RUN --by-part  # ... split by motor / hook / filament / contact
    flagsim-bench rotation-resistance RUN  # RUN's shape turned rigidly, at several spacings
    flagsim-bench bundle-motion RUN  # how RUN's flagella move over a short span from its state

Prints a Markdown table of medians over repeats; docs/performance.md quotes it.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import statistics
import time

import numba
import numpy as np

from flagsim.dynamics.rhs import State
from flagsim.kernels.rod import loads, rotate_frames
from flagsim.kernels.stokes import rs_u_soa, rs_uw_soa
from flagsim.simulation.progress import remedy_counts


def numpy_uw(t, s, g, m, eps, mu):
    """The same sums as the kernel in plain vectorized numpy: the baseline to beat."""
    x = t[:, None, :] - s[None, :, :]
    r2 = np.einsum("ijk,ijk->ij", x, x)
    e2 = eps * eps
    ir = 1.0 / np.sqrt(r2 + e2)
    ir3 = ir**3
    ir5 = ir3 * ir * ir
    ir7 = ir5 * ir * ir
    gx = np.einsum("ijk,jk->ij", x, g)
    mx = np.einsum("ijk,jk->ij", x, m)
    c = ((r2 + 2.5 * e2) * ir5)[..., None]
    u = ((r2 + 2 * e2) * ir3)[..., None] * g + (gx * ir3)[..., None] * x + c * np.cross(m, x)
    w = (
        c * np.cross(g, x)
        + ((2.5 * e2 * e2 - 1.75 * e2 * r2 - 0.5 * r2 * r2) * ir7)[..., None] * m
        + ((1.5 * r2 + 5.25 * e2) * ir7 * mx)[..., None] * x
    )
    k = 1.0 / (8 * np.pi * mu)
    return k * u.sum(1), k * w.sum(1)


def _median_time(fn, repeats: int, min_time: float = 0.2) -> float:
    fn()  # compile / warm caches
    times = []
    for _ in range(repeats):
        n, t0 = 0, time.perf_counter()
        while True:
            fn()
            n += 1
            el = time.perf_counter() - t0
            if el >= min_time:
                break
        times.append(el / n)
    return statistics.median(times)


def bench_kernel(
    sizes=(303, 1212, 4000), repeats: int = 7, with_numpy: bool = False, backend: str = "cpu"
) -> list[dict]:
    """Pairs per second for n targets = n sources (the self-interaction of n nodes).

    With ``backend="cuda"`` also the GPU's, side by side, as the solver calls it each step
    (:class:`~flagsim.kernels.stokes_cuda.CudaSums`: host-device copies included)."""
    rng = np.random.default_rng(0)
    rows = []
    for n in sizes:
        x = np.ascontiguousarray(rng.random((3, n)) * 10)
        g = np.ascontiguousarray(rng.normal(size=(3, n)))
        m = np.ascontiguousarray(rng.normal(size=(3, n)))
        out6, out3 = np.empty((6, n)), np.empty((3, n))
        t_uw = _median_time(lambda: rs_uw_soa(x, x, g, m, 0.105, 1e-6, out6), repeats)  # noqa: B023
        t_u = _median_time(lambda: rs_u_soa(x, x, g, m, 0.105, 1e-6, out3), repeats)  # noqa: B023
        x32, g32, m32 = (a.astype(np.float32) for a in (x, g, m))
        out32 = np.empty((6, n), np.float32)
        t_32 = _median_time(
            lambda: rs_uw_soa(x32, x32, g32, m32, 0.105, 1e-6, out32),  # noqa: B023
            repeats,
        )
        row = {
            "n": n,
            "pairs": n * n,
            "uw_pairs_per_s": n * n / t_uw,
            "u_pairs_per_s": n * n / t_u,
            "uw_float32_pairs_per_s": n * n / t_32,
            "float32_speedup": t_uw / t_32,
        }
        if backend == "cuda":
            row.update(_cuda_kernel_row(x, g, m, repeats, t_uw))
        if with_numpy and n <= 1212:
            xt, gt, mt = x.T.copy(), g.T.copy(), m.T.copy()
            t_np = _median_time(lambda: numpy_uw(xt, xt, gt, mt, 0.105, 1e-6), 3)  # noqa: B023
            row["numpy_pairs_per_s"] = n * n / t_np
        rows.append(row)
    return rows


def _cuda_kernel_row(x, g, m, repeats: int, t_cpu: float) -> dict:
    from flagsim.kernels.stokes_cuda import CudaSums  # imports numba.cuda

    n, row = x.shape[1], {}
    for dtype, key in ((np.float64, ""), (np.float32, "_float32")):
        sums, a = CudaSums(), [np.ascontiguousarray(v, dtype) for v in (x, g, m)]
        uw, none = np.empty((6, n), dtype), np.zeros((3, 0), dtype)
        t = _median_time(lambda: sums(*a, none, 0.105, 1e-6, uw, none), repeats)  # noqa: B023
        row[f"cuda_uw{key}_pairs_per_s"] = n * n / t
        if not key:
            row["cuda_over_cpu"] = t_cpu / t
    return row


@numba.njit(parallel=True, fastmath=True, cache=True)
def _fma_chains(a, n):  # pragma: no cover - compiled
    out = np.empty(a.shape[0])
    for t in numba.prange(a.shape[0]):
        x0, x1, x2, x3, x4, x5 = a[t, 0], a[t, 1], a[t, 2], a[t, 3], a[t, 4], a[t, 5]
        x6, x7, x8, x9, x10, x11 = a[t, 6], a[t, 7], a[t, 8], a[t, 9], a[t, 10], a[t, 11]
        b, c = 0.999999, 1e-9
        for _ in range(n):
            x0 = x0 * b + c
            x1 = x1 * b + c
            x2 = x2 * b + c
            x3 = x3 * b + c
            x4 = x4 * b + c
            x5 = x5 * b + c
            x6 = x6 * b + c
            x7 = x7 * b + c
            x8 = x8 * b + c
            x9 = x9 * b + c
            x10 = x10 * b + c
            x11 = x11 * b + c
        out[t] = x0 + x1 + x2 + x3 + x4 + x5 + x6 + x7 + x8 + x9 + x10 + x11
    return out


def bench_peak(repeats: int = 5) -> list[dict]:
    """Scalar fused multiply-add throughput over all threads (12 independent chains each).

    x86 cores retire two scalar FMAs per cycle, so this gives the clock; the float64 vector
    peak is that times the SIMD lanes per FMA pipe (2 on AMD Zen 1's 128-bit units, 4 with
    full 256-bit AVX2 units).
    """
    a = np.random.default_rng(0).random((64, 12))
    n = 1_000_000
    t = _median_time(lambda: _fma_chains(a, n), repeats)
    fma_per_s = 64 * 12 * n / t
    return [
        {
            "scalar_fma_per_s": fma_per_s,
            "clock_GHz_if_2_fma_per_cycle": fma_per_s / 2 / numba.get_num_threads() / 1e9,
        }
    ]


def _bare_step(model, state, t, dt):
    """The least a step can do: elastic loads, one kernel call, Euler, motor constraint.

    No contact, polymorph or tracer code at all: the yardstick for what the full
    right-hand side costs a scene that does not use them.
    """
    sc = model.scene
    g, m = model.g, model.m
    loads(state.X, state.D, sc.seg, sc.ds, sc.a, sc.b, sc.omega0, g, m, model.omega, model.sigma)
    x = np.ascontiguousarray(state.X.T)
    uw = model._uw
    rs_uw_soa(
        x, x, np.ascontiguousarray(g.T), np.ascontiguousarray(m.T), sc.eps, sc.fluid.viscosity, uw
    )
    V = uw[:3].T + g * model._slip
    D = np.empty_like(state.D)
    rotate_frames(state.D, np.ascontiguousarray(uw[3:].T), dt, D)
    new = State(state.X + dt * V, D, state.P)
    model.constrain(new, t + dt)
    return new


def bench_step(ds: float = 0.03, repeats: int = 7) -> list[dict]:
    """Seconds per Euler step for scenes that model more and more (paper parameters)."""
    from flagsim.config.build import build_scene_from, to_config
    from flagsim.dynamics.rhs import Model
    from flagsim.dynamics.steppers import euler

    dt = 1e-7 * (ds / 0.03) ** 2
    base = {"discretization": {"ds": ds}}
    cases = [
        ("1 flagellum, bare core (yardstick)", {}, _bare_step),
        ("1 flagellum", {}, euler),
        ("1 flagellum, polymorph schedule (between kinks)", {"polymorph": {"start": 1.0}}, euler),
        ("1 flagellum, polymorph schedule (kink running)", {"polymorph": {"start": 0.0}}, euler),
        ("1 flagellum + 100 tracers", {"tracers": {"count": 100}}, euler),
        ("4 flagella, ring (contact search on)", {"scene": {"layout": "ring"}}, euler),
    ]
    rows = []
    yardstick = None
    for name, extra, stepper in cases:
        model = Model(build_scene_from(to_config({**base, **extra})))
        state = model.initial_state()
        steps = max(5, int(2e6 / model.scene.n_nodes**2))

        def run(model=model, state=state, stepper=stepper, steps=steps):
            st = state
            for i in range(steps):
                st = stepper(model, st, 1e-3 + i * dt, dt)

        per_step = _median_time(run, repeats, min_time=0.1) / steps
        yardstick = yardstick or per_step
        rows.append(
            {
                "scene": name,
                "nodes": model.scene.n_nodes,
                "us_per_step": per_step * 1e6,
                "vs_bare": per_step / yardstick,
            }
        )
    return rows


def _split_row(name: str, cfg: dict, repeats: int) -> dict:
    from types import SimpleNamespace

    from flagsim.config.build import build_scene_from, flux_disk, to_config
    from flagsim.dynamics.rhs import Model
    from flagsim.dynamics.steppers import euler
    from flagsim.kernels.contact import add_repulsion, close_pairs
    from flagsim.simulation.diagnostics import FrameSpec

    config = to_config(cfg)
    sc = build_scene_from(config)
    model = Model(sc)
    dt = config.solver.dt
    state = model.initial_state()
    for i in range(200):  # let the motors turn the rods a little
        state = euler(model, state, i * dt, dt)
    X, D, g, m = state.X, state.D, model.g, model.m
    x = np.ascontiguousarray(X.T)
    out = np.empty((6, sc.n_nodes))

    def rod():
        loads(X, D, sc.seg, sc.ds, sc.a, sc.b, model.omega0, g, m, model.omega, model.sigma)

    def kernel():
        gt, mt = np.ascontiguousarray(g.T), np.ascontiguousarray(m.T)
        rs_uw_soa(x, x, gt, mt, sc.eps, sc.fluid.viscosity, out)

    def contact():
        pairs = close_pairs(X, sc.owner, sc.contact.distance)
        add_repulsion(X, pairs, sc.ds_node, sc.contact.distance, sc.contact.stiffness, g.copy())

    spec = FrameSpec(sc, flux_disk(config, sc))
    sim = SimpleNamespace(model=model, state=state, t=0.0)
    every = max(1, round(config.output.every / dt))
    step = _median_time(lambda: euler(model, state, 0.0, dt), repeats, 0.1)
    row = {
        "scene": name,
        "nodes": sc.n_nodes,
        "step_us": step * 1e6,
        "kernel_us": _median_time(kernel, repeats, 0.1) * 1e6,
        "rod_mechanics_us": _median_time(rod, repeats, 0.1) * 1e6,
        "contact_us": _median_time(contact, repeats, 0.1) * 1e6 if sc.n_flagella > 1 else 0.0,
        "output_us": _median_time(lambda: spec.frame(sim), repeats, 0.1) / every * 1e6,
    }
    row["wall_s_per_simulated_s"] = (step + row["output_us"] * 1e-6) / dt
    return row


def bench_speedup(
    repeats: int = 3,
    steps: int = 200,
    bundles: tuple[str, ...] = ("tests/data/fig8_bundle.npz", "tests/data/fig8_tight_bundle.npz"),
    variants: tuple[str, ...] = (),
) -> list[dict]:
    """Wall time per simulated second at the paper's physics: the paper's forward Euler
    (1e-7 s, float64 sums) against `resolution=paper`'s default, the implicit stepper at
    5e-6 s with float32 sums (``steps`` steps, so its factorizations, every 50 steps, are
    amortized as in a run, and a substep it shortens counts), for 1 and 4 flagella timed
    alternately from the same spun-up state, and for the four in contact (each state of
    ``bundles`` that is there: Fig. 8's ring at t = 0.1566 s, and the tight bundle at
    0.316 s); medians over ``repeats``.  Each of ``variants`` ("merge=4", "refresh=100":
    settings of :class:`LinearlyImplicit`) adds a column and its speedup."""
    from flagsim.config.build import build_scene_from, to_config
    from flagsim.dynamics.implicit import LinearlyImplicit
    from flagsim.dynamics.rhs import Model
    from flagsim.dynamics.steppers import euler

    ring = {"scene": {"layout": "ring"}}
    scenes = [("1 flagellum", {}, None), ("4 flagella, ring", ring, None)]
    for path in bundles:
        if os.path.exists(path):
            t = float(np.load(path)["t"])
            scenes.append((f"4 flagella in contact, t = {t:.4g} s", ring, path))
    settings = {"": {}}
    for v in variants:
        key, value = v.split("=")
        settings[f"_{key}{value}"] = {key: type(getattr(LinearlyImplicit(), key))(value)}
    rows = []
    for name, cfg, start in scenes:
        scene = build_scene_from(to_config(cfg))
        models = {p: Model(scene, p) for p in ("float64", "float32")}
        if start is None:
            t_start, state = 1e-3, Model(scene).initial_state()
            state = run_steps(LinearlyImplicit(), models["float64"], state, 0.0, 1e-5, 100)
        else:
            data = np.load(start)
            t_start, state = float(data["t"]), State(data["X"], data["D"], np.zeros((0, 3)))
        cases = [("euler", lambda: euler, 1e-7, "float64")]
        cases += [
            (k, lambda kw=kw: LinearlyImplicit(**kw), 5e-6, "float32") for k, kw in settings.items()
        ]
        times: dict = {key: [] for key, *_ in cases}
        for _ in range(repeats):
            for key, make, dt, p in cases:
                t0 = time.perf_counter()
                run_steps(make(), models[p], state, t_start, dt, steps)
                times[key].append((time.perf_counter() - t0) / steps / dt)
        e = statistics.median(times["euler"])
        row = {"scene": name, "nodes": scene.n_nodes, "euler_1e-7_wall_s_per_sim_s": e}
        for key in settings:
            i = statistics.median(times[key])
            row[f"implicit_5e-6_float32{key}_wall_s_per_sim_s"] = i
            row[f"speedup{key}"] = e / i
        rows.append(row)
    return rows


def step_map_eigenvalues(model, X: np.ndarray, D: np.ndarray, step, k: int = 4) -> np.ndarray:
    """The ``k`` largest eigenvalues (by modulus) of the linearization of ``step`` (State ->
    State) at (X, D): central differences of 1e-6 (um, rad) handed to ARPACK, motor nodes
    held.  |eigenvalue| > 1: the step amplifies a perturbation there."""
    import scipy.sparse.linalg as sla

    n = X.shape[0]
    free = np.ones(n, dtype=bool)
    free[model.motor_increments(0.0, 0.0)[0]] = False

    def shifted(v, a):
        v = v.reshape(n, 6)
        turned = np.empty_like(D)
        rotate_frames(D, a * v[:, 3:], 1.0, turned)
        return State(X + a * v[:, :3], turned, np.zeros((0, 3)))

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


def implicit_step_map(model, X: np.ndarray, D: np.ndarray, t: float, dt: float, **kw):
    """One implicit step of dt from time t with the factorization made at (X, D) and held, as
    between refreshes (``kw``: LinearlyImplicit's settings)."""
    from flagsim.dynamics.implicit import LinearlyImplicit, _moved

    kw.setdefault("first_merge", kw.get("merge", 16))  # clusters as asked, not grown
    stepper = LinearlyImplicit(**kw)
    stepper._prepare(model)
    start = State(X, D, np.zeros((0, 3)))
    model.rates(start, t)
    stepper._factor(model, start, dt)

    def step(y):
        V, W, U = model.rates(y, t)
        rhs = dt * np.hstack([V, W])
        nodes, motor = model.motor_increments(t, t + dt)
        rhs[nodes] = motor
        dq = stepper._apply_inverse(model, y, rhs)
        return _moved(model, y, dq, dt, U, t + dt)

    return step


def _run_state(run: str, state_path: str | None, precision: str | None, overrides: list[str] = ()):
    """(config, model, X, D, t) of a job directory (its .hydra/config.yaml, with dotlist
    ``overrides`` such as ``solver.refresh=100``) at its checkpoint or at ``state_path``
    (an .npz with X, D, t); the sums in ``precision`` (None: the run's).  ``run`` may also
    be a stored state itself (tests/data/NAME.npz: X, D, t and the command-line
    ``overrides`` of the run it came from, to which ``overrides`` are added), so that a
    measurement on it needs no job directory."""
    from omegaconf import OmegaConf

    from flagsim.config.build import build_scene_from, to_config
    from flagsim.dynamics.rhs import Model
    from flagsim.run import checkpoint_path

    if run.endswith(".npz"):
        from flagsim.config import compose

        with np.load(run) as z:
            run_dt = compose(z["overrides"].tolist()).solver.dt
            stored = compose([*z["overrides"].tolist(), *overrides])
        cfg = OmegaConf.to_container(stored, resolve=True)
        state_path = state_path or run
    else:
        stored = OmegaConf.load(f"{run}/.hydra/config.yaml")
        run_dt = stored.solver.dt
        cfg = OmegaConf.to_container(
            OmegaConf.merge(stored, OmegaConf.from_dotlist(list(overrides))), resolve=True
        )
    cfg.pop("hydra", None)
    config = to_config(cfg)
    model = Model(build_scene_from(config), precision or config.solver.precision)
    data = np.load(state_path or checkpoint_path(f"{run}/result.h5"))
    # a checkpoint counts the run's own steps: an overridden solver.dt must not rescale them
    t = float(data["t"]) if "t" in data.files else int(data["step"]) * float(run_dt)
    return config, model, data["X"], data["D"], t


def _loaded_state(run: str, state_path: str | None):
    """(model, X, t, disk centre, disk normal) at a run's state, the model holding that
    state's loads (model.g, model.m, model.g_contact) as a frame's flux sees them."""
    import h5py

    from flagsim.dynamics.rhs import State

    _, model, X, D, t = _run_state(run, state_path, None)
    model.energy(State(X, D, np.zeros((0, 3))), t)
    with h5py.File(f"{run}/result.h5", "r") as f:
        centre, normal = np.asarray(f.attrs["flux_disk_center_um"]), f.attrs["flux_disk_normal"]
    return model, X, t, centre, np.asarray(normal)


def bench_flux_disks(
    run: str, state_path: str | None, radii: list[float], heights: list[float]
) -> list[dict]:
    """The flux (um^3/s) through disks of several radii (um) at several heights (um along
    the normal from the run's own disk), all normal to it and centred on its axis, at a
    run's checkpoint or at a state: where a disk is put decides what "the flux" of several
    flagella is (docs/results.md)."""
    from flagsim.hydro import Disk, disk_flux

    model, X, t, centre, normal = _loaded_state(run, state_path)
    sources, mu = model.sources(X), model.scene.fluid.viscosity
    rows = []
    for h in heights:
        row = {"t_s": t, "height_um": h}
        for r in radii:
            disk = Disk(tuple(centre + h * normal), tuple(normal), r)
            row[f"radius_{r:g}_um"] = sum(disk_flux(disk, *src, mu) for src in sources)
        rows.append(row)
    return rows


def bench_flux_parts(run: str, state_path: str | None, radii: list[float]) -> list[dict]:
    """The flux through the run's disk and concentric ones of ``radii`` split by the part of
    each flagellum whose loads drive it (:meth:`~flagsim.dynamics.rhs.Model.load_parts`),
    with each part's net force along the disk's normal (pN; 1 g um s^-2 = 1000 pN): what a
    point motor's tether reaction adds (docs/results.md); with a cell body, its part
    ("body") is the motors' reaction, which the motor nodes then no longer carry."""
    from flagsim.hydro import Disk, disk_flux

    model, X, t, centre, normal = _loaded_state(run, state_path)
    sc = model.scene
    sources = model.sources(X)
    parts = {name: [(X, g, m, sc.eps)] for name, (g, m) in model.load_parts().items()}
    parts |= {"body": sources[1:]} if len(sources) > 1 else {}
    rows = []
    for name, srcs in (parts | {"all": sources}).items():
        force = sum(g.sum(0) for _, g, _, _ in srcs) @ normal
        row = {"t_s": t, "part": name, "force_along_normal_pN": float(force * 1e3)}
        for r in radii:
            disk = Disk(tuple(centre), tuple(normal), r)
            row[f"radius_{r:g}_um"] = sum(disk_flux(disk, *s, sc.fluid.viscosity) for s in srcs)
        rows.append(row)
    return rows


# Above this eps/ds the dense resistance solve stops converging in ds: a 2.94 um rod at
# eps 0.35 um gives the same flux to 0.3 % at eps/ds 2.3-4.4, 4 % off at 5.
MAX_EPS_OVER_DS = 4.5


def bench_rotation_resistance(
    run: str, state_path: str | None, spacings: list[float]
) -> list[dict]:
    """A run's shape at its checkpoint or a state, frozen and turned rigidly at 100 Hz about
    its disk's normal through the filaments' centroid, its filaments resampled at each of
    ``spacings`` (um; the hooks' nodes kept): the thrust (pN along the normal), torque
    (pN nm) and flux (um^3/s, the run's disk) of the loads that motion needs, for all the
    flagella and for the first alone.  Equal rows say the discrete hydrodynamics of this
    geometry is converged in the spacing, so a gap between runs at two spacings is in their
    dynamics (docs/accuracy.md, "A bundle's flux and the step")."""
    from flagsim.analysis.flow import resampled, rigid_rotation_loads
    from flagsim.config.build import flux_disk
    from flagsim.hydro import disk_flux

    config, model, X, _, t = _run_state(run, state_path, "float64", [])
    sc = model.scene
    disk = flux_disk(config, sc)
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
                    "t_s": t,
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
    return rows


def bench_lateral_flow(
    run: str, state_path: str | None, radius: float, heights: list[float]
) -> tuple[dict, list[dict]]:
    """The flow a run's first flagellum drives beside it at its checkpoint or a state
    (:func:`flagsim.analysis.flow.lateral_flow`), with the rod's axial force on the fluid
    (pN, the reaction left out) and the motor torque (pN nm): how a motor model acts on a
    neighbour's hook."""
    from flagsim.analysis.flow import lateral_flow, motor_torque, rod_axial_force

    model, X, t, _, _ = _loaded_state(run, state_path)
    rows = lateral_flow(model, X, radius, heights)
    summary = {
        "t_s": t,
        "rod_axial_force_pN": rod_axial_force(model),
        "motor_torque_pN_nm": motor_torque(model),
    }
    return summary, rows


def bench_step_map(run: str, state_path: str | None, dt: float, blocks: list[int]) -> list[dict]:
    """The largest eigenvalues of the step map of a run's scene at a state
    (:func:`step_map_eigenvalues`): forward Euler at 1e-7 s and the implicit stepper at
    ``dt`` per block size, at a run's state (:func:`_run_state`).  Float64 sums (float32
    would be noise in the differences)."""
    from flagsim.dynamics.steppers import euler

    _, model, X, D, t = _run_state(run, state_path, "float64")
    model.loads(X, D, t)
    pairs = model.contact_pairs
    cases = [("euler", 1e-7, lambda y: euler(model, y, t, 1e-7))]
    cases += [
        (f"implicit, block {b}", dt, implicit_step_map(model, X, D, t, dt, block=b)) for b in blocks
    ]
    rows = []
    for name, h, step in cases:
        ev = step_map_eigenvalues(model, X, D, step)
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
    return rows


def bench_step_convergence(
    run: str,
    state_path: str | None,
    span: float,
    dts: list[float],
    every: float,
    overrides: list[str] = (),
    euler: bool = False,
    stepper_settings: dict | None = None,
    variants: list[dict] = ({},),
) -> list[dict]:
    """The run's stepper (its solver config with ``overrides``, step control on) from a
    run's state (:func:`_run_state`) for ``span`` s at each step of ``dts``, and with
    ``euler`` the paper's scheme too (forward Euler at 1e-7 s, float64 sums): every
    flagellum's tip against the finest run's (the last row's) at each output time
    (``every`` s), and what each cost.  ``stepper_settings``: the implicit stepper's own
    limits that no config key sets (:class:`~flagsim.dynamics.implicit.LinearlyImplicit`'s
    ``wobble``, ``first_merge``, ``hold`` ...), to measure what each buys; each of
    ``variants`` (more such settings on top) is run at each step, in the order given."""
    from flagsim.dynamics.rhs import State

    cases = [(None, dt, None, v) for dt in sorted(dts, reverse=True) for v in variants]
    cases += [("euler", 1e-7, "float64", {})] if euler else []
    tips, rows = [], []
    for integrator, dt, precision, variant in cases:
        config, model, X, D, t0 = _run_state(run, state_path, precision, overrides)
        integrator = integrator or config.solver.integrator
        stepper = _stepper(config, model, integrator, dt)
        if integrator == "implicit":
            _set_limits(stepper, {**(stepper_settings or {}), **variant})
        state, per = State(X.copy(), D.copy(), np.zeros((0, 3))), round(every / dt)
        ends = model.scene.offsets[1:] - 1
        tips.append([])
        start = time.perf_counter()
        for i in range(round(span / dt)):
            state = stepper(model, state, t0 + i * dt, dt)
            if (i + 1) % per == 0:
                tips[-1].append(state.X[ends].copy())
        rows.append(
            {
                "t0_s": t0,
                "integrator": integrator,
                "dt_s": dt,
                **(
                    {"variant": " ".join(f"{k}={v}" for k, v in variant.items())}
                    if any(variants)
                    else {}
                ),
                "substeps": getattr(stepper, "accepted", round(span / dt)),
                "rejected": getattr(stepper, "rejected", 0),
                "factorizations": getattr(stepper, "factorizations", 0),
                "step_control": remedy_counts(stepper.remedies).removeprefix("; step control: ")
                if hasattr(stepper, "remedies")
                else "",
                "wall_s": round(time.perf_counter() - start, 1),
            }
        )
    finest = np.array(tips[-1])
    for row, tip in zip(rows, tips, strict=True):
        gap = np.linalg.norm(np.array(tip) - finest, axis=-1)
        row["tip_vs_finest_um"] = " ".join(f"{g:.3g}" for g in gap.max(axis=-1))
    return rows


def bench_refresh(
    run: str,
    state_path: str | None,
    span: float,
    refreshes: list[int],
    euler_dt: float,
    skip: int = 10,
) -> list[dict]:
    """The flux (um^3/s, the run's disk) after every step of the run's implicit stepper,
    its memory recalled, for ``span`` s from the run's checkpoint (or ``state_path``) at
    each factorization age limit of ``refreshes`` (steps between refreshes), against forward
    Euler at ``euler_dt`` s (float64 sums) at the same times: its mean, its mean gap to
    Euler's over all steps, one step after and on the step before a scheduled refresh, its
    largest gap, and the largest distance of a node from Euler's at the end (um); the
    first ``skip`` steps, where a stored state (a checkpoint falls just before a refresh)
    snaps back to the slow manifold, left out of the flux columns.  In a bundle the
    factorization's age showed as a sawtooth until the contacts were taken apart from the
    co-rotated rod operator (docs/accuracy.md, "The implicit operator between refreshes")."""
    from omegaconf import OmegaConf

    from flagsim.config.build import flux_disk
    from flagsim.hydro import disk_flux

    memory = _stepper_memory(run, state_path)

    def trajectory(integrator, dt, precision, refresh, stride):
        config, model, X, D, t0 = _run_state(run, state_path, precision)
        t0 = round(t0 / config.solver.dt) * config.solver.dt  # the run's own steps
        disk, mu = flux_disk(config, model.scene), model.scene.fluid.viscosity
        stepper = _stepper(config, model, integrator, dt, refresh, memory)
        done = getattr(stepper, "factorizations", 0)
        state, fluxes, start = State(X.copy(), D.copy(), np.zeros((0, 3))), [], time.perf_counter()
        for i in range(round(span / dt)):
            state = stepper(model, state, t0 + i * dt, dt)
            if (i + 1) % stride == 0:
                model.energy(state, t0 + (i + 1) * dt)  # leaves the state's loads in the model
                fluxes.append(sum(disk_flux(disk, *src, mu) for src in model.sources(state.X)))
        wall = time.perf_counter() - start
        return np.array(fluxes), state.X, getattr(stepper, "factorizations", 0) - done, wall

    dt = OmegaConf.load(f"{run}/.hydra/config.yaml").solver.dt
    euler, X_euler, _, wall = trajectory("euler", euler_dt, "float64", 1, round(dt / euler_dt))
    rows = []
    for refresh in refreshes:
        f, X, factored, wall_i = trajectory("implicit", dt, None, refresh, 1)
        steps = np.arange(1, f.size + 1)  # the state after step k
        kept = steps > skip
        gap = (f - euler)[kept]
        after = steps[kept] % refresh == 1 % refresh
        before = steps[kept] % refresh == 0
        rows.append(
            {
                "stepper": f"implicit {dt:g} s, refresh {refresh}",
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
    return [euler_row | {"wall_s": round(wall, 1)}, *rows]


def _stepper(config, model, integrator: str, dt: float, refresh=None, memory=None):
    """A stepper of the run's solver settings (``refresh`` steps between refreshes: the
    run's when None), its memory recalled from ``memory`` (:func:`_stepper_memory`)."""
    from flagsim.dynamics.integrators import make_stepper

    sol = config.solver
    stepper = make_stepper(
        integrator, model.scene.eps, sol.tolerance, dt, sol.block, refresh or sol.refresh, sol.merge
    )
    if memory and hasattr(stepper, "recall"):
        stepper.recall(memory)
    return stepper


def _stepper_memory(run: str, state_path: str | None) -> dict:
    """What a run's stepper kept in its checkpoint (or the state file): step, holds, rates."""
    from flagsim.run import checkpoint_path

    ckpt = np.load(state_path or checkpoint_path(f"{run}/result.h5"))
    return {k[len("stepper_") :]: ckpt[k] for k in ckpt.files if k.startswith("stepper_")}


def bench_bundle_motion(
    run: str,
    state_path: str | None,
    span: float,
    every: float,
    skip: float,
    overrides: list[str] = (),
    every_sample: bool = False,
) -> list[dict]:
    """How a run's flagella move, every ``every`` s over ``span`` s of its own stepper from
    its checkpoint or a state (the first ``skip`` s, where a stored state settles, left
    out): the flux (um^3/s, its disk), the rigid motion closest to the velocities of the
    filaments' nodes (s > a quarter of each filament; :func:`rigid_motion`) as a turn
    about the disk's normal (Hz) and the tilt of its axis (deg), the root-mean-square node
    speed and the part of it no rigid motion explains (um/s), the filaments' elastic thrust
    along the normal (pN) and the contact pairs: medians and 10-90 % ranges over the span.
    ``overrides``: config changes (e.g. ``solver.dt=2.5e-6``, to see what the step decides);
    ``every_sample``: a row per sample instead, to pair runs at other steps sample by sample."""
    from flagsim.analysis.metrics import rigid_motion
    from flagsim.config.build import flux_disk
    from flagsim.hydro import disk_flux

    config, model, X, D, t0 = _run_state(run, state_path, None, overrides)
    sc, dt = model.scene, config.solver.dt
    stepper = _stepper(
        config, model, config.solver.integrator, dt, None, _stepper_memory(run, state_path)
    )
    disk = flux_disk(config, sc)
    normal = np.asarray(disk.normal, float)
    filament = np.concatenate(
        [sc.view(sc.s, f) > 0.25 * sc.view(sc.s, f)[-1] for f in range(sc.n_flagella)]
    )
    state, per, samples = State(X.copy(), D.copy(), np.zeros((0, 3))), round(every / dt), []
    for i in range(round(span / dt)):
        state = stepper(model, state, t0 + i * dt, dt)
        t = t0 + (i + 1) * dt
        if (i + 1) % per or t - t0 < skip - 1e-12:
            continue
        V, _, _ = model.rates(state, t)
        _, omega, rest = rigid_motion(state.X[filament], V[filament])
        elastic = (model.g - model.g_contact)[filament].sum(0)
        samples.append(
            {
                "t_s": f"{t:.6f}",
                "flux_um3_s": sum(
                    disk_flux(disk, *src, sc.fluid.viscosity) for src in model.sources(state.X)
                ),
                "turn_Hz": omega @ normal / (2 * np.pi),
                "turn_axis_tilt_deg": np.degrees(
                    np.arccos(abs(omega @ normal) / np.linalg.norm(omega))
                ),
                "node_speed_um_s": np.sqrt((V[filament] ** 2).sum(1).mean()),
                "not_rigid_um_s": np.sqrt((rest**2).sum(1).mean()),
                "thrust_pN": elastic @ normal * 1e3,
                "contact_pairs": float(model.contact_pairs),
            }
        )
    if not samples:
        raise ValueError(
            f"no sample: --span {span} s is not past --skip {skip} s by --every {every} s"
        )
    if every_sample:
        return samples
    rows, kept = [], [k for k in samples[0] if k != "t_s"]
    for name, q in (("median", 50), ("10 %", 10), ("90 %", 90)):
        row = {"t_s": f"{t0:g}-{t0 + span:g}", "samples": len(samples), "": name}
        rows.append(row | {k: float(np.percentile([r[k] for r in samples], q)) for k in kept})
    return rows


def _set_limits(stepper, settings: dict) -> None:
    """Set the implicit stepper's own limits by name (values as strings or numbers)."""
    for key, value in settings.items():
        if key.startswith("_") or not isinstance(getattr(stepper, key, None), int | float):
            raise ValueError(f"the implicit stepper has no setting {key!r}")
        setattr(stepper, key, type(getattr(stepper, key))(float(value)))
    stepper.cluster_blocks = min(stepper.first_merge, stepper.merge)  # as it starts


def run_steps(stepper, model, state, t0: float, dt: float, steps: int):
    """``state`` after ``steps`` steps of ``dt`` from time t0."""
    for i in range(steps):
        state = stepper(model, state, t0 + i * dt, dt)
    return state


def bench_split(ds: float = 0.03, repeats: int = 5) -> list[dict]:
    """Microseconds per step in each part, for 1 and 4 flagella (paper parameters).

    Output (one frame per 1e-4 s of simulated time) is amortized over its cadence; the
    contact search is what a step of an overlapping scene pays (the ring starts apart, so
    its steps here skip it).
    """
    base = {"discretization": {"ds": ds}, "solver": {"integrator": "euler", "dt": 1e-7}}
    return [
        _split_row("1 flagellum", base, repeats),
        _split_row("4 flagella, ring", {**base, "scene": {"layout": "ring"}}, repeats),
    ]


def bench_integrators(t_end: float = 2e-4) -> list[dict]:
    """Position error at t_end of a relaxing, motor-driven 3 um rod (ds = 0.1 um) against the
    number of right-hand sides, for Euler and Heun; reference: Heun at dt = 2.5e-8 s."""
    from flagsim.dynamics.rhs import Model
    from flagsim.dynamics.steppers import STEPPERS
    from flagsim.model.flagellum import Flagellum
    from flagsim.model.polymorph import TABLE_I
    from flagsim.model.scene import build_scene

    form = TABLE_I["normal"]
    scene = build_scene([Flagellum(filament_length=2.94)], ds=0.1, eps=0.35)
    n = scene.n_nodes
    X0 = np.zeros((n, 3))
    X0[:, 2] = scene.s
    omega0 = np.zeros_like(scene.omega0)
    omega0[:] = (0.0, form.kappa0, form.tau0)
    scene = dataclasses.replace(scene, X0=X0, D0=np.tile(np.eye(3), (n, 1, 1)), omega0=omega0)
    model = Model(scene)

    def run(name, dt):
        state = model.initial_state()
        for i in range(round(t_end / dt)):
            state = STEPPERS[name](model, state, i * dt, dt)
        return state.X

    reference = run("heun", 2.5e-8)
    rows = []
    for name, rhs_per_step in (("euler", 1), ("heun", 2)):
        for dt in (4e-6, 2e-6, 1e-6, 5e-7):
            error = float(np.abs(run(name, dt) - reference).max())
            rows.append(
                {
                    "integrator": name,
                    "dt_s": dt,
                    "rhs_evaluations": round(t_end / dt) * rhs_per_step,
                    "max_position_error_um": error,
                }
            )
    return rows


def _holds(cfg: dict, integrator: str, dt: float, steps: int, block: int = 8) -> bool:
    """Does ``integrator`` at ``dt`` keep a spinning-up flagellum bounded for ``steps``?

    The implicit stepper must also never reject a step (it would halve it and so hide the
    edge)."""
    from flagsim.config.build import build_scene_from, to_config
    from flagsim.dynamics.implicit import LinearlyImplicit
    from flagsim.dynamics.rhs import Model
    from flagsim.dynamics.steppers import STEPPERS, BlowupError

    model = Model(build_scene_from(to_config(cfg)))
    stepper = LinearlyImplicit(block=block) if integrator == "implicit" else STEPPERS[integrator]
    state = model.initial_state()
    try:
        for i in range(steps):
            state = stepper(model, state, i * dt, dt)
            if getattr(stepper, "rejected", 0) or (i % 50 == 0 and not _bounded(state, model)):
                return False
    except BlowupError:
        return False
    return _bounded(state, model)


def _edge(cfg: dict, integrator: str, lo: float, hi: float, steps: int, block: int = 8) -> float:
    """Largest stable step within [lo, hi] by 7 bisections in log (resolution 3 % at 7x)."""
    for _ in range(7):
        mid = (lo * hi) ** 0.5
        lo, hi = (mid, hi) if _holds(cfg, integrator, mid, steps, block) else (lo, mid)
    return lo


def bench_implicit_stability(steps: int = 1000) -> list[dict]:
    """Largest stable step of the implicit stepper at the paper's physics (ds = 0.03 um,
    eps = 0.105 um) per block size, for a 3 and a 9 um flagellum spinning up, against
    Euler's enforced limit and flagsim's enforced implicit limit; and at the quick preset."""
    from flagsim.config.build import build_scene_from, to_config
    from flagsim.dynamics.stability import euler_limit, step_limit

    rows = []
    cases = [(0.03, 0.105, L, b) for L in (2.94, 9.0) for b in (4, 8, 16)]
    cases += [(0.06, 0.105, 9.0, 8)]
    for ds, eps, length, block in cases:
        cfg = {
            "discretization": {"ds": ds, "eps": eps},
            "flagellum": {"filament": {"length": length}},
        }
        scene = build_scene_from(to_config(cfg))
        euler = euler_limit(scene)[0]
        enforced = step_limit(scene, "implicit", block)[0]
        edge = _edge(cfg, "implicit", euler, 3000 * euler, steps, block)
        rows.append(
            {
                "ds_um": ds,
                "eps_um": eps,
                "length_um": length,
                "block": block,
                "edge_s": edge,
                "edge_over_euler_limit": edge / euler,
                "enforced_s": enforced,
                "enforced_over_edge": enforced / edge,
            }
        )
    return rows


def _bounded(state, model) -> bool:
    """Finite, with shear/stretch strains below 0.1.  A stable spin-up stays near 0.01; just
    past the edge the unstable mode saturates at strains of ~0.4 rather than diverging, so
    a looser bound (or the guard's 1) would call that garbage stable."""
    return bool(np.isfinite(state.X).all() and np.abs(model.sigma).max() < STRAIN_BOUND)


STRAIN_BOUND = 0.1


def _adaptive_substep(cfg: dict, first: float, steps: int, tolerance: float = 1e-4) -> float:
    """Median substep (s) the adaptive stepper settles at over ~``steps`` substeps."""
    from flagsim.config.build import build_scene_from, to_config
    from flagsim.dynamics.rhs import Model
    from flagsim.dynamics.steppers import Adaptive

    model = Model(build_scene_from(to_config(cfg)))
    adaptive = Adaptive(tolerance, first, model.scene.eps)
    state, substeps = model.initial_state(), []
    for i in range(steps):
        state = adaptive(model, state, i * 4 * first, 4 * first)
        substeps.append(adaptive.h)
        if adaptive.accepted >= steps:
            break
    return float(np.median(substeps[len(substeps) // 2 :]))


# (label, ds um, eps um, filament moduli scaled by): the (ds, eps) plane, then the moduli
STABILITY_POINTS = (
    ("paper moduli", 0.1, 0.35, {}),
    ("paper moduli", 0.1, 0.175, {}),
    ("paper moduli", 0.1, 0.7, {}),
    ("paper moduli", 0.06, 0.21, {}),
    ("paper moduli", 0.05, 0.35, {}),
    ("paper moduli", 0.03, 0.105, {}),
    ("shear, stretch x 1/4", 0.1, 0.35, {"shear": 0.25, "stretch": 0.25}),
    ("shear, stretch x 4", 0.1, 0.35, {"shear": 4.0, "stretch": 4.0}),
    ("bend, twist x 10", 0.1, 0.35, {"bend": 10.0, "twist": 10.0}),
    ("bend, twist x 100", 0.1, 0.35, {"bend": 100.0, "twist": 100.0}),
    ("bend, twist x 1/10", 0.03, 0.105, {"bend": 0.1, "twist": 0.1}),
)


def bench_stability(
    points=STABILITY_POINTS, integrators=("euler", "heun"), steps: int = 2000
) -> list[dict]:
    """Bisect (7 halvings of a log bracket) the largest stable step per point and integrator,
    beside the estimate flagsim enforces and the substep the adaptive stepper settles at."""
    from flagsim.config.build import build_scene_from, to_config
    from flagsim.config.schema import FilamentConfig
    from flagsim.dynamics.stability import euler_limit

    rows = []
    for label, ds, eps, scale in points:
        moduli = {k: getattr(FilamentConfig, k) * v for k, v in scale.items()}
        cfg = {
            "discretization": {"ds": ds, "eps": eps},
            "flagellum": {"filament": {"length": 2.94, **moduli}},
        }
        estimate, mode = euler_limit(build_scene_from(to_config(cfg)))
        row = {"moduli": label, "ds_um": ds, "eps_um": eps, "estimate_s": estimate, "mode": mode}
        for name in integrators:
            # first probe 1.18 x the estimate
            lo = row[f"{name}_dt_max_s"] = _edge(cfg, name, estimate / 5, estimate * 7, steps)
            row[f"estimate_over_{name}"] = estimate / lo
        row["adaptive_substep_s"] = _adaptive_substep(cfg, estimate, steps)
        rows.append(row)
    return rows


def plot_stability(rows: list[dict], path: str) -> None:
    """Measured largest stable step against the estimate, one marker per integrator."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.8, 4.2))
    est = np.array([r["estimate_s"] for r in rows])
    for key, marker, label in (
        ("euler_dt_max_s", "o", "Euler, largest stable dt"),
        ("heun_dt_max_s", "s", "Heun, largest stable dt"),
        ("adaptive_substep_s", "x", "adaptive (tol 1e-4 um), settled substep"),
    ):
        if key in rows[0]:
            ax.loglog(est, [r[key] for r in rows], marker, mfc="none", label=label)
    span = np.array([est.min() / 2, est.max() * 2])
    ax.loglog(span, span, "k-", lw=0.8, label="enforced limit (refused above)")
    ax.set_xlabel("enforced limit 0.85 min(27 mu eps^2/b, 4.3 mu eps^4/a) (s)")
    ax.set_ylabel("measured (s)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def _table(rows: list[dict]) -> str:
    cols = list(dict.fromkeys(k for r in rows for k in r))
    head = "| " + " | ".join(cols) + " |\n|" + "---|" * len(cols) + "\n"
    body = "".join(
        "| "
        + " | ".join(
            f"{r[c]:.3g}" if isinstance(r.get(c), float) else str(r.get(c, "")) for c in cols
        )
        + " |\n"
        for r in rows
    )
    return head + body


def cpu_model() -> str:
    """The CPU's model name (machines change: quote it with every number)."""
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(
        prog="flagsim-bench",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(dest="what", required=True)
    k = sub.add_parser("kernel", help="regularized Stokes kernel throughput")
    k.add_argument("--numpy", action="store_true", help="also time the plain-numpy sums")
    k.add_argument("--sizes", type=int, nargs="+", default=[303, 1212, 4000])
    k.add_argument("--repeats", type=int, default=7)
    k.add_argument(
        "--backend",
        choices=["cpu", "cuda"],
        default="cpu",
        help="cuda: also the GPU's pairs/s (numba-cuda; a GPU, or NUMBA_ENABLE_CUDASIM=1)",
    )
    st = sub.add_parser("step", help="cost of one time step and of each modelled feature")
    st.add_argument("--ds", type=float, default=0.03, help="point spacing, um")
    st.add_argument("--repeats", type=int, default=7)
    sb = sub.add_parser("stability", help="stability map: largest stable step vs the estimate")
    sb.add_argument("--steps", type=int, default=2000)
    sb.add_argument("--plot", help="also draw the map into this PNG")
    sb.add_argument("--implicit", action="store_true", help="the implicit stepper's edges instead")
    su = sub.add_parser(
        "speedup", help="wall time per simulated second: implicit against the paper's Euler"
    )
    su.add_argument("--repeats", type=int, default=3)
    su.add_argument(
        "--variants", nargs="*", default=[], help="implicit settings to time too, e.g. merge=4"
    )
    sp = sub.add_parser("split", help="one step split into kernel / rod / contact / output")
    sp.add_argument("--ds", type=float, default=0.03)
    sm = sub.add_parser(
        "step-map", help="largest eigenvalues of the step map at a run's checkpoint or a state"
    )
    sm.add_argument("run", help="a job directory (its .hydra/config.yaml gives the scene)")
    sm.add_argument("--state", help="an .npz with X, D, t (default: the run's checkpoint)")
    sm.add_argument("--dt", type=float, default=5e-6, help="the implicit stepper's step, s")
    sm.add_argument("--blocks", type=int, nargs="+", default=[8, 16])
    sc = sub.add_parser(
        "step-convergence", help="a run's stepper at several steps from a state: tip gaps"
    )
    sc.add_argument(
        "run",
        help="a job directory (its .hydra/config.yaml gives the scene), or a stored state "
        "with its overrides (tests/data/NAME.npz)",
    )
    sc.add_argument("--state", help="an .npz with X, D, t (default: the run's checkpoint)")
    sc.add_argument("--span", type=float, default=0.02, help="simulated time, s")
    sc.add_argument("--dts", type=float, nargs="+", default=[5e-6, 2.5e-6, 1.25e-6])
    sc.add_argument("--every", type=float, default=5e-3, help="output interval, s")
    sc.add_argument("--euler", action="store_true", help="also the paper's Euler, 1e-7 s")
    sc.add_argument(
        "--stepper",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="the implicit stepper's own limits, e.g. wobble=1e-3 first_merge=16",
    )
    sc.add_argument(
        "--variants",
        nargs="*",
        default=[],
        metavar="KEY=VALUE[,KEY=VALUE]",
        help="run each step with each of these limits on top of --stepper, e.g. hold=100 hold=1000",
    )
    sc.add_argument("overrides", nargs="*", help="config changes, e.g. solver.refresh=100")
    rf = sub.add_parser(
        "refresh", help="a run's flux between the implicit stepper's refreshes, against Euler"
    )
    rf.add_argument("run", help="a job directory (its .hydra/config.yaml gives the scene)")
    rf.add_argument("--state", help="an .npz with X, D, t (default: the run's checkpoint)")
    rf.add_argument("--span", type=float, default=1e-3, help="simulated time, s")
    rf.add_argument("--refreshes", type=int, nargs="+", default=[50, 10, 1])
    rf.add_argument(
        "--euler-dt", type=float, default=2.5e-8, help="forward Euler's step, s (converged)"
    )
    fd = sub.add_parser(
        "flux-disks", help="flux through disks of several radii and heights at a run's state"
    )
    fd.add_argument("run", help="a job directory (its .hydra/config.yaml gives the scene)")
    fd.add_argument("--state", help="an .npz with X, D, t (default: the run's checkpoint)")
    fd.add_argument("--radii", type=float, nargs="+", default=[0.5, 1.0, 2.0, 3.0, 5.0])
    fd.add_argument(
        "--heights",
        type=float,
        nargs="+",
        default=[-4.0, -2.0, 0.0, 2.0],
        help="um along the normal from the run's disk (0: its own)",
    )
    fd.add_argument(
        "--by-part",
        action="store_true",
        help="the run's disk only, the flux split by motor / hook / filament / contact loads",
    )
    lf = sub.add_parser(
        "lateral-flow", help="the flow beside a run's first flagellum, reaction and the rest"
    )
    lf.add_argument("run", help="a job directory (its .hydra/config.yaml gives the scene)")
    lf.add_argument("--state", help="an .npz with X, D, t (default: the run's checkpoint)")
    lf.add_argument("--radius", type=float, default=1.2, help="um from the motor axis")
    lf.add_argument("--heights", type=float, nargs="+", default=[0.06, 0.5, 1.0, 2.0, 4.0, 8.0])
    rr = sub.add_parser(
        "rotation-resistance",
        help="a run's shape turned rigidly: thrust, torque, flux at several filament spacings",
    )
    rr.add_argument("run", help="a job directory (its .hydra/config.yaml gives the scene)")
    rr.add_argument("--state", help="an .npz with X, D, t (default: the run's checkpoint)")
    rr.add_argument("--spacings", type=float, nargs="+", default=[0.045, 0.03], help="um")
    bm = sub.add_parser(
        "bundle-motion", help="how a run's flagella move: turn, non-rigid part, thrust, flux"
    )
    bm.add_argument("run", help="a job directory (its .hydra/config.yaml gives the scene)")
    bm.add_argument("--state", help="an .npz with X, D, t (default: the run's checkpoint)")
    bm.add_argument("--span", type=float, default=0.01, help="simulated time, s")
    bm.add_argument("--every", type=float, default=2.5e-4, help="sample interval, s")
    bm.add_argument("--skip", type=float, default=1e-3, help="first span left out, s")
    bm.add_argument("--samples", action="store_true", help="a row per sample")
    bm.add_argument("overrides", nargs="*", help="config changes, e.g. solver.dt=2.5e-6")
    sub.add_parser("integrators", help="error against cost of Euler and Heun")
    sub.add_parser("peak", help="scalar FMA throughput (to infer the clock and FLOP peak)")
    args = p.parse_args(argv)

    print(
        f"# {cpu_model()}, {os.cpu_count()} cpus, "
        f"numba {numba.__version__} ({numba.get_num_threads()} threads), numpy {np.__version__}"
    )
    if args.what == "kernel":
        print(_table(bench_kernel(tuple(args.sizes), args.repeats, args.numpy, args.backend)))
    elif args.what == "step":
        print(_table(bench_step(args.ds, args.repeats)))
    elif args.what == "stability" and args.implicit:
        print(_table(bench_implicit_stability(steps=min(args.steps, 1000))))
    elif args.what == "speedup":
        print(_table(bench_speedup(args.repeats, variants=tuple(args.variants))))
    elif args.what == "stability":
        rows = bench_stability(steps=args.steps)
        print(_table(rows))
        if args.plot:
            plot_stability(rows, args.plot)
    elif args.what == "step-map":
        print(_table(bench_step_map(args.run, args.state, args.dt, args.blocks)))
    elif args.what == "step-convergence":
        if args.every > args.span:
            p.error(f"--every {args.every} s is longer than --span {args.span} s: no tip to match")
        settings = dict(kv.split("=", 1) for kv in args.stepper)
        variants = [dict(kv.split("=", 1) for kv in v.split(",")) for v in args.variants] or [{}]
        try:
            rows = bench_step_convergence(
                args.run, args.state, args.span, args.dts, args.every, args.overrides,
                args.euler, settings, variants,
            )  # fmt: skip
        except ValueError as e:
            p.error(str(e))
        print(_table(rows))
    elif args.what == "refresh":
        print(_table(bench_refresh(args.run, args.state, args.span, args.refreshes, args.euler_dt)))
    elif args.what == "flux-disks" and args.by_part:
        print(_table(bench_flux_parts(args.run, args.state, args.radii)))
    elif args.what == "flux-disks":
        print(_table(bench_flux_disks(args.run, args.state, args.radii, args.heights)))
    elif args.what == "lateral-flow":
        summary, rows = bench_lateral_flow(args.run, args.state, args.radius, args.heights)
        print("# " + ", ".join(f"{k} {v:.4g}" for k, v in summary.items()))
        print(_table(rows))
    elif args.what == "rotation-resistance":
        try:
            print(_table(bench_rotation_resistance(args.run, args.state, args.spacings)))
        except ValueError as e:
            p.error(str(e))
    elif args.what == "bundle-motion":
        try:
            rows = bench_bundle_motion(
                args.run, args.state, args.span, args.every, args.skip, args.overrides, args.samples
            )
        except ValueError as e:
            p.error(str(e))
        print(_table(rows))
    elif args.what == "split":
        print(_table(bench_split(args.ds)))
    elif args.what == "integrators":
        print(_table(bench_integrators()))
    elif args.what == "peak":
        print(_table(bench_peak()))


if __name__ == "__main__":
    main()
