"""The tables of docs/results.md and README.md, every number computed from the archived runs
in experiments/runs/ (``python experiments/archive.py list``).

    python experiments/tables.py            # rewrite the tables between their markers
    python experiments/tables.py --check    # exit 1 where a doc differs from the archives

A table sits between ``<!-- tables.py NAME -->`` and ``<!-- /tables.py -->``; everything
between is replaced.  tests/test_docs.py runs the check.  The definitions are those of
flagsim.analysis.metrics, named in each table.
"""

from __future__ import annotations

import argparse
import functools
import re
import shlex
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from omegaconf import OmegaConf

from flagsim.analysis import swimming
from flagsim.analysis.metrics import (
    BUNDLE_UM,
    MEET_UM,
    all_pairs_near,
    approach_rate,
    at_time,
    closest_approach,
    contact_lengths,
    excursions,
    first_after,
    first_time,
    held_from,
    tip_distances,
    tips_near,
    tips_to,
    window,
)

ROOT = Path(__file__).resolve().parents[1]
RUNS = ROOT / "experiments" / "runs"
DOCS = [ROOT / "docs" / name for name in ("results.md", "swimming.md", "performance.md")] + [
    ROOT / "README.md"
]
PRESETS = ("paper", "medium", "quick")
NONE = "no archived run"
REVERSAL_S, CCW_AGAIN_S = 0.7, 0.9  # Figs. 12-13: the cycle's first and last transitions
ONE_FLAGELLUM = "fig9_paper_n1"  # the denominator of Fig. 9's ratios, at either preset
ECOLI = "ecoli_quick_tumble"  # the peritrichous cell
RETRIED = ["ecoli_quick_retried"]  # runs that went back and on at a shorter step

# figure -> preset -> archived runs (directories or sweep tables) that hold it
ARCHIVES = {
    "fig4": {},
    "fig5": {},
    "fig7": {},
    "fig8": {"paper": ["fig8_paper"], "medium": ["fig8_medium"]},
    "fig9": {
        "paper": ["fig9_paper_n1", "fig9_paper_n3", "fig8_paper"],
        "medium": ["fig9_medium_n2", "fig9_medium_n3", "fig8_medium"],
    },
    "fig10": {"medium": ["fig10_medium.csv"]},
    "fig11": {"paper": ["fig11_paper.csv"], "medium": ["fig11_medium.csv"]},
    "fig12": {"paper": ["fig12_paper"], "medium": ["fig12_medium"]},
    "fig13": {
        "paper": ["fig12_paper_at_0.695", "fig13_paper"],
        "medium": ["fig12_medium_at_0.695", "fig13_medium"],
    },
    # the cell, and one flagellum tethered in space (its reaction on the tether)
    "swimmer": {
        "paper": ["tethered_paper"],
        "medium": ["swimmer_medium"],
        "quick": ["swimmer_quick", "tethered_quick"],
    },
    "ecoli": {"quick": [ECOLI]},
}


@functools.cache
def run(name: str) -> xr.Dataset:
    """The archived result ``name`` (experiments/runs/NAME/result.h5), in memory."""
    with xr.open_dataset(RUNS / name / "result.h5", engine="h5netcdf") as ds:
        return ds.load()


@functools.cache
def sweep(name: str) -> pd.DataFrame:
    """The archived sweep table ``name`` (experiments/runs/NAME.csv, flagsim-collect's)."""
    return pd.read_csv(RUNS / f"{name}.csv")


def command(name: str) -> str:
    """The command that made an archived run (its Hydra overrides) or sweep table."""
    if name.endswith(".csv"):
        table = sweep(name.removesuffix(".csv"))
        keys = list(table.columns[1 : list(table.columns).index("t_end_s")])
        fixed = [k for k in keys if table[k].nunique() == 1 and k != "resume"]
        args = [f"{k}={_value(table[k].iloc[0])}" for k in fixed]
        return (
            f"flagsim -m {' '.join(args)}; flagsim-collect MULTIRUN_DIR -o experiments/runs/{name}"
        )
    lines = (RUNS / name / ".hydra" / "overrides.yaml").read_text().splitlines()
    args = [x.removeprefix("- ") for x in lines if x.startswith("- ")]
    args = [a for a in args if not a.startswith(("resume=", "hydra.run.dir="))]
    args.append(f"hydra.run.dir=results/{name}")
    return "flagsim " + " ".join(shlex.quote(_restored(a)) for a in args)


def _restored(arg: str) -> str:
    """``arg`` with a branch's source where ``archive.py restore`` puts its archive."""
    key, _, value = arg.partition("=")
    return f"{key}=results/{Path(value).name}" if key == "branch_from" else arg


def _value(v) -> str:
    return str(v).lower() if isinstance(v, bool | np.bool_) else str(v)


def runs_table(figure: str) -> str:
    """Which archive holds each preset's run of ``figure``, and the command that made it."""
    rows = ["| preset | archive | command |", "|---|---|---|"]
    for preset in PRESETS:
        names = ARCHIVES[figure].get(preset, [])
        if not names:
            rows.append(f"| `{preset}` | {NONE} | – |")
        for name in names:
            rows.append(f"| `{preset}` | `{name}` | `{command(name)}` |")
    return "\n".join(rows)


