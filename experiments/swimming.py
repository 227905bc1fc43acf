"""The single-flagellum swimmer against helix theory: a Markdown table for docs/swimming.md
(python experiments/tables.py writes it there from the archived runs).

    python experiments/swimming.py [RESULT.h5 [TETHERED.h5 ...] | OVERRIDE ...]

Given a result, reads it; otherwise runs ``flagsim experiment=swimmer resolution=quick
t_end=0.05`` with any overrides given after them, in a temporary directory.  The
comparison (second-half means against slender-body and resistive-force theory for a helix
on a sphere) and each tethered result's line are those of :mod:`flagsim.analysis.swimming`.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import xarray as xr
from omegaconf import OmegaConf

from flagsim.analysis.swimming import table, tethered

COMMAND = ["experiment=swimmer", "resolution=quick", "t_end=0.05"]


def main() -> None:
    args = sys.argv[1:]
    if args and all(a.endswith(".h5") for a in args):
        with xr.open_dataset(args[0], engine="h5netcdf") as ds:
            print(table(ds))
            cfg = OmegaConf.create(str(ds.attrs["config"]))
        for extra in args[1:]:
            with xr.open_dataset(extra, engine="h5netcdf") as ds:
                print()
                print(tethered(ds, float(cfg.body.radius)))
        return
    with tempfile.TemporaryDirectory() as tmp:
        cmd = ["flagsim", *COMMAND, *args, f"hydra.run.dir={tmp}"]
        subprocess.run(cmd, check=True)
        with xr.open_dataset(Path(tmp) / "result.h5", engine="h5netcdf") as ds:
            print(table(ds))


if __name__ == "__main__":
    main()
