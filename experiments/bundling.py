"""How a multi-flagella run bundles, over time: a Markdown table for docs/results.md.

    python experiments/bundling.py RESULT.h5 [--every 0.05] [--against OTHER.h5] [--to F]
        [--rates T0:T1 ...] [--zipped]

Per output time (every ``--every`` s): the mean and largest distance between free ends
(a bundle is complete when every pair is within 0.5 um, flagsim.analysis.metrics), the
closest approach of two flagella and where it is (arclength s from each motor), the total
contact force and the flux through the default disk; with ``--against``, the largest
distance of any tip from the same tip in another run of the scene (um); with ``--to F``,
each other flagellum's tip distance to flagellum F's (Fig. 14's curves: F = -1, the
central one of Figs. 12-13), and below the table when each tip that had come within
0.5 um of F's left past 1 um, how far it went and when it came back within 0.5 um
(flagsim.analysis.metrics.excursions); with ``--rates``, how fast each tip closed on F's
over each span of time (flagsim.analysis.metrics.approach_rate): the bundle's zipping
against a reversing flagellum's return; with ``--zipped``, each flagellum's arc length
within 0.2 um of another (flagsim.analysis.metrics.contact_length): how far up from the
hooks a bundle has zipped.
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np
import xarray as xr

from flagsim.analysis.metrics import (
    BUNDLE_UM,
    MEET_UM,
    approach_rate,
    contact_length,
    excursions,
    frame_flux,
    summary,
    suspect_frames,
    tip_distances,
    tips_to,
)


def closest_points(X: np.ndarray, s: np.ndarray) -> tuple[float, str]:
    """Smallest distance (um) between points of two flagella at one time, and where."""
    best, where = np.inf, ""
    for a, b in itertools.combinations(range(X.shape[0]), 2):
        d = np.linalg.norm(X[a, :, None] - X[b, None, :], axis=-1)
        if np.isfinite(d).any() and np.nanmin(d) < best:
            i, j = np.unravel_index(np.nanargmin(d), d.shape)
            best, where = float(d[i, j]), f"{a}-{b} at s = {s[i]:.2f}, {s[j]:.2f}"
    return best, where


def table(
    ds: xr.Dataset,
    every: float,
    other: xr.Dataset | None = None,
    to: int | None = None,
    zipped: bool = False,
) -> str:
    t = ds.time.values
    tips = tip_distances(ds)
    apart = np.full(t.size, np.nan)
    if other is not None:
        n = min(t.size, other.sizes["time"])
        apart[:n] = np.linalg.norm(ds.tip.values[:n] - other.tip.values[:n], axis=-1).max(-1)
    # g um/s^2 -> pN: 1e-3 kg x 1e-6 m / s^2 = 1e-9 N
    force = ds.contact_force.values.sum(axis=1) if "contact_force" in ds else np.zeros(t.size)
    flux = frame_flux(ds)
    keep = np.flatnonzero(np.isclose(np.mod(t + 1e-9, every), 0.0, atol=2e-9))
    keep = np.union1d(keep, [t.size - 1])
    lines = [
        "| t (s) | mean tip distance (um) | largest (um) | closest approach (um) | where (um) "
        "| contact force (pN) | flux (um^3/s) |"
        + (" tips from the other run (um) |" if other else "")
        + (f" tips to flagellum {to} (um) |" if to is not None else "")
        + (f" arc within {MEET_UM} um of another (um) |" if zipped else ""),
        "|---|---|---|---|---|---|---|"
        + ("---|" if other else "")
        + ("---|" if to is not None else "")
        + ("---|" if zipped else ""),
    ]
    if to is not None:
        _, to_tip = tips_to(ds, to)
    for k in keep:
        d, where = closest_points(ds.X.values[k], ds.s.values)
        mean, largest = (f"{tips[k].mean():.3f}", f"{tips[k].max():.3f}") if tips.size else "--"
        lines.append(
            f"| {t[k]:.3f} | {mean} | {largest} | {f'{d:.3f}' if where else '-'} | {where or '-'} "
            f"| {1e3 * force[k]:.3g} | {flux[k]:.2f} |"
            + (f" {apart[k]:.4f} |" if other else "")
            + (" " + _numbers(to_tip[k]) + " |" if to is not None else "")
            + (" " + _numbers(contact_length(ds.X.values[k], ds.s.values)) + " |" if zipped else "")
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("result")
    p.add_argument("--every", type=float, default=0.05, help="s between rows")
    p.add_argument("--against", help="another result of the same scene, to compare tips with")
    p.add_argument("--to", type=int, help="also every tip's distance to this flagellum's tip")
    p.add_argument(
        "--rates", nargs="+", default=[], metavar="T0:T1", help="spans (s) to read --to's rates"
    )
    p.add_argument(
        "--zipped", action="store_true", help="also each flagellum's arc length in contact"
    )
    a = p.parse_args(argv)
    if a.rates and a.to is None:
        p.error("--rates reads the tips' distances to --to's: give --to")
    try:
        spans = [tuple(float(x) for x in r.split(":")) for r in a.rates]
    except ValueError:
        p.error(f"--rates takes spans T0:T1 in s, got {' '.join(a.rates)}")
    if any(len(sp) != 2 or sp[1] <= sp[0] for sp in spans):
        p.error(f"--rates takes spans T0:T1 with T1 > T0, got {' '.join(a.rates)}")
    other = xr.open_dataset(a.against, engine="h5netcdf").load() if a.against else None
    with xr.open_dataset(a.result, engine="h5netcdf") as ds:
        ds = ds.load()
    print(table(ds, a.every, other, a.to, a.zipped))
    print("\n" + footer(ds))
    if a.to is not None:
        print(departures(ds, a.to))
    if spans:
        print("\n" + rates(ds, a.to, spans))


def departures(ds: xr.Dataset, to: int) -> str:
    """Each tip's excursions away from flagellum ``to``'s tip, one line per flagellum."""
    t = ds.time.values
    f, to_tip = tips_to(ds, to)
    others = [k for k in range(to_tip.shape[1] + 1) if k != f]
    lines = []
    for k, d in zip(others, to_tip.T, strict=True):
        trips = [
            f"left at {a:.3f} s, {far:.2f} um at most, "
            + (f"back at {b:.3f} s" if np.isfinite(b) else f"not back by {t[-1]:.3f} s")
            for a, far, b in excursions(t, d)
        ]
        # numbered from 1, as in the figures' legends and the paper
        lines.append(f"tip {k + 1} to tip {f + 1}: " + ("; ".join(trips) or "never left"))
    return "\n".join(lines)


def rates(ds: xr.Dataset, to: int, spans: list[tuple[float, float]]) -> str:
    """A Markdown table: each tip's distance to flagellum ``to``'s at the ends of each span
    and how fast it closed over the span (um/s, a least-squares line)."""
    t = ds.time.values
    f, to_tip = tips_to(ds, to)
    others = [k + 1 for k in range(to_tip.shape[1] + 1) if k != f]
    lines = [
        f"| span (s) | tips {', '.join(map(str, others))} to {f + 1} at its start (um) "
        "| at its end (um) | closing at (um/s) |",
        "|---|---|---|---|",
    ]
    for start, end in spans:
        if end > t[-1] + 1e-9 or start < t[0] - 1e-9:
            raise SystemExit(f"span {start}:{end} s is outside the result ({t[0]}-{t[-1]} s)")
        ends = [to_tip[int(np.abs(t - x).argmin())] for x in (start, end)]
        rate = approach_rate(t, to_tip, start, end)
        lines.append(
            f"| {start:g}-{end:g} | " + " | ".join(_numbers(row) for row in (*ends, rate)) + " |"
        )
    return "\n".join(lines)


def footer(ds: xr.Dataset) -> str:
    """When the flagella first met and when the bundle was complete (the definitions of
    flagsim.analysis.metrics), the mean flux before and after, the motors' torques once
    bundled, and how the run ended."""
    row, t, flux = summary(ds), ds.time.values, frame_flux(ds)
    status = f"run complete: {ds.attrs.get('complete')}, stop: {ds.attrs.get('stop_reason', '')}"
    if "bundle_complete_s" not in row:  # one flagellum: nothing to bundle
        return f"one flagellum: mean flux (t = 0 left out) {_mean(flux[1:])}\n{status}"
    done = row["bundle_complete_s"]
    bad = suspect_frames(ds)
    trusted = ~bad & (t > 0)
    before = (
        trusted & (t < row["bundle_onset_s"]) if np.isfinite(row["bundle_onset_s"]) else trusted
    )
    after = trusted & (t >= done) if np.isfinite(done) else np.zeros_like(trusted)
    lines = [
        f"first meeting (points within {MEET_UM} um): {row['bundle_onset_s']:.3f} s; "
        f"bundle complete (every pair of tips within {BUNDLE_UM} um): {done:.3f} s",
        f"mean flux before the first meeting (t = 0 left out) {_mean(flux[before])}; from "
        f"completion on {_mean(flux[after])} ({after.sum()} frames)",
    ]
    if "motor_torque" in ds and after.any():  # the motors' work: flux per power over n
        torque = 1e6 * ds.motor_torque.values[after].mean(axis=0)  # g um^2/s^2 -> pN nm
        lines.append(
            "motor torque from completion on, per flagellum: "
            + ", ".join(f"{x:.0f}" for x in torque)
            + f" pN nm (together {torque.sum():.0f})"
        )
    if bad.any():
        lines.append(
            f"left out of those means, {bad.sum()} frames whose contact force jumps over 4x "
            "their neighbours' (a contact overshoot, docs/results.md): t = "
            + ", ".join(f"{x:.3f}" for x in t[bad])
            + " s, flux "
            + ", ".join(f"{x:.0f}" for x in flux[bad])
            + " um^3/s"
        )
    return "\n".join([*lines, status])


def _numbers(values: np.ndarray) -> str:
    return " ".join(f"{x:.2f}" for x in values)


def _mean(flux: np.ndarray) -> str:
    return f"{flux.mean():.2f} um^3/s" if flux.size else "-"


if __name__ == "__main__":
    main()
