"""Keep long runs in the repository, so that the docs' tables can be recomputed and a run
resumed on another machine.

Job directories under ``results/`` live on the machine that ran them.  ``save`` copies a run's job
directory into ``experiments/runs/NAME/``, small enough to commit: the checkpoint and
configs as they are (float64: a resumed run repeats the uninterrupted one), the result's
per-point variables in float32, compressed (their analysis needs 1e-6 um, not 1e-15).
``restore`` copies them back to ``results/NAME/``, where the run's command with
``resume=true`` continues it (frames appended after a restore are stored in float32 too).

    python experiments/archive.py save results/fig12_paper      # job directory -> runs/fig12_paper
    python experiments/archive.py restore fig12_paper           # runs/fig12_paper -> results/
    python experiments/archive.py list                          # what is archived, how far

Name a run by what it holds (``fig12_paper``, ``fig9_medium_n2``, ``fig12_paper_at_0.695``
for a branch point): ``save`` keeps the job directory's name.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

import numpy as np
import xarray as xr
from omegaconf import OmegaConf

ROOT = Path(__file__).resolve().parent
ARCHIVE = ROOT / "runs"
RESULTS = ROOT.parent / "results"
KEPT = ("result.ckpt.npz", "flagsim.log", ".hydra")


def save(job: Path, archive: Path = ARCHIVE) -> Path:
    """Copy the job directory ``job`` into ``archive/NAME`` (NAME: its last component)."""
    if not (job / "result.h5").exists():
        sys.exit(f"{job}: no result.h5 to archive")
    dest = archive / job.name
    dest.mkdir(parents=True, exist_ok=True)
    for name in KEPT:
        src = job / name
        if src.is_dir():
            shutil.copytree(src, dest / name, dirs_exist_ok=True)
        elif src.exists():
            shutil.copy2(src, dest / name)
    with xr.open_dataset(job / "result.h5", engine="h5netcdf") as ds:
        ds.load()
    ds = _to_checkpoint(ds, job / "result.ckpt.npz")
    encoding = {}
    for name, var in ds.data_vars.items():
        enc = {"zlib": True, "shuffle": True, "complevel": 4}
        if "time" in var.dims:
            enc["chunksizes"] = (1, *var.shape[1:])
        if var.dtype.kind == "f" and var.ndim >= 3:  # X, torsion, triads: per point a frame
            enc["dtype"] = "float32"
        encoding[name] = enc
    tmp = dest / "result.h5.tmp"
    ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding, unlimited_dims=["time"])
    tmp.replace(dest / "result.h5")
    return dest


def _to_checkpoint(ds: xr.Dataset, checkpoint: Path) -> xr.Dataset:
    """``ds`` without the frames after the checkpoint's time: a run stopped by a failure
    writes its frames to the failure, its checkpoint stays at its last flush, and a resume
    from there writes those frames again."""
    if not checkpoint.exists():
        return ds
    with np.load(checkpoint) as z:  # its own step where the run went on at a shorter one
        dt = float(z["dt"]) if "dt" in z.files else None
        t = int(z["step"]) * (dt or float(OmegaConf.create(ds.attrs["config"]).solver.dt))
    keep = ds.time.values <= t + 1e-9
    if not keep.all():
        print(f"{checkpoint.parent.name}: frames after the checkpoint's t = {t:g} s left out")
    return ds.isel(time=keep)


def restore(name: str, archive: Path = ARCHIVE, results: Path = RESULTS) -> Path:
    """Copy ``archive/name`` to ``results/name`` (refused if that exists: it may be newer)."""
    src, dest = archive / name, results / name
    if not src.is_dir():
        sys.exit(f"no archived run {name} in {archive}")
    if dest.exists():
        sys.exit(f"{dest} exists: move it away first (it may hold newer frames)")
    shutil.copytree(src, dest)
    return dest


def progress(run: Path) -> str:
    """How far an archived run got."""
    with xr.open_dataset(run / "result.h5", engine="h5netcdf") as ds:
        t = float(ds.time[-1]) if ds.sizes.get("time") else 0.0
        done = "complete" if int(ds.attrs.get("complete", 0)) else "to resume"
    hydra = run / ".hydra" / "overrides.yaml"
    overrides = hydra.read_text().split("\n") if hydra.exists() else []
    kept = [o.removeprefix("- ") for o in overrides if o.startswith("- ")]
    kept = [o for o in kept if not o.startswith(("resume=", "hydra.run.dir="))]
    # a branch's source, archived too, is restored beside it under its own name
    kept = [f"branch_from=results/{Path(o.split('=', 1)[1]).name}" if o.startswith("branch_from=")
            else o for o in kept]  # fmt: skip
    command = " ".join([*kept, f"hydra.run.dir=results/{run.name}", "resume=true"])
    return f"{run.name}: t = {t:.4g} s, {done}  (flagsim {command})"


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("save", help="job directories -> experiments/runs/")
    s.add_argument("jobs", nargs="+", type=Path)
    r = sub.add_parser("restore", help="experiments/runs/NAME -> results/NAME")
    r.add_argument("names", nargs="*", help="default: every archived run")
    sub.add_parser("list", help="the archived runs and how far each got")
    args = p.parse_args(argv)
    if args.cmd == "save":
        for job in args.jobs:
            print(progress(save(job)))
    elif args.cmd == "restore":
        names = args.names or sorted(d.name for d in ARCHIVE.iterdir() if d.is_dir())
        for name in names:
            print(f"{restore(name)}: {progress(ARCHIVE / name)}")
    else:
        for run in sorted(d for d in ARCHIVE.iterdir() if d.is_dir()):
            print(progress(run))


if __name__ == "__main__":
    main()