# -- formatting ----------------------------------------------------------------------------


def _t(x: float) -> str:
    """A time (s) to the output interval; NaN: the event never happened in the run."""
    return "never" if not np.isfinite(x) else f"{x:.3f}"


def _d(x: float, digits: int = 2) -> str:
    return "–" if not np.isfinite(x) else f"{x:.{digits}f}"


def _ds(values, digits: int = 2) -> str:
    return ", ".join(_d(float(v), digits) for v in values)


def _span(values, digits: int = 2) -> str:
    return f"{_d(float(np.min(values)), digits)}–{_d(float(np.max(values)), digits)}"


def _frames(n: int) -> str:
    return f"{n} frame{'s' if n != 1 else ''}"


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def _by_preset(figure: str, cell, quick: str = NONE) -> list[str]:
    """One cell per preset: ``cell(names)`` where runs are archived, else 'no archived run'."""
    out = []
    for preset in PRESETS:
        names = ARCHIVES[figure].get(preset)
        out.append(cell(names) if names else (quick if preset == "quick" else NONE))
    return out


def _quantity_table(
    figure: str,
    rows,
    quantities: list[tuple[str, str]],
    paper: list[str] | None = None,
    header: tuple[str, str] = ("quantity", "definition"),
) -> str:
    """A row per (quantity, definition), the paper's statement beside it where given, then
    a column per preset: ``rows(names)`` is a preset's cells, one per quantity."""
    cells = [c if isinstance(c, list) else [c] * len(quantities) for c in _by_preset(figure, rows)]
    said = [[x] for x in paper] if paper is not None else [[]] * len(quantities)
    body = [
        [q, d, *s, *(c[i] for c in cells)]
        for i, ((q, d), s) in enumerate(zip(quantities, said, strict=True))
    ]
    presets = [f"`{p}`" for p in PRESETS]
    return _table([*header, *(["the paper"] if paper is not None else []), *presets], body)


# -- Fig. 8 --------------------------------------------------------------------------------


def fig8() -> str:
    def rows(name: str) -> list[str]:
        ds = run(name)
        t = ds.time.values
        tips = tip_distances(ds)
        complete = all_pairs_near(ds)
        done = first_time(t, complete)
        after = t >= done - 1e-9
        return [
            _t(first_time(t, closest_approach(ds) <= MEET_UM)),
            _t(done),
            f"{complete[after].sum()} of {after.sum()}",
            _d(tips[window(t, 0.8, 1.0)].mean(), 3),
            _d(at_time(t, tips, 1.0).max(), 3),
            _d(closest_approach(ds).min(), 4),
            str(int(np.isnan(ds.X.values).sum())),
        ]

    quantities = [
        ("first meeting (s)", f"first frame with points of two flagella within {MEET_UM} µm"),
        ("bundle complete (s)", f"first frame with every pair of tips within {BUNDLE_UM} µm"),
        ("frames complete, from then to 1 s", "every pair of tips within 0.5 µm"),
        ("mean tip distance, 0.8–1 s (µm)", "all pairs, mean over the frames (window)"),
        ("largest tip distance at 1 s (µm)", "all pairs, one frame (instant)"),
        ("closest approach, whole run (µm)", "points of different flagella (D_m = 0.08 µm)"),
        ("NaN in the positions", "whole run"),
    ]
    paper = [
        "",
        'a bundle forms "around t = 0.5 s"',
        "a superflagellum at 1 s (Fig. 9b)",
        "",
        "",
        "no interpenetration",
        "",
    ]
    return _quantity_table("fig8", lambda names: rows(names[0]), quantities, paper)


# -- Fig. 9 --------------------------------------------------------------------------------


def _flux_means(ds: xr.Dataset, start: float, end: float) -> tuple[float, float]:
    """(flux_mean, frames' instants) averaged over the frames from start to end (um^3/s);
    NaN where the run recorded no flux_mean."""
    t = ds.time.values
    w = window(t, start, end)
    mean = float(ds.flux_mean.values[w].mean()) if "flux_mean" in ds else float("nan")
    return mean, float(ds.flux.values[w].mean())


