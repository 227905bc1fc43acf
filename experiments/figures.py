"""Redraw the paper's figures from flagsim results (PNG).

    python experiments/figures.py fig5  outputs/.../result.h5          -o fig5.png
    python experiments/figures.py fig4a multirun/.../summary.csv       -o fig4a.png
    python experiments/figures.py fig10 multirun/.../summary.csv
    python experiments/figures.py fig9b RESULT_N1.h5 RESULT_N2.h5 ...  # each run's last frame
    python experiments/figures.py fig14 RESULT_FIG12.h5 RESULT_FIG13.h5
    python experiments/figures.py trajectory RESULT_SWIMMER.h5 ...     # a swimming cell's path

Sweep figures (4a, 4b, 7, 10, 11) read the table of ``flagsim-collect``; time-series figures
(5, 6, 8, 9, 9b, 14, trajectory) read result files.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import xarray as xr

from flagsim.analysis.metrics import body_axis, excursions, frame_flux, tips_to


def _open(path):
    return xr.open_dataset(path, engine="h5netcdf")


def _names(paths):
    """Each result's job directory name, the label that tells runs apart."""
    return [p.resolve().parent.name for p in paths]


def fig4a(table: pd.DataFrame, ax):
    for L, rows in table.groupby("flagellum.filament.length"):
        rows = rows.sort_values("discretization.eps_over_ds")
        ax.plot(rows["discretization.eps_over_ds"], rows.mean_flux_um3_s, "o-", label=f"L = {L} um")
    ax.set(xlabel="blob size eps / ds", ylabel="flux (um^3/s)", title="Fig. 4a")
    ax.legend()


def _pitch_radius_map(table, column, ax, title, label):
    piv = table.pivot_table(
        index="polymorph.forms.swept.radius", columns="polymorph.forms.swept.pitch", values=column
    )
    cs = ax.contourf(piv.columns, piv.index, piv.values, levels=12)
    plt.colorbar(cs, ax=ax, label=label)
    ax.set(xlabel="helical pitch (um)", ylabel="helical radius (um)", title=title)


def fig4b(table, ax):
    _pitch_radius_map(table, "mean_flux_um3_s", ax, "Fig. 4b", "flux (um^3/s)")


def fig7(table, ax):
    _pitch_radius_map(table, "mean_bend_energy", ax, "Fig. 7a (bend)", "bend energy")


def _hook(r) -> str:
    return f"{1e3 * r['flagellum.hook.length']:.0f} nm, a/{1 / r['flagellum.hook.bend_ratio']:.0f}"


def _markdown(rows: pd.DataFrame) -> str:
    lines = ["| " + " | ".join(rows.columns) + " |", "|" + "---|" * rows.shape[1]]
    lines += ["| " + " | ".join(str(v) for v in r) + " |" for r in rows.itertuples(index=False)]
    return "\n".join(lines)


def _stopped(r) -> str:
    return f"{r.t_end_s:.3f} ({r.stop_reason})" if isinstance(r.stop_reason, str) else "end"


def fig10(table, ax):
    """Onset-to-completion bars; prints their table."""
    table = table.sort_values(
        ["flagellum.hook.length", "flagellum.hook.bend_ratio"], ascending=[True, False]
    )
    for i, (_, r) in enumerate(table.iterrows()):
        if np.isfinite(r.bundle_complete_s):
            ax.plot([r.bundle_onset_s, r.bundle_complete_s], [i, i], lw=6)
        else:  # the paper's buckled corner: a pair that never bundles, and why it did not
            met = r.bundle_onset_s if np.isfinite(r.bundle_onset_s) else 0.0
            ax.plot([met], [i], "kx")
            ax.annotate(
                f"met, no bundle by {r.t_end_s:g} s (hook at {r.max_hook_angle_deg:.0f} deg)",
                (met, i), xytext=(6, 0), textcoords="offset points", va="center",
            )  # fmt: skip
    ax.set_yticks(range(len(table)), [_hook(r) for _, r in table.iterrows()])
    ax.invert_yaxis()
    ax.set(xlabel="time (s)", title="Fig. 10: bundle onset to completion")
    print(
        _markdown(
            pd.DataFrame(
                {
                    "hook": [_hook(r) for _, r in table.iterrows()],
                    "first meeting (s)": table.bundle_onset_s.round(3),
                    "complete (s)": table.bundle_complete_s.round(3),
                    "duration (s)": table.bundle_duration_s.round(3),
                    "largest hook angle (deg)": table.max_hook_angle_deg.round(1),
                    "stopped at (s)": [_stopped(r) for _, r in table.iterrows()],
                }
            )
        )
    )


