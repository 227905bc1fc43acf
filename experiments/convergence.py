"""What each knob costs and buys: point spacing, blob size, time step, integrator, precision.

    python experiments/convergence.py                    # every study (~25 min on 2 cores)
    python experiments/convergence.py --studies bundle --bundle-ds 0.03 0.045 0.06 0.09

runs the studies below, measures each run's wall time, compares each output with the
finest run of its study and writes the Pareto table (docs/convergence.md) and plot
(docs/convergence.png).  A run of some ``--studies`` keeps the other studies' rows from the
previous docs/convergence.csv; each row records the command that made it.

* ``ds, eps tied``: one normal flagellum at 100 Hz (L = 9 um), ds = 0.03 ... 0.09 um with
  eps = 3.5 ds as in the paper, dt at 2/3 of the estimated stability limit;
* ``ds, eps fixed``: the same with eps held at the paper's 0.105 um (so eps/ds falls to 1.2);
* ``dt, integrator``: ds = 0.06 um, Euler and Heun at fractions of the limit, the adaptive
  stepper at three tolerances, float32 sums; reference Heun at 1/8 of the limit;
* ``bundle``: four flagella on the Fig. 8 ring, ds tied as in the first study (the finest
  bundle run, ds = 0.03 um, takes ~55 min here and is left out by default).

Outputs of the single flagellum: mean flux over the last motor period of a 20 ms run, and
the tip orbit (mean radius and height of the tip over that period); of the bundle: the mean
tip-to-tip distance over 40 ms (``--bundle-t``; error: its largest deviation) and the time
it first falls to half its start.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from datetime import date
from pathlib import Path

import numpy as np
import pandas as pd

import flagsim
from flagsim.analysis.metrics import closest_approach, first_time, tip_distances
from flagsim.config.build import build_scene_from, to_config
from flagsim.config.schema import ContactConfig
from flagsim.dynamics.stability import euler_limit
from flagsim.dynamics.steppers import BlowupError

SINGLE_T, SINGLE_EVERY, PERIOD = 0.02, 2.5e-4, 0.01  # s; PERIOD = one turn at 100 Hz
BUNDLE_T, BUNDLE_EVERY = 0.04, 5e-4
CONTACT_T = 0.1  # s: the pair first touches at ~0.07 s
PAPER_EPS = 0.105  # um
CONTACT_UM = ContactConfig.distance  # D_m


def safe_dt(cfg: dict) -> float:
    """2/3 of the estimated Euler limit, two significant digits, rounded down (s)."""
    limit = 2 / 3 * euler_limit(build_scene_from(to_config(cfg)))[0]
    digits = 10 ** math.floor(math.log10(limit) - 1)
    return math.floor(limit / digits) * digits


def _resolution(ds: float, eps: float | None = None, **solver) -> dict:
    cfg = {"discretization": {"ds": ds, "eps": eps}}
    solver.setdefault("dt", safe_dt(cfg))
    return {**cfg, "solver": solver}


def single_cases() -> list[tuple[str, str, dict]]:
    cases = [("ds, eps tied", f"ds {ds}", _resolution(ds)) for ds in (0.03, 0.045, 0.06, 0.09)]
    cases += [
        ("ds, eps fixed", f"ds {ds}, eps {PAPER_EPS}", _resolution(ds, PAPER_EPS))
        for ds in (0.03, 0.045, 0.06, 0.09)
    ]
    limit = euler_limit(build_scene_from(to_config({"discretization": {"ds": 0.06}})))[0]
    h = float(f"{0.95 * limit:.2g}")  # just below the limit
    study = "dt, integrator"
    cases.append(
        (study, f"heun dt {h / 8:.3g} (reference)", _resolution(0.06, dt=h / 8, integrator="heun"))
    )
    for k in (1, 2, 4):
        cases.append((study, f"euler dt {h / k:.3g}", _resolution(0.06, dt=h / k)))
    for k in (1, 2):
        cases.append(
            (study, f"heun dt {h / k:.3g}", _resolution(0.06, dt=h / k, integrator="heun"))
        )
    for tol in (1e-3, 1e-4, 1e-5):
        cases.append(
            (
                study,
                f"adaptive tol {tol:g} um",
                _resolution(0.06, dt=4 * limit, integrator="adaptive", tolerance=tol),
            )
        )
    cases.append(
        (study, f"euler dt {h:.3g}, float32", _resolution(0.06, dt=h, precision="float32"))
    )
    return cases


def contact_cases() -> list[tuple[str, str, dict]]:
    """Two parallel flagella (Fig. 10, hook a/10) at ds = 0.06 um until they touch."""
    pair = {"scene": {"layout": "parallel"}, "flagellum": {"hook": {"bend_ratio": 0.1}}}
    limit = euler_limit(build_scene_from(to_config({"discretization": {"ds": 0.06}})))[0]
    h = safe_dt({"discretization": {"ds": 0.06}})
    study = "contact"
    return [
        (study, f"euler dt {h / 4:.3g} (reference)", {**pair, **_resolution(0.06, dt=h / 4)}),
        (study, f"euler dt {h:.3g}", {**pair, **_resolution(0.06, dt=h)}),
        (study, f"euler dt {h / 2:.3g}", {**pair, **_resolution(0.06, dt=h / 2)}),
        (
            study,
            "adaptive tol 0.0001 um",
            {**pair, **_resolution(0.06, dt=4 * limit, integrator="adaptive", tolerance=1e-4)},
        ),
    ]


def bundle_cases(spacings) -> list[tuple[str, str, dict]]:
    ring = {"scene": {"layout": "ring", "n": 4}}
    return [("bundle", f"ds {ds}", {**ring, **_resolution(ds)}) for ds in sorted(spacings)]


def run(cfg: dict, t_end: float, every: float):
    """(dataset, wall seconds, "" or why it stopped) of one in-memory run."""
    full = {**cfg, "t_end": t_end, "output": {"every": every, "progress": False}}
    t0 = time.perf_counter()
    try:
        ds, stopped = flagsim.simulate(full), ""
    except BlowupError as e:
        ds, stopped = None, str(e).split(":")[0].replace("simulation ", "")
    return ds, time.perf_counter() - t0, stopped


def single_outputs(ds) -> dict:
    t = ds.time.values
    last = t >= t[-1] - PERIOD - 1e-12
    tip = ds.tip.values[last, 0]
    return {
        "flux_um3_s": float(ds.flux.values[last].mean()),
        "tip_radius_um": float(np.hypot(tip[:, 0], tip[:, 1]).mean()),
        "tip_height_um": float(tip[:, 2].mean()),
    }


def bundle_outputs(ds) -> dict:
    t = ds.time.values
    d = tip_distances(ds).mean(axis=1)
    return {
        "curve": (t, d),
        "t_half_s": first_time(t, d <= 0.5 * d[0]),
        "final_tip_distance_um": float(d[-1]),
        "first_contact_s": first_time(t, closest_approach(ds) <= 1.01 * CONTACT_UM),
    }


def errors(out: dict, ref: dict) -> dict:
    """Each output's error against the reference's (relative for flux, um otherwise)."""
    if "curve" in out:
        return {
            # frames fall on whole steps, so the runs' time grids differ slightly
            "curve_error_um": float(
                np.abs(np.interp(ref["curve"][0], *out["curve"]) - ref["curve"][1]).max()
            ),
            "t_half_error_s": abs(out["t_half_s"] - ref["t_half_s"]),
        }
    return {
        "flux_rel_error": abs(out["flux_um3_s"] - ref["flux_um3_s"]) / abs(ref["flux_um3_s"]),
        "tip_orbit_error_um": max(
            abs(out["tip_radius_um"] - ref["tip_radius_um"]),
            abs(out["tip_height_um"] - ref["tip_height_um"]),
        ),
    }


def pareto(rows: list[dict], key: str) -> None:
    """Mark the rows no other row of their study beats in both wall time and ``key``."""
    for r in rows:
        if key not in r:
            continue
        r["pareto"] = not any(
            o is not r
            and o["study"] == r["study"]
            and o["wall_s"] <= r["wall_s"]
            and o[key] <= r[key]
            and (o["wall_s"] < r["wall_s"] or o[key] < r[key])
            for o in rows
            if key in o and key in r
        )


def study(cases, t_end: float, every: float, outputs) -> list[dict]:
    """Run ``cases``; the first of each study is its reference (the finest).  A case that
    repeats an earlier one's configuration reuses its run."""
    rows, refs, done = [], {}, {}
    for name, label, cfg in cases:
        if repr(cfg) not in done:
            done[repr(cfg)] = run(cfg, t_end, every)
        ds, wall, stopped = done[repr(cfg)]
        row = {"study": name, "case": label, "wall_s": wall, "stopped": stopped}
        if ds is not None:
            out = outputs(ds)
            refs.setdefault(name, out)
            row.update(
                eps_um=float(ds.attrs["eps_um"]),
                dt_s=float(ds.attrs["dt_s"]),  # adaptive: its longest substep
                # steps taken (adaptive: substeps, rejected ones included)
                steps=int(ds.attrs.get("substeps_accepted", ds.attrs["steps_done"]))
                + int(ds.attrs.get("substeps_rejected", 0)),
                wall_h_per_simulated_s=wall / t_end / 3600,
                **{k: v for k, v in out.items() if k != "curve"},
                **errors(out, refs[name]),
            )
        rows.append(row)
        print(f"{name:16s} {label:32s} {wall:8.1f} s {stopped}", flush=True)
    return rows


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "**yes**" if v else ""
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def table(rows: list[dict], cols: list[str]) -> str:
    head = "| " + " | ".join(cols) + " |\n|" + "---|" * len(cols) + "\n"
    return head + "".join(
        "| " + " | ".join(_fmt(r.get(c, "")) for c in cols) + " |\n" for r in rows
    )