def fig9() -> str:
    one = _flux_means(run(ONE_FLAGELLUM), 0.8, 1.0)[0]
    rows = []
    for preset in PRESETS:
        names = {run(n).sizes["flagellum"]: n for n in ARCHIVES["fig9"].get(preset, [])}
        if not names:
            rows.append([f"`{preset}`", "1–4", NONE, *["–"] * 5])
            continue
        for n in range(1, 5):
            if n not in names:
                rows.append([f"`{preset}`", str(n), NONE, *["–"] * 5])
                continue
            ds = run(names[n])
            t = ds.time.values
            early = _flux_means(ds, 0.005, 0.15)
            late = _flux_means(ds, 0.8, 1.0)
            done = first_time(t, all_pairs_near(ds)) if n > 1 else float("nan")
            by = late[0] if np.isfinite(late[0]) else late[1]
            rows.append(
                [
                    f"`{preset}`",
                    str(n),
                    f"`{names[n]}`",
                    _t(done) if n > 1 else "–",
                    f"{_d(early[0])} / {_d(early[1])}",
                    f"{_d(late[0])} / {_d(late[1])}",
                    _d(by / one),
                    _d(by / n / one, 3),
                ]
            )
    header = [
        "preset",
        "n",
        "archive",
        "bundle complete (s)",
        "flux apart, 0.005–0.15 s: `flux_mean` / frames (µm³/s)",
        "flux bundled, 0.8–1 s: `flux_mean` / frames (µm³/s)",
        "bundled ÷ one flagellum, total",
        "bundled ÷ one flagellum, per flagellum",
    ]
    note = (
        f"\n\nOne flagellum: `{ONE_FLAGELLUM}`, {_d(one)} µm³/s by `flux_mean` over 0.8–1 s, the "
        "denominator of both ratio columns at either preset (no one-flagellum run is "
        "archived at `medium`). The ratios use `flux_mean` where the run recorded it, else "
        "the frames. *Total*: the flux of the whole bundle through the one disk over one "
        "flagellum's; *per flagellum*: that total divided by n."
    )
    return _table(header, rows) + note


# -- Fig. 10 -------------------------------------------------------------------------------


def _stop(reason) -> str:
    """Why a sweep job ended: its stop_reason ('bundled'), or 'to its end' (none: NaN)."""
    return reason if isinstance(reason, str) else "to its end"


def _hook(length: float, ratio: float) -> str:
    return f"{1e3 * length:.0f} nm, a/{1 / ratio:.0f}"


def _ordered(values: list[float], rising: bool, ties: bool = False) -> bool:
    """Whether the finite ``values`` rise (or fall) from each to the next; with ``ties``,
    equal neighbours count as in order too."""
    v = [x for x in values if np.isfinite(x)]
    step = np.diff(v) if rising else -np.diff(v)
    return bool(np.all(step >= 0) if ties else np.all(step > 0))


def _order(values: list[float]) -> str:
    """How ``values`` (stiffest hook first) fall: 'yes' strictly, 'yes, with ties', 'no';
    '–' where fewer than two are finite."""
    if np.isfinite(values).sum() < 2:
        return "–"
    if _ordered(values, rising=False):
        return "yes"
    return "yes, with ties" if _ordered(values, rising=False, ties=True) else "no"


def fig10() -> str:
    table = sweep("fig10_medium").sort_values(
        ["flagellum.hook.length", "flagellum.hook.bend_ratio"], ascending=[True, False]
    )
    rows = [
        [
            _hook(r["flagellum.hook.length"], r["flagellum.hook.bend_ratio"]),
            _t(r.bundle_onset_s),
            _t(r.bundle_complete_s),
            _t(r.bundle_duration_s),
            _d(r.max_hook_angle_deg, 1),
            f"{r.t_end_s:.3f} ({_stop(r.stop_reason)})",
        ]
        for _, r in table.iterrows()
    ]
    first = _table(
        [
            "hook (`medium`)",
            "first meeting (s)",
            "bundle complete (s)",
            "duration (s)",
            "largest hook angle (deg)",
            "stopped at (s)",
        ],
        rows,
    )
    lengths = sorted(table["flagellum.hook.length"].unique())
    ratios = sorted(table["flagellum.hook.bend_ratio"].unique(), reverse=True)

    def count(by: str, of: list, column: str, rising: bool) -> str:
        held = [
            x
            for x in of
            if _ordered(
                list(
                    table[table[by] == x].sort_values(
                        "flagellum.hook.bend_ratio"
                        if by == "flagellum.hook.length"
                        else "flagellum.hook.length",
                        ascending=by != "flagellum.hook.length",
                    )[column]
                ),
                rising,
            )
        ]
        what = "hook lengths" if by == "flagellum.hook.length" else "moduli"
        return f"{len(held)} of {len(of)} {what}"

    corner = table[
        (table["flagellum.hook.length"] == lengths[-1])
        & (table["flagellum.hook.bend_ratio"] == ratios[-1])
    ].iloc[0]
    L, R = "flagellum.hook.length", "flagellum.hook.bend_ratio"
    checks = [
        ["a softer hook meets earlier", count(L, lengths, "bundle_onset_s", False)],
        ["a softer hook completes later", count(L, lengths, "bundle_complete_s", True)],
        ["a longer hook meets earlier", count(R, ratios, "bundle_onset_s", False)],
        ["a longer hook completes later", count(R, ratios, "bundle_complete_s", True)],
        [
            "the longest, softest hook buckles, no bundle",
            f"{_hook(corner[L], corner[R])}: hook to {corner.max_hook_angle_deg:.1f}°, "
            f"complete {_t(corner.bundle_complete_s)}, tips {corner.final_tip_distance_um:.2f} µm "
            f"apart at {corner.t_end_s:.3g} s",
        ],
    ]
    second = _table(["the paper's statement", "holds at `medium` in"], checks)
    return (
        first
        + "\n\n"
        + second
        + (
            "\n\n(An order is counted as holding in a row when it holds between every pair of "
            "neighbouring hooks of that row that bundle.)"
        )
    )


