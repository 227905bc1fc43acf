"""``flagsim-movie``: an MP4 of a run's 3-D motion, like the paper's supplemental movies.

    flagsim-movie outputs/.../result.h5 -o movie.mp4 --fps 25

The movie is :func:`flagsim.analysis.movie.write_movie`'s.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from flagsim.analysis.movie import write_movie


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(
        prog="flagsim-movie",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("result", type=Path)
    p.add_argument("-o", "--output", type=Path, help="MP4 file (default: beside the result)")
    p.add_argument("--fps", type=int, default=25)
    a = p.parse_args(argv)
    out = write_movie(a.result, a.output or a.result.with_suffix(".mp4"), a.fps)
    print(f"flagsim-movie: wrote {out}")


if __name__ == "__main__":
    main()