def fig11(table, ax):
    """Steady tip distance over 2 phi, a curve per hook modulus; prints its table."""
    for ratio, rows in table.groupby("flagellum.hook.bend_ratio"):
        rows = rows.sort_values("scene.half_angle")
        ax.plot(
            2 * rows["scene.half_angle"],
            rows.steady_tip_distance_um,
            "o-",
            label=f"hook a/{1 / ratio:.0f}",
        )
    ax.set(xlabel="2 phi (degrees)", ylabel="steady tip distance (um)", title="Fig. 11b")
    ax.legend()
    grid = table.pivot_table(
        index="scene.half_angle", columns="flagellum.hook.bend_ratio",
        values="steady_tip_distance_um",
    ).sort_index(axis=1, ascending=False)  # fmt: skip
    grid = grid.round(2).reset_index()
    grid.columns = ["2 phi (deg)", *[f"a/{1 / c:.0f}" for c in grid.columns[1:]]]
    grid["2 phi (deg)"] = (2 * grid["2 phi (deg)"]).astype(int)
    print(_markdown(grid))


def fig5(ds, axes):
    ax = axes
    tor = ds.torsion.isel(flagellum=0)
    pc = ax.pcolormesh(ds.time, ds.s_segment, tor.T, cmap="coolwarm", vmin=-5, vmax=5)
    plt.colorbar(pc, ax=ax, label="torsion dD1/ds . D2 (1/um)")
    ax.set(xlabel="time (s)", ylabel="s (um)", title="Fig. 5f")


def fig6(ds, ax):
    ax.plot(ds.time, ds.flux, label="flux (um^3/s)")
    ax2 = ax.twinx()
    for kind in ds.kind.values:
        ax2.plot(ds.time, ds.energy.sel(kind=kind), "--", label=str(kind))
    ax.set(xlabel="time (s)", ylabel="flux (um^3/s)", title="Fig. 6")
    ax2.set_ylabel("energy (g um^2/s^2)")
    ax2.legend(loc="upper right")


def fig9(datasets, ax, names, window: float = 0.05):
    """Flux over time per run, thin frame by frame and bold as a running mean over
    ``window`` s (a bundle's whirling tips make it swing from frame to frame); each frame's
    interval mean where the run recorded it (flux_mean, frame_flux), else its instant.
    Each curve is labelled with its flagellum count and its run's name."""
    for ds, name in zip(datasets, names, strict=True):
        frames = max(1, round(window / float(ds.time[1] - ds.time[0])))
        flux = ds.flux.copy(data=frame_flux(ds))
        line = ax.plot(ds.time, flux, lw=0.5, alpha=0.4)[0]
        mean = flux.rolling(time=frames, center=True).mean()
        n = ds.sizes["flagellum"]
        label = f"{n} flagell{'a' if n > 1 else 'um'} ({name})"
        ax.plot(ds.time, mean, color=line.get_color(), label=label)
    ax.set(xlabel="time (s)", ylabel="flux (um^3/s)", title="Fig. 9a")
    ax.legend()


def fig14(datasets, axes, names):
    """Each outer tip's distance to the central one; a tip that leaves is marked where it
    passes 1 um (^) and where it is back within 0.5 um (v) (flagsim.analysis.metrics).
    One panel per result, titled with its name (its job directory's)."""
    for ax, ds, name in zip(np.atleast_1d(axes), datasets, names, strict=False):
        t = ds.time.values
        centre, to_centre = tips_to(ds, -1)  # the central flagellum is the last
        for f, d in enumerate(to_centre.T):
            (line,) = ax.plot(t, d, label=f"tip {f + 1} to tip {centre + 1}")
            for left, _, back in excursions(t, d):
                ax.plot(left, np.interp(left, t, d), "^", color=line.get_color())
                if np.isfinite(back):
                    ax.plot(back, np.interp(back, t, d), "v", color=line.get_color())
        ax.set(xlabel="time (s)", ylabel="distance (um)", title=f"Fig. 14: {name}")
        ax.legend()