# -- Fig. 11 -------------------------------------------------------------------------------


def fig11() -> str:
    grids = {p: sweep(f"fig11_{p}") for p in ("paper", "medium")}
    key = ["scene.half_angle", "flagellum.hook.bend_ratio"]
    merged = grids["paper"].merge(grids["medium"], on=key, suffixes=("_p", "_m"))
    merged = merged.sort_values(["scene.half_angle", "flagellum.hook.bend_ratio"],
                                ascending=[True, False])  # fmt: skip

    def both(r, column, fmt) -> str:
        return f"{fmt(r[column + '_p'])} / {fmt(r[column + '_m'])}"

    rows = [
        [
            f"{2 * r['scene.half_angle']:.0f}",
            f"a/{1 / r['flagellum.hook.bend_ratio']:.0f}",
            both(r, "bundle_onset_s", _t),
            both(r, "bundle_complete_s", _t),
            both(r, "t_end_s", lambda x: f"{x:.3f}"),
            both(r, "final_tip_distance_um", _d),
            both(r, "steady_tip_distance_um", _d),
        ]
        for _, r in merged.iterrows()
    ]
    first = _table(
        [
            "2φ (deg)",
            "hook",
            "first meeting (s)",
            "bundle complete (s)",
            "end of run (s)",
            "tip distance at the end (µm, instant)",
            "mean tip distance, last 20 % of the run (µm, window)",
        ],
        rows,
    )
    checks = []
    for angle, rows_at in merged.groupby("scene.half_angle"):
        soft = rows_at.sort_values("flagellum.hook.bend_ratio", ascending=False)
        cells = []
        for s in ("_p", "_m"):
            bundled = soft[np.isfinite(soft["bundle_complete_s" + s])]
            hooks = ", ".join(f"a/{1 / x:.0f}" for x in bundled["flagellum.hook.bend_ratio"])
            meets = _order(list(soft["bundle_onset_s" + s]))
            completes = _order(list(soft["bundle_complete_s" + s]))
            cells.append(
                f"{hooks or 'none'}; meets earlier: {meets}; completes earlier: {completes}"
            )
        checks.append([f"{2 * angle:.0f}", *cells])
    second = _table(
        [
            "2φ (deg)",
            "`paper`: hooks that bundle; the softer the hook …",
            "`medium`: the same",
        ],
        checks,
    )
    gap = []
    for s, preset in (("_p", "paper"), ("_m", "medium")):
        rel = (merged["steady_tip_distance_um" + s] - merged["final_tip_distance_um" + s]).abs()
        rel = rel / merged["steady_tip_distance_um" + s]
        worst = merged.loc[rel.idxmax()]
        gap.append(
            f"`{preset}` {100 * rel.max():.0f} % (2φ = {2 * worst['scene.half_angle']:.0f}°, "
            f"a/{1 / worst['flagellum.hook.bend_ratio']:.0f})"
        )
    note = (
        "\n\nEach cell of the first table: `paper` / `medium`. The two tip distances, "
        "|window − instant| / window, differ by up to "
        + " and ".join(gap)
        + '. In the second table "the softer the hook, the earlier" is read over the hooks '
        "that meet (or complete), a/10 to a/80: *yes* where each is earlier than the stiffer "
        "one before it, *with ties* where some are at the same frame, *–* where fewer than "
        "two meet (complete)."
    )
    return first + "\n\n" + second + note


# -- Figs. 12-14 ---------------------------------------------------------------------------


def _zipping(ds: xr.Dataset, flagella, start: float, end: float) -> float:
    """How fast the arc of ``flagella`` in contact grew from start to end (um/s, a
    least-squares line through the frames; the mean over the flagella)."""
    t = ds.time.values
    w = window(t, start, end)
    arc = contact_lengths(ds, w)[:, flagella]
    return float(np.mean(-approach_rate(t[w], arc, start, end)))


