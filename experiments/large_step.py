"""The large-step integrator against the paper's forward Euler, at the paper's physics.

    python experiments/large_step.py                  # every case (about 40 min on 2 cores)
    python experiments/large_step.py --cases fig5     # one flagellum only (about 10 min)

Cases (the accuracy bars of docs/accuracy.md): four flagella on the Fig. 8 ring for 40 ms
with the paper's point motor (fig8) and with the experiment's cell body (fig8_body), and
one flagellum through Fig. 5's motor reversal (0-0.1 s).  Each run is a `flagsim` job in
OUT/CASE/NAME (default results/large_step), started with resume=true, so a finished run is
reused and a killed one continues.  The reference is `solver=euler` (forward Euler at
1e-7 s) unless --reference names another run; the table gives, for every other run, the
largest distance of any flagellum's tip from the reference's over the output times (every
1 ms), the mean flux over the run's last half against the reference's, and the wall time of
the job (as it ran, whatever else the machine was doing: time speed with
`python benchmarks/run.py speedup`).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import xarray as xr

CASES = {
    # the paper's scheme has the point motor (the experiment's default is a cell body)
    "fig8": ["experiment=fig8", "motor.body_radius=0", "t_end=0.04", "tracers.count=0"],
    "fig5": ["experiment=fig5", "t_end=0.1", "tracers.count=0"],
    # the experiment's own ring, its motors' reactions on the cell body
    "fig8_body": ["experiment=fig8", "t_end=0.04", "tracers.count=0"],
}
TURNED = ["solver.implicit.turn_segments=true"]
RUNS = {  # name: overrides; the first is the default reference
    "euler_1e-7": ["solver=euler"],
    "implicit_5e-6": [],
    "implicit_1.25e-6": ["solver.dt=1.25e-6"],  # a quarter of the default's step
    "implicit_1e-5": ["solver.dt=1e-5"],
    "implicit_refresh100": ["solver.refresh=100"],
    "implicit_block8": ["solver.block=8"],
    "implicit_block16": ["solver.block=16"],
    "quick_1e-5": ["resolution=quick"],
    "quick_2e-5": ["resolution=quick", "solver.dt=2e-5"],
    # quick's filament with the paper's hook of two segments (docs/accuracy.md)
    "hook_1e-5": ["resolution=quick", "discretization.hook_ds=0.03"],
    "hook_5e-6": ["resolution=quick", "discretization.hook_ds=0.03", "solver.dt=5e-6"],
    # the paper's blob and hook on a filament of 0.045 um
    "medium": ["resolution=medium"],
    # each segment turned with its triads, at larger steps
    "turned_2e-5": ["solver.implicit.turn_segments=true", "solver.dt=2e-5"],
    "turned_4e-5": ["solver.implicit.turn_segments=true", "solver.dt=4e-5"],
    "turned_1e-4": ["solver.implicit.turn_segments=true", "solver.dt=1e-4"],
    "quick_turned_4e-5": ["resolution=quick", *TURNED, "solver.dt=4e-5"],
    "medium_turned_4e-5": ["resolution=medium", *TURNED, "solver.dt=4e-5"],
}


def run(out: Path, case: str, name: str) -> Path:
    """The job's directory, after running (or resuming) it."""
    job = out / case / name
    args = [*CASES[case], *RUNS[name], "output.every=1e-3", "output.progress=false"]
    start = time.perf_counter()
    # a run that stops early keeps its frames: the table says where it stopped
    subprocess.run(
        [sys.executable, "-m", "flagsim.cli.main", *args, f"hydra.run.dir={job}", "resume=true"]
    )
    wall = job / "wall_s.json"
    if not wall.exists():  # the first run's wall time; a resumed or reused run keeps it
        wall.write_text(json.dumps(time.perf_counter() - start))
    return job


def compare(ref: xr.Dataset, ds: xr.Dataset) -> dict:
    t = np.intersect1d(ref.time.values.round(9), ds.time.values.round(9))
    a = ref.assign_coords(time=ref.time.values.round(9)).sel(time=t)
    b = ds.assign_coords(time=ds.time.values.round(9)).sel(time=t)
    tip = float(np.sqrt(((a.tip - b.tip) ** 2).sum("xyz")).max())
    late = slice(t[-1] / 2, None)
    fa, fb = float(a.flux.sel(time=late).mean()), float(b.flux.sel(time=late).mean())
    return {
        "max_tip_error_um": tip,
        "flux_last_half_um3_s": fb,
        "flux_error": (fb - fa) / abs(fa),
    }


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("results/large_step"))
    p.add_argument("--cases", nargs="+", choices=list(CASES), default=list(CASES))
    p.add_argument("--runs", nargs="+", choices=list(RUNS)[1:], default=list(RUNS)[1:])
    p.add_argument(
        "--reference",
        choices=list(RUNS),
        default=next(iter(RUNS)),
        help="the run the others are compared with (default: the paper's Euler; a cheaper "
        "one measures a knob's own error, to be added to that run's against Euler)",
    )
    args = p.parse_args(argv)
    print(
        "| case | run | dt_s | wall_s | max_tip_error_um | flux_um3_s | flux_error | "
        "rejected | factorizations | stopped |\n|---|---|---|---|---|---|---|---|---|---|"
    )
    for case in args.cases:
        names = dict.fromkeys([args.reference, *args.runs])
        jobs = {name: run(args.out, case, name) for name in names}
        with xr.open_dataset(jobs[args.reference] / "result.h5", engine="h5netcdf") as ref:
            ref = ref.load()
        for name, job in jobs.items():
            with xr.open_dataset(job / "result.h5", engine="h5netcdf") as ds:
                row = compare(ref, ds)
                wall = json.loads((job / "wall_s.json").read_text())
                print(
                    f"| {case} | {name} | {ds.attrs['dt_s']:.3g} | {wall:.0f} | "
                    f"{row['max_tip_error_um']:.2g} | {row['flux_last_half_um3_s']:.2f} | "
                    f"{row['flux_error']:+.2%} | {ds.attrs.get('substeps_rejected', '')} | "
                    f"{ds.attrs.get('factorizations', '')} | {_stop(ds)} |"
                )


def _stop(ds: xr.Dataset) -> str:
    """'' for a complete run, else where and why it stopped."""
    if ds.attrs.get("complete", 1):
        return ""
    return f"{ds.attrs.get('stop_reason', '')} at {float(ds.time[-1]):.3g} s"


if __name__ == "__main__":
    main()