def trajectory(datasets, axes, names):
    """A swimming cell's path and pace: its centre's path projected on the plane of its
    start axis and the direction it drifts most across it (left, the body's outline at the
    first and last frame); its speed along its axis and its roll rate about it over time
    (right)."""
    path, pace = axes
    for ds, name in zip(datasets, names, strict=True):
        c, t = ds.body_center.values, ds.time.values
        ahead = body_axis(ds)
        along = ahead[0] / np.linalg.norm(ahead[0])
        drift = c - c[0] - np.outer((c - c[0]) @ along, along)
        side = drift[-1] / np.linalg.norm(drift[-1]) if np.linalg.norm(drift[-1]) > 0 else None
        if side is None:
            side = np.cross(along, [1.0, 0.0, 0.0] if abs(along[0]) < 0.9 else [0.0, 1.0, 0.0])
            side /= np.linalg.norm(side)
        (line,) = path.plot((c - c[0]) @ side, (c - c[0]) @ along, label=name)
        speed = np.sum(ds.body_velocity.values * ahead, axis=1)
        roll = np.sum(ds.body_angular_velocity.values * ahead, axis=1) / (2 * np.pi)
        pace.plot(t, speed, color=line.get_color(), label=f"{name}: speed along the axis")
        pace.plot(t, roll, color=line.get_color(), ls=":", label=f"{name}: roll rate (Hz)")
    path.set_xlabel("across the start axis (um)")
    path.set_ylabel("along the start axis (um)")
    path.set_aspect("equal", adjustable="datalim")
    path.set_title("path of the body's centre")
    pace.set_xlabel("t (s)")
    pace.set_ylabel("um/s and Hz")
    pace.axhline(0.0, color="0.7", lw=0.5)
    pace.legend(fontsize=7)


def snapshots(fig, panels):
    """One 3-D panel per (dataset, time, title): every flagellum's centreline then, the
    panels' x and y on one scale, each centred on its frame, so their widths compare."""
    frames = [ds.X.sel(time=t, method="nearest") for ds, t, _ in panels]
    centres = [f.values[..., :2].reshape(-1, 2).mean(axis=0) for f in frames]
    half = max(np.abs(f.values[..., :2] - c).max() for f, c in zip(frames, centres, strict=True))
    for i, (frame, centre, (_, _, title)) in enumerate(zip(frames, centres, panels, strict=True)):
        ax = fig.add_subplot(1, len(panels), i + 1, projection="3d")
        for f in range(frame.sizes["flagellum"]):
            ax.plot(*frame.values[f].T)
        ax.set(xlim=centre[0] + np.array([-half, half]), ylim=centre[1] + np.array([-half, half]))
        ax.set_title(f"{title}t = {float(frame.time):.3g} s")
        ax.set_box_aspect((1, 1, 2))


TABLES = {"fig4a": fig4a, "fig4b": fig4b, "fig7": fig7, "fig10": fig10, "fig11": fig11}


def main(argv=None):
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    series = ["fig5", "fig6", "fig8", "fig9", "fig9b", "fig14", "trajectory"]
    p.add_argument("figure", choices=[*TABLES, *series])
    p.add_argument("inputs", nargs="+", type=Path)
    p.add_argument("-o", "--output", type=Path)
    a = p.parse_args(argv)
    out = a.output or Path(f"{a.figure}.png")
    if a.figure in TABLES:
        fig, ax = plt.subplots(figsize=(6, 4.5))
        TABLES[a.figure](pd.read_csv(a.inputs[0]), ax)
    elif a.figure in ("fig5", "fig6"):
        fig, ax = plt.subplots(figsize=(7, 4.5))
        (fig5 if a.figure == "fig5" else fig6)(_open(a.inputs[0]), ax)
    elif a.figure == "fig8":
        fig = plt.figure(figsize=(12, 4))
        ds = _open(a.inputs[0])
        snapshots(fig, [(ds, t, "") for t in np.linspace(0, float(ds.time[-1]), 4)])
    elif a.figure == "fig9b":
        fig = plt.figure(figsize=(3 * len(a.inputs), 4))
        runs = [_open(i) for i in a.inputs]
        snapshots(fig, [(ds, float(ds.time[-1]), f"n = {ds.sizes['flagellum']}, ") for ds in runs])
    elif a.figure == "fig9":
        fig, ax = plt.subplots(figsize=(6, 4.5))
        fig9([_open(i) for i in a.inputs], ax, _names(a.inputs))
    elif a.figure == "trajectory":
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
        trajectory([_open(i) for i in a.inputs], axes, _names(a.inputs))
    else:
        fig, axes = plt.subplots(1, len(a.inputs), figsize=(6 * len(a.inputs), 4.5))
        fig14([_open(i) for i in a.inputs], axes, _names(a.inputs))
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