def fig12() -> str:
    def rows(names: list[str]) -> list[str]:
        ds = run(names[0])
        t = ds.time.values
        _, to_c = tips_to(ds, -1)
        tip1 = to_c[:, 0]
        pairs = tip_distances(ds).max(axis=1)
        centre = tips_near(ds)
        after = t >= REVERSAL_S - 1e-9
        left = first_after(t, tip1 > 2 * BUNDLE_UM, REVERSAL_S)
        far = int(np.argmax(np.where(after, tip1, -1)))
        trip = excursions(t, tip1)
        back = trip[0][2] if trip else float("nan")
        stays = held_from(t, tip1 <= BUNDLE_UM)
        gone = t >= left - 1e-9
        return [
            _t(first_time(t, closest_approach(ds) <= MEET_UM)),
            _ds(at_time(t, to_c, REVERSAL_S)),
            _t(first_time(t, all_pairs_near(ds))),
            f"{pairs.min():.2f} at {t[pairs.argmin()]:.3f} s",
            f"{_t(first_time(t, centre))} ({_frames((centre & (t < left)).sum())})",
            _t(first_after(t, tip1 > BUNDLE_UM, REVERSAL_S)),
            _t(left),
            f"{tip1[far]:.2f} at {t[far]:.3f} s",
            _span(to_c[gone, 1:]),
            _t(back),
            _t(stays),
            f"{_d(at_time(t, tip1, 1.2))}; {_d(tip1[-1])} at {t[-1]:.3g} s",
        ]

    quantities = [
        ("first meeting (s)", f"points of two flagella within {MEET_UM} µm"),
        ("tips 1, 2, 3 to tip 4 at 0.7 s (µm)", "central tip, instant"),
        ("bundle complete (s)", "all pairs of tips within 0.5 µm, first frame"),
        ("closest the bundle came to complete (µm)", "largest of the six tip pairs, its smallest"),
        (
            "every tip within 0.5 µm of tip 4 (s)",
            "central tip, first frame (frames before tip 1 leaves)",
        ),
        ("tip 1 past 0.5 µm from tip 4 (s)", "central tip, first frame from 0.7 s"),
        ("tip 1 leaves: past 1 µm (s)", "central tip, first frame from 0.7 s"),
        ("tip 1 farthest (µm)", "central tip, from 0.7 s"),
        ("tips 2, 3 to tip 4 while 1 is away (µm)", "central tip, from tip 1 past 1 µm to the end"),
        ("tip 1 back within 0.5 µm (s)", "central tip, first frame after leaving"),
        ("tip 1 within 0.5 µm from then on (s)", "central tip, every frame to the end"),
        ("tip 1 to tip 4 at 1.2 s; at the end (µm)", "central tip, instants"),
    ]
    paper = [
        "",
        '"close to 0" until 0.7 s (Fig. 14)',
        "a superflagellum 0.5–0.7 s",
        "",
        "",
        "",
        '"only the transformed flagellum 1 departs"',
        "",
        "2 and 3 stay bundled",
        'rejoins "upon the motor reversal back to CCW" (0.9 s)',
        "",
        "",
    ]
    return _quantity_table("fig12", rows, quantities, paper)


def fig12_pace() -> str:
    """The measured pace of Fig. 12's bundling and of flagellum 1's return."""

    def rows(names: list[str]) -> list[str]:
        ds = run(names[0])
        t = ds.time.values
        _, to_c = tips_to(ds, -1)
        bundling = approach_rate(t, to_c, 0.1, 0.3)
        arc1 = contact_lengths(ds, window(t, CCW_AGAIN_S, t[-1]))[:, 0]
        hold = held_from(t[window(t, CCW_AGAIN_S, t[-1])], arc1 > 0)
        out = at_time(t, to_c[:, 0], CCW_AGAIN_S)
        needed = (out - BUNDLE_UM) / (1.0 - CCW_AGAIN_S)
        return [
            _ds(bundling),
            _d(_zipping(ds, slice(None), 0.3, 0.6), 1),
            _d(out),
            _t(hold),
            _d(float(approach_rate(t, to_c[:, 0], hold, t[-1]))),
            _d(_zipping(ds, [0], hold, t[-1]), 1),
            f"{needed:.1f} ({needed / bundling.mean():.1f}× the bundling pace)",
        ]

    quantities = [
        ("outer tips closing on tip 4 while the bundle forms (µm/s)", "tips 1, 2, 3; 0.1–0.3 s"),
        (
            "arcs zipping while the bundle forms (µm/s)",
            "arc within 0.2 µm of another, all four; 0.3–0.6 s",
        ),
        ("tip 1 to tip 4 when its motor turns CCW again (µm)", "0.9 s, instant"),
        (
            "flagellum 1 in contact again from (s)",
            "arc within 0.2 µm of another > 0 at every frame from then",
        ),
        ("tip 1 closing on tip 4 on its return (µm/s)", "from then to the end"),
        ("flagellum 1's arc zipping on its return (µm/s)", "from then to the end"),
        ("closing a return by 1.0 s would need (µm/s)", "(tip 1 at 0.9 s − 0.5 µm) / 0.1 s"),
    ]
    header = ("rate", "definition (least-squares lines)")
    return _quantity_table("fig12", rows, quantities, header=header)


