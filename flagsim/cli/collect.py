"""``flagsim-collect``: one table per sweep, a row per job.

    flagsim-collect multirun/2026-12-13/10-00-00            # writes .../summary.csv
    flagsim-collect outputs/*/*/result.h5 -o table.csv      # any list of results

The table is :func:`flagsim.analysis.collect.collect`'s.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from flagsim.analysis.collect import collect
from flagsim.analysis.metrics import BUNDLE_UM, MEET_UM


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