def plot(single: list[dict], bundle: list[dict], path: Path) -> None:
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [(single, "flux_rel_error", "flux, relative error")]
    panels += [(single, "tip_orbit_error_um", "tip orbit error (um)")]
    if bundle:
        panels += [(bundle, "curve_error_um", "bundle: tip-distance curve error (um)")]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.8))
    for ax, (rows, key, title) in zip(np.atleast_1d(axes), panels, strict=True):
        for name in dict.fromkeys(r["study"] for r in rows):
            pts = [r for r in rows if r["study"] == name and r.get(key, 0) > 0]
            if not pts:
                continue
            style = "o-" if name.startswith(("ds", "bundle")) else "o"  # a sequence, or cases
            ax.loglog(
                [r["wall_s"] for r in pts], [r[key] for r in pts], style, mfc="none", label=name
            )
            for r in pts:
                ax.annotate(r["case"], (r["wall_s"], r[key]), fontsize=5, alpha=0.7)
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("wall time on this machine (s)")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def write_markdown(single, bundle, path: Path, bundle_t: float = BUNDLE_T) -> None:
    cols_single = [
        "study", "case", "eps_um", "dt_s", "steps", "wall_s", "wall_h_per_simulated_s",
        "flux_um3_s", "flux_rel_error", "tip_radius_um", "tip_height_um",
        "tip_orbit_error_um", "pareto", "stopped",
    ]  # fmt: skip
    cols_bundle = [
        "study", "case", "eps_um", "dt_s", "steps", "wall_s", "wall_h_per_simulated_s",
        "t_half_s", "first_contact_s", "final_tip_distance_um", "curve_error_um",
        "t_half_error_s", "pareto", "stopped",
    ]  # fmt: skip
    commands = dict.fromkeys(r["command"] for r in single + bundle)
    text = [
        "# Convergence and cost (generated)\n",
        f"Regenerate with {' then '.join(f'`{c}`' for c in commands)} ({platform.machine()}, "
        f"{os.cpu_count()} cpus, flagsim {flagsim.__version__}; each row's command and date "
        "are in convergence.csv). Errors are against the "
        "first (finest) row of each study; **pareto** marks the runs no other run of the "
        "study beats in both wall time and flux error (bundle: curve error). "
        "Interpretation: docs/accuracy.md.\n",
    ]
    if single:
        text += [
            "\n## One flagellum, 20 ms at 100 Hz (outputs over the last turn)\n\n",
            table(single, cols_single),
        ]
    if bundle:
        text += [
            f"\n## Several flagella: four on the Fig. 8 ring for {bundle_t * 1e3:g} ms (bundle); "
            "two parallel ones (Fig. 10, hook a/10) for 0.1 s, through their first contact "
            "(contact)\n\n",
            table(bundle, cols_bundle),
        ]
    path.write_text("".join(text))