def fig13() -> str:
    def rows(names: list[str]) -> list[str]:
        ds = run(names[-1])
        t = ds.time.values
        _, to_c = tips_to(ds, -1)
        pairs = tip_distances(ds).max(axis=1)
        complete = all_pairs_near(ds)
        again = first_after(t, complete, CCW_AGAIN_S)
        since = t >= again - 1e-9
        gaps = pairs[since & ~complete]
        centre = tips_near(ds)
        reversed_ = t >= REVERSAL_S - 1e-9
        trips = [excursions(t, to_c[:, k]) for k in (1, 2)]
        left = [tr[0][0] if tr else float("nan") for tr in trips]
        far = [tr[0][1] if tr else float("nan") for tr in trips]
        back = [tr[0][2] if tr else float("nan") for tr in trips]
        pair23 = np.linalg.norm(ds.tip.values[:, 1] - ds.tip.values[:, 2], axis=-1)
        return [
            _span(to_c[reversed_, 0]),
            _span(pair23[reversed_]),
            f"{_t(left[0])}, {_t(left[1])}",
            f"{_d(far[0])}, {_d(far[1])}",
            f"{_t(back[0])}, {_t(back[1])}",
            _t(first_after(t, centre, CCW_AGAIN_S)),
            _t(again),
            f"{(since & complete).sum()} of {since.sum()}",
            f"{(since & centre).sum()} of {since.sum()}",
            _span(gaps) if gaps.size else "–",
            _t(held_from(t, complete)),
            _d(pairs[-1]),
        ]

    quantities = [
        ("tip 1 to tip 4 from 0.7 s (µm)", "the reversing pair, every frame to the end"),
        ("tip 2 to tip 3 from 0.7 s (µm)", "the normal pair, every frame to the end"),
        ("tips 2, 3 leave tip 4: past 1 µm (s)", "central tip"),
        ("tips 2, 3 farthest from tip 4 (µm)", "central tip"),
        ("tips 2, 3 back within 0.5 µm of tip 4 (s)", "central tip"),
        ("every tip within 0.5 µm of tip 4 again (s)", "central tip, first frame from 0.9 s"),
        ("bundle complete again (s)", "all pairs within 0.5 µm, first frame from 0.9 s"),
        ("frames complete from then to 1.2 s", "all pairs within 0.5 µm"),
        ("the same by the central tip", "every tip within 0.5 µm of tip 4"),
        ("largest tip pair in the incomplete ones (µm)", "all pairs"),
        ("complete at every frame from (s)", "all pairs, to the end"),
        ("largest tip pair at 1.2 s (µm)", "all pairs, instant"),
    ]
    paper = [
        '1 and 4 "stay together"',
        "a second bundle",
        "the sets leave each other",
        "",
        "",
        '"eventually join each other" after CCW (0.9 s)',
        "",
        "",
        "",
        "",
        "",
        "",
    ]
    return _quantity_table("fig13", rows, quantities, paper)


def fig14() -> str:
    def rows(names: list[str]) -> list[str]:
        ds = run(names[0])
        t = ds.time.values
        _, to_c = tips_to(ds, -1)
        late = window(t, 0.6, REVERSAL_S)
        return [
            _ds(at_time(t, to_c, 0.5)),
            _ds(to_c[late].mean(axis=0)),
            _span(to_c[late]),
            _ds(at_time(t, to_c, REVERSAL_S)),
        ]

    quantities = [
        ("tips 1, 2, 3 to tip 4 at 0.5 s (µm)", "instant"),
        ("tips 1, 2, 3 to tip 4, 0.6–0.7 s (µm)", "mean over the frames (window)"),
        ("the same, smallest–largest (µm)", "every frame of the window"),
        ("tips 1, 2, 3 to tip 4 at 0.7 s (µm)", "instant"),
    ]
    paper = ["2.45 at t = 0, falling", '"close to 0"', "", ""]
    return _quantity_table("fig12", rows, quantities, paper)


# -- README: wall time ---------------------------------------------------------------------

LOG_LINE = re.compile(
    r"t = (?P<t>[0-9.e+-]+) s of [0-9.e+-]+ s: \d+ s wall for the last (?P<span>[0-9.e+-]+) s "
    r"\((?P<pace>[0-9.e+-]+) s per simulated s"
)


def log_batches(name: str) -> dict[float, tuple[float, float]]:
    """The archived run ``name``'s progress log: simulated time at the end of each batch ->
    (its span, s; its pace, s of wall per simulated s), the last logged for each time (a
    resumed run recomputes from its checkpoint)."""
    batches = {}
    for line in (RUNS / name / "flagsim.log").read_text().splitlines():
        m = LOG_LINE.search(line)
        if m:
            batches[round(float(m["t"]), 6)] = (float(m["span"]), float(m["pace"]))
    return batches


def wall_s(name: str, until: float, since: float = 0.0) -> float:
    """Seconds of wall the archived run ``name`` took from ``since`` to ``until`` (s of
    simulated time), by its log: each batch's pace times its span; NaN where the log does
    not cover the span."""
    batches = log_batches(name)
    inside = {t: b for t, b in batches.items() if since + 1e-9 < t <= until + 1e-9}
    covered = sum(span for span, _ in inside.values())
    if abs(covered - (until - since)) > 1e-6:
        return float("nan")
    return sum(span * pace for span, pace in inside.values())


def _minutes(seconds: float) -> str:
    return "not logged" if not np.isfinite(seconds) else f"{seconds / 60:.0f} min"


