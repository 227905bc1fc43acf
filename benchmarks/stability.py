"""The stability map: the largest stable step per integrator, bisected, over (ds, eps) and
the moduli, beside the estimate flagsim enforces (estimate over measured) and the substep
the adaptive stepper settles at; ``--implicit``: the implicit stepper's edges per block
size instead, against Euler's limit; ``--plot PNG`` draws the map."""

from __future__ import annotations

import numpy as np

from flagsim.config.build import build_scene_from, to_config
from flagsim.config.schema import FilamentConfig
from flagsim.dynamics.implicit import implicit_stepper
from flagsim.dynamics.rhs import Model
from flagsim.dynamics.stability import euler_limit, step_limit
from flagsim.dynamics.steppers import STEPPERS, Adaptive, BlowupError

# Finite, with shear/stretch strains below this.  A stable spin-up stays near 0.01; just
# past the edge the unstable mode saturates at strains of ~0.4 rather than diverging, so a
# looser bound (or the guard's 1) would call that garbage stable.
STRAIN_BOUND = 0.1

# (label, ds um, eps um, filament moduli scaled by): the (ds, eps) plane, then the moduli
POINTS = (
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


def add_arguments(p) -> None:
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--plot", help="also draw the map into this PNG")
    p.add_argument("--implicit", action="store_true", help="the implicit stepper's edges instead")


def run(steps: int = 2000, plot: str | None = None, implicit: bool = False):
    if implicit:
        return implicit_edges(min(steps, 1000))
    rows = stability_map(steps=steps)
    if plot:
        plot_map(rows, plot)
    return rows


def _bounded(state, model) -> bool:
    return bool(np.isfinite(state.X).all() and np.abs(model.sigma).max() < STRAIN_BOUND)


def _holds(cfg: dict, integrator: str, dt: float, steps: int, block: int = 8) -> bool:
    """Does ``integrator`` at ``dt`` keep a spinning-up flagellum bounded for ``steps``?
    The implicit stepper must also never reject a step (it would halve it and so hide the
    edge)."""
    model = Model(build_scene_from(to_config(cfg)))
    stepper = implicit_stepper(block=block) if integrator == "implicit" else STEPPERS[integrator]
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


def implicit_edges(steps: int = 1000) -> list[dict]:
    """Largest stable step of the implicit stepper at the paper's physics (ds = 0.03 um,
    eps = 0.105 um) per block size, for a 3 and a 9 um flagellum spinning up, against
    Euler's enforced limit and flagsim's enforced implicit limit; and at the quick preset."""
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


def _adaptive_substep(cfg: dict, first: float, steps: int, tolerance: float = 1e-4) -> float:
    """Median substep (s) the adaptive stepper settles at over ~``steps`` substeps."""
    model = Model(build_scene_from(to_config(cfg)))
    adaptive = Adaptive(tolerance, first, model.scene.eps)
    state, substeps = model.initial_state(), []
    for i in range(steps):
        state = adaptive(model, state, i * 4 * first, 4 * first)
        substeps.append(adaptive.h)
        if adaptive.accepted >= steps:
            break
    return float(np.median(substeps[len(substeps) // 2 :]))


def stability_map(points=POINTS, integrators=("euler", "heun"), steps: int = 2000) -> list[dict]:
    """Bisect (7 halvings of a log bracket) the largest stable step per point and integrator,
    beside the estimate flagsim enforces and the substep the adaptive stepper settles at."""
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


def plot_map(rows: list[dict], path: str) -> None:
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
