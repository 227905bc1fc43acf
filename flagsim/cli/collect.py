"""``flagsim-collect``: one table per sweep, a row per job.

    flagsim-collect multirun/2026-12-13/10-00-00            # writes .../summary.csv
    flagsim-collect outputs/*/*/result.h5 -o table.csv      # any list of results

Each row holds the job's swept parameters (its Hydra overrides) and the metrics of
:func:`flagsim.analysis.metrics.summary`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd
import xarray as xr
import yaml

from flagsim.analysis.metrics import BUNDLE_UM, MEET_UM, summary


def results_in(paths: list[Path], name: str = "result.h5") -> list[Path]:
    """Result files: the given files, and every ``name`` under the given directories."""
    found = []
    for p in paths:
        found += sorted(p.rglob(name), key=_job_order) if p.is_dir() else [p]
    return found


def _job_order(p: Path):
    return (len(p.parts), int(p.parent.name) if p.parent.name.isdigit() else p.parent.name)


def overrides_of(result: Path) -> dict:
    """The job's command-line overrides (Hydra's .hydra/overrides.yaml), as columns."""
    f = result.parent / ".hydra" / "overrides.yaml"
    if not f.exists():
        return {}
    out = {}
    for item in yaml.safe_load(f.read_text()) or []:
        key, _, value = str(item).partition("=")
        out[key.lstrip("+~")] = yaml.safe_load(value) if value else None
    return out


def collect(paths: list[Path], meet: float = MEET_UM, bundle: float = BUNDLE_UM) -> pd.DataFrame:
    rows = []
    for r in results_in(paths):
        with xr.open_dataset(r, engine="h5netcdf") as ds:
            rows.append({"job": str(r.parent), **overrides_of(r), **summary(ds, meet, bundle)})
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(
        prog="flagsim-collect",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("paths", nargs="+", type=Path, help="multirun directory or result files")
    p.add_argument("-o", "--output", type=Path, help="CSV file (default: <dir>/summary.csv)")
    p.add_argument(
        "--meet",
        type=float,
        default=MEET_UM,
        help=f"distance (um) at which two flagella meet (default {MEET_UM})",
    )
    p.add_argument(
        "--bundle",
        type=float,
        default=BUNDLE_UM,
        help=f"tip distance (um) of a complete bundle (default {BUNDLE_UM})",
    )
    args = p.parse_args(argv)
    table = collect(args.paths, args.meet, args.bundle)
    if table.empty:
        sys.exit(f"flagsim-collect: no result.h5 under {', '.join(map(str, args.paths))}")
    out = args.output or (
        args.paths[0] / "summary.csv" if args.paths[0].is_dir() else Path("summary.csv")
    )
    table.to_csv(out, index=False)
    print(f"flagsim-collect: {len(table)} jobs -> {out}")


if __name__ == "__main__":
    main()