EXPERIMENTS = {  # experiment= -> what it reproduces (docs/results.md has each figure)
    "fig4a": "Fig. 4a: one flagellum's flux over blob size × filament length",
    "fig4b": "Fig. 4b: flux over helical pitch × radius",
    "fig5": "Figs. 5–6: the polymorphic cycle: torsion, flux, energies",
    "fig7": "Fig. 7: bending and twist energy over pitch × radius",
    "fig8": "Fig. 8: four flagella bundle; `-m` over `scene.n` = 1–4: Fig. 9's fluxes",
    "fig10": "Fig. 10: two flagella, bundling over hook length × stiffness (12 jobs)",
    "fig11": "Fig. 11: two flagella at an angle 2φ × hook stiffness (24 jobs)",
    "fig12": "Figs. 12, 14: a reversing flagellum leaves the bundle and rejoins it",
    "fig13": "Figs. 13, 14: two reversing flagella leave as a second bundle",
    "hook_buckling": "Fig. 10's corner: a hook buckling past Greenhill's torque (9 jobs)",
    "swimmer": "beyond the paper: one flagellum on a free 1 µm sphere swims",
    "ecoli": "beyond the paper: four flagella on a free spherocylinder; one reverses",
}


def readme_experiments() -> str:
    """Every experiment, what it reproduces, and the wall time of each archived run of it
    to the experiment's own end, by the run's log."""
    ring = {
        "paper": {1: "fig9_paper_n1", 3: "fig9_paper_n3", 4: "fig8_paper"},
        "medium": {2: "fig9_medium_n2", 3: "fig9_medium_n3", 4: "fig8_medium"},
    }
    cell = {
        ("fig8", p): ", ".join(f"n = {k}: {_minutes(wall_s(v, 1.0))}" for k, v in runs.items())
        for p, runs in ring.items()
    }
    cell |= {
        ("fig12", "paper"): _minutes(wall_s("fig12_paper", 1.2)),
        ("fig12", "medium"): _minutes(wall_s("fig12_medium", 1.2)),
        ("fig13", "paper"): _minutes(
            wall_s("fig12_paper_at_0.695", 0.695) + wall_s("fig13_paper", 1.2, 0.695)
        ),
        ("fig13", "medium"): _minutes(
            wall_s("fig12_medium_at_0.695", 0.695) + wall_s("fig13_medium", 1.2, 0.695)
        ),
    }
    for figure in ("fig10", "fig11"):
        for preset in ARCHIVES[figure]:
            cell[figure, preset] = "not logged"
    rows = [
        [f"`{e}`", about, *[cell.get((e, p), "–") for p in PRESETS]]
        for e, about in EXPERIMENTS.items()
    ]
    return _table(["`experiment=`", "reproduces", *[f"`{p}`" for p in PRESETS]], rows)


def pace() -> str:
    """Wall per simulated second of the archived ring runs, apart and bundled, by their logs."""
    rows = []
    for name in ("fig9_paper_n3", "fig8_paper", "fig9_medium_n2", "fig9_medium_n3", "fig8_medium"):
        batches = log_batches(name)
        t = np.array(sorted(batches))
        p = np.array([batches[x][1] for x in t])
        apart = float(np.median(p[(t > 0.005 + 1e-9) & (t <= 0.15 + 1e-9)]))
        late = float(np.median(p[(t > 0.8 + 1e-9) & (t <= 1.0 + 1e-9)]))
        n = run(name).sizes["flagellum"]
        rows.append([f"`{name}`", str(n), f"{apart:.3g}", f"{late:.3g}", f"{late / apart:.1f}"])
    return _table(
        [
            "archive",
            "flagella",
            "apart, 0.005–0.15 s (s per simulated s)",
            "bundled, 0.8–1 s (s per simulated s)",
            "bundled ÷ apart",
        ],
        rows,
    )


def swimmer() -> str:
    """The quick swimmer against helix theory, each tethered flagellum's torque against the
    helix's rotational resistance, and the medium swimmer's means
    (flagsim.analysis.swimming; second-half means)."""
    quick = run("swimmer_quick")
    radius = float(OmegaConf.create(str(quick.attrs["config"])).body.radius)
    parts = [swimming.table(quick)]
    parts += [swimming.tethered(run(n), radius) for n in ("tethered_quick", "tethered_paper")]
    medium = swimming.measured(run("swimmer_medium"))
    parts.append(
        f"`swimmer_medium` (ds = 0.045 um): the cell swims at {medium['speed']:.4g} um/s and "
        f"rolls at {medium['roll']:.4g} Hz against {medium['torque']:.4g} pN nm."
    )
    return "\n\n".join(parts)


ECOLI_APART = (0.04, 0.08)  # s: spun up, the flagella not yet together
ECOLI_RUN = 0.1  # s: the run window before the reversal
ECOLI_END = 0.05  # s: the window at the run's end, after the motor turns CCW again


