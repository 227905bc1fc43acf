"""flagsim's speed benchmarks, each printing the ratios it measures side by side.

    python benchmarks/run.py kernel --numpy          # one benchmark, with its options
    python benchmarks/run.py step --against HEAD~1   # this checkout against a revision
    python benchmarks/run.py --help                  # the benchmarks and their options

  kernel       pairs/s of the regularized Stokes sums: float32 against float64, against
               plain numpy (--numpy) and the GPU (--backend cuda)
  peak         scalar FMA throughput (to infer the clock and the FLOP peak)
  step         cost of a step, and what each modelled feature adds to the bare core
  split        one step split into kernel / rod / contact / output
  speedup      wall per simulated second: the default stepper against the paper's Euler
  substep      where an implicit substep goes, four flagella apart and in contact
  stability    largest stable step per integrator against the estimate (--implicit:
               the implicit stepper's, per block size; --plot PNG)
  integrators  error against cost of Euler and Heun
  swimmer      CPU time per simulated second of a free-swimming cell against the same
               flagella held, tethered on a cell body, and on point motors

Each prints a Markdown table of medians with the CPU it ran on.  ``--against REV`` times
the same benchmark on a git worktree of REV too (by REV's own benchmarks/, so each
checkout is timed through its own interface), alternating the two checkouts
``--rounds`` times (each in its own process, the same inputs), and adds the ratios of
this checkout's medians to REV's (new / old: below 1 a time got shorter, above 1 a rate
got higher).  Benchmarks run on the flagsim this script's checkout holds, not an
installed one.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import flagsim  # noqa: F401 - before numpy, which the benchmarks import: its one BLAS thread

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
BENCHMARKS = (
    "kernel", "peak", "step", "split", "speedup", "substep", "stability", "integrators", "swimmer"
)  # fmt: skip


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python benchmarks/run.py",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--against", metavar="REV", help="also time a git worktree of REV")
    p.add_argument("--rounds", type=int, default=3, help="alternations with --against")
    p.add_argument("--json", action="store_true", help=argparse.SUPPRESS)  # a worker's rows
    sub = p.add_subparsers(dest="name", required=True)
    for name in BENCHMARKS:
        module = _module(name)
        q = sub.add_parser(name, help=module.__doc__.split("\n")[0])
        module.add_arguments(q)
    return p


def _module(name: str):
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    return importlib.import_module(name)


def _options(a: argparse.Namespace) -> dict:
    return {k: v for k, v in vars(a).items() if k not in ("against", "rounds", "json", "name")}


def _rows_of(tree: Path, argv: list[str]) -> list[dict]:
    """The rows of one benchmark run on the flagsim of checkout ``tree`` by that
    checkout's own benchmark (this one's where it has none), in a process of its own."""
    env = os.environ | {"PYTHONPATH": str(tree)}
    script = tree / "benchmarks" / "run.py"
    out = subprocess.run(
        [sys.executable, str(script if script.exists() else Path(__file__)), "--json", *argv],
        env=env,
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    if out.returncode:
        sys.exit(f"{tree}: the benchmark failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.splitlines()[-1])


def _medians(runs: list[list[dict]]) -> list[dict]:
    """Row by row, the median of each numeric column over the runs (others as the first)."""
    out = []
    for rows in zip(*runs, strict=True):
        row = dict(rows[0])
        for k, v in row.items():
            if isinstance(v, float):
                row[k] = statistics.median(r[k] for r in rows)
        out.append(row)
    return out


def _ratios(new: list[dict], old: list[dict]) -> list[dict]:
    """new / old for every float column, the other columns kept to name the rows."""
    return [
        {k: (v / o[k] if isinstance(v, float) and o.get(k) else v) for k, v in n.items()}
        for n, o in zip(new, old, strict=True)
    ]


def _revision(tree: Path) -> str:
    rev = ["git", "-C", str(tree), "describe", "--always", "--dirty", "--abbrev=12"]
    return subprocess.run(rev, capture_output=True, text=True).stdout.strip() or "unknown"


def _against(rev: str, argv: list[str], rounds: int) -> tuple[list[dict], list[dict]]:
    """(this checkout's medians, REV's), the two alternated ``rounds`` times."""
    with tempfile.TemporaryDirectory(prefix="flagsim-benchmark-") as tmp:
        old = Path(tmp) / "old"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(old), rev],
                       check=True)  # fmt: skip
        try:
            print(f"# this checkout {_revision(ROOT)} against {rev} = {_revision(old)}")
            runs = {"new": [], "old": []}
            for i in range(rounds):
                order = (
                    (("new", ROOT), ("old", old)) if i % 2 == 0 else (("old", old), ("new", ROOT))
                )
                for label, tree in order:
                    runs[label].append(_rows_of(tree, argv))
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(old)],
                           check=False)  # fmt: skip
    return _medians(runs["new"]), _medians(runs["old"])


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    p = _parser()
    a = p.parse_args(argv)
    if a.json:  # a worker: rows as JSON on the last line
        print(json.dumps(_module(a.name).run(**_options(a)), default=float))
        return
    import numba
    import numpy as np

    from flagsim.analysis.markdown import markdown

    print(
        f"# {a.name}: {_cpu()}, {os.cpu_count()} cpus, numba {numba.__version__} "
        f"({numba.get_num_threads()} threads), numpy {np.__version__}"
    )
    if a.against is None:
        print(markdown(_module(a.name).run(**_options(a))))
        return
    benchmark = argv[argv.index(a.name) :]  # its name and options: the top-level ones precede
    new, old = _against(a.against, benchmark, a.rounds)
    print(f"\nthis checkout, medians of {a.rounds}:\n\n{markdown(new)}")
    print(f"{a.against}, medians of {a.rounds}:\n\n{markdown(old)}")
    print(f"new / old:\n\n{markdown(_ratios(new, old))}")


def _cpu() -> str:
    from _timing import cpu_model

    return cpu_model()


if __name__ == "__main__":
    main()