def _group(study: str) -> str:
    """The --studies name that makes rows of ``study``."""
    return study if study in ("bundle", "contact") else "single"


def read_rows(path: Path) -> list[dict]:
    """The rows of a convergence.csv, without the columns a row lacks (NaN)."""
    table = pd.read_csv(path, keep_default_na=False, na_values=[""])
    if "command" not in table:  # written before rows recorded their command and date
        table["command"], table["date"] = "python experiments/convergence.py", "2026-12-13"
    return [{k: v for k, v in r.items() if v == v} for r in table.to_dict("records")]


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument(
        "--studies",
        nargs="+",
        default=["single", "bundle", "contact"],
        choices=["single", "bundle", "contact"],
    )
    p.add_argument("--bundle-ds", type=float, nargs="+", default=[0.045, 0.06, 0.09])
    p.add_argument(
        "--bundle-t",
        type=float,
        default=BUNDLE_T,
        help="simulated time of the bundle runs (s); the paper's bundles form within 0.65 s",
    )
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "docs")
    p.add_argument(
        "--replot", action="store_true", help="only redraw the plot from OUT/convergence.csv"
    )
    args = p.parse_args(argv)
    table_csv = args.out / "convergence.csv"
    if args.replot:
        rows = read_rows(table_csv)
        several = [r for r in rows if r["study"] in ("bundle", "contact")]
        plot([r for r in rows if r not in several], several, args.out / "convergence.png")
        return
    for precision in ("float64", "float32"):  # compile (or load the cache) before timing
        run(
            {"discretization": {"ds": 0.1}, "solver": {"dt": 1e-6, "precision": precision}},
            1e-5,
            1e-5,
        )
    single = (
        study(single_cases(), SINGLE_T, SINGLE_EVERY, single_outputs)
        if "single" in args.studies
        else []
    )
    bundle = (
        study(bundle_cases(args.bundle_ds), args.bundle_t, BUNDLE_EVERY, bundle_outputs)
        if "bundle" in args.studies
        else []
    )
    if "contact" in args.studies:
        bundle += study(contact_cases(), CONTACT_T, BUNDLE_EVERY, bundle_outputs)
    pareto(single, "flux_rel_error")
    pareto(bundle, "curve_error_um")
    command = "python experiments/convergence.py " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    for r in single + bundle:
        r.update(command=command.strip(), date=str(date.today()))
    if table_csv.exists():  # the studies not rerun keep their rows
        kept = [r for r in read_rows(table_csv) if _group(r["study"]) not in args.studies]
        single += [r for r in kept if _group(r["study"]) == "single"]
        bundle = [r for r in kept if _group(r["study"]) != "single"] + bundle
        bundle.sort(key=lambda r: _group(r["study"]) == "contact")
    args.out.mkdir(parents=True, exist_ok=True)
    write_markdown(single, bundle, args.out / "convergence.md", args.bundle_t)
    pd.DataFrame(single + bundle).to_csv(table_csv, index=False)
    plot(single, bundle, args.out / "convergence.png")
    print(f"wrote {args.out / 'convergence.md'} and {args.out / 'convergence.png'}")


if __name__ == "__main__":
    main()