def ecoli() -> str:
    """The peritrichous cell beside the measurements: its runs (flagella apart, bundled
    before the reversal, and at the end) and the tumble between the last two
    (flagsim.analysis.swimming)."""
    ds = run(ECOLI)
    cfg = OmegaConf.create(str(ds.attrs["config"]))
    t_end = float(ds.time.values[-1])
    reversal = float(cfg.polymorph.start)
    ccw = reversal + 2 * float(cfg.polymorph.interval)  # the motor turns CCW again
    windows = {
        "apart": ECOLI_APART,
        "bundled, before the reversal": (reversal - ECOLI_RUN, reversal),
    }
    if t_end >= ccw + ECOLI_END:
        windows["at the end"] = (t_end - ECOLI_END, t_end)
    got = {name: swimming.run_window(ds, *w) for name, w in windows.items() if t_end >= w[1]}
    rows = [
        ("swimming speed (µm/s)", "mean_swim_speed_um_s", "{:.3g}", "~25–30 (Darnton et al.)"),
        ("speed per motor turn (µm)", "speed_per_turn_um", "{:.3g}", "–"),
        ("body roll (Hz)", "body_roll_rate_hz", "{:.3g}", "several times slower than the bundle"),
        ("bundle rate in the lab (Hz)", "bundle_rate_hz", "{:.3g}", ">100 (Darnton et al.)"),
        ("frames with a complete bundle", "complete_bundle_fraction", "{:.2f}", "–"),
    ]
    header = ["quantity", *[f"{n} ({_t(w[0])}–{_t(w[1])} s)" for n, w in windows.items()]]
    body = []
    for label, key, fmt, measured in rows:
        cells = [fmt.format(got[n][key]) if n in got else "not reached" for n in windows]
        body.append([label, *cells, measured])
    ratio = [
        f"{got[n]['bundle_rate_hz'] / got[n]['body_roll_rate_hz']:.2g}"
        if n in got
        else "not reached"
        for n in windows
    ]
    body.append(["bundle rate ÷ body roll", *ratio, "several (Darnton et al.)"])
    out = _table([*header, "measured"], body)
    last = "at the end"
    if last in got:
        before = got["bundled, before the reversal"]
        angle = swimming.tumble_angle(before, got[last])
        axis = swimming.tumble_angle(before, got[last], "axis")
        out += (
            f"\n\nThe tumble: from the run before the reversal to the run at the end the net "
            f"swimming direction turned {angle:.0f}° and the body's mean axis {axis:.0f}° "
            "(Berg & Brown 1972: 68° on average, by the swimming direction)."
        )
    else:
        out += (
            f"\n\nThe tumble is not measured: the archived run ends at {_t(t_end)} s, before "
            f"{_t(ccw + ECOLI_END)} s ({ECOLI_END} s after the motor turns CCW again)."
        )
    return out


FAILED = re.compile(
    r"failed at t = (?P<failed>[\d.e+-]+) s .*going back to t = (?P<back>[\d.e+-]+) s"
)


def retries() -> str:
    """Where each of :data:`RETRIED` failed (its log), went back to and on at what step (its
    result's ``retried_at_s`` and ``retried_dt_s``), and how far it got."""
    rows = []
    for name in RETRIED:
        ds = run(name)
        log = FAILED.finditer((RUNS / name / "flagsim.log").read_text())
        back = np.atleast_1d(ds.attrs["retried_at_s"])
        steps = np.atleast_1d(ds.attrs["retried_dt_s"])
        for m, t, dt in zip(log, back, steps, strict=True):
            assert abs(float(m["back"]) - t) < 1e-9, (name, m["back"], t)
            rows.append([f"`{name}`", m["failed"], f"{t:.4g}", f"{dt:g}"])
        reached = "complete" if int(ds.attrs["complete"]) else "stopped"
        rows.append([f"`{name}`", "–", "–", f"{reached} at t = {float(ds.time[-1]):.4g} s"])
    return _table(
        ["archive", "step failed at (s)", "went back to (s)", "on at a step of (s)"], rows
    )


TABLES = {
    **{f"{f}_runs": functools.partial(runs_table, f) for f in ARCHIVES},
    "fig8": fig8,
    "fig9": fig9,
    "fig10": fig10,
    "fig11": fig11,
    "fig12": fig12,
    "fig12_pace": fig12_pace,
    "fig13": fig13,
    "fig14": fig14,
    "readme_experiments": readme_experiments,
    "pace": pace,
    "swimmer": swimmer,
    "ecoli": ecoli,
    "retries": retries,
}
MARKED = re.compile(r"(<!-- tables.py (?P<name>\w+) -->\n)(?P<body>.*?)(<!-- /tables.py -->)", re.S)


def render(text: str) -> str:
    """``text`` with every marked table recomputed."""
    return MARKED.sub(lambda m: m[1] + TABLES[m["name"]]() + "\n" + m[4], text)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--check", action="store_true", help="compare, do not write")
    a = p.parse_args(argv)
    stale = []
    for doc in DOCS:
        text = doc.read_text()
        new = render(text)
        if new != text:
            stale.append(doc)
            if not a.check:
                doc.write_text(new)
    if a.check and stale:
        sys.exit(
            "out of date with the archives: "
            + ", ".join(str(d.relative_to(ROOT)) for d in stale)
            + " (python experiments/tables.py)"
        )
    for doc in stale if not a.check else []:
        print(f"wrote {doc.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
