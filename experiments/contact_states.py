"""States just before first contact, at `resolution=quick`, for the test that runs every
multi-flagella experiment through its first contact.

    python experiments/contact_states.py            # all (about 8 min on 2 cores)
    python experiments/contact_states.py fig11      # one

Each experiment (one point of a sweep) runs as a `flagsim` job in results/contact_states/
NAME (resume=true) with triads recorded every 1 ms, until ``limit`` s; the frame ``lead`` s
before the first frame with a contact force is written to tests/data/quick_contact_NAME.npz
(X, D, t, the overrides and the contact time).  Fig. 13 is Fig. 12 until its polymorphs
start at 0.7 s, so it shares Fig. 12's state.  ``tests/test_extremes.py`` runs each state
past its contact.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np
import xarray as xr

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = {  # name: (overrides, limit s)
    "fig8": (["experiment=fig8"], 0.3),
    "fig10": (
        ["experiment=fig10", "flagellum.hook.length=0.06", "flagellum.hook.bend_ratio=0.1"],
        0.3,
    ),
    # the sweep's corner most likely to touch: the smallest angle, the softest hook
    "fig11": (
        ["experiment=fig11", "scene.half_angle=5", "flagellum.hook.bend_ratio=0.0125"],
        0.4,
    ),
    # with the cell body (the experiments' default) the flagella first
    # touch later than with the point motor (Fig. 12 at quick: 0.215 s against 0.11 s)
    "fig12": (["experiment=fig12"], 0.4),
}
COMMON = ["resolution=quick", "tracers.count=0", "output.triads=true", "output.every=1e-3"]


def contact_state(name: str, out: Path, lead: float = 3e-3) -> Path | None:
    """Run ``name`` to its first contact and store the state ``lead`` s before it."""
    overrides, limit = EXPERIMENTS[name]
    job = out / name
    args = [*overrides, *COMMON, f"t_end={limit}", "output.progress=false"]
    cmd = [sys.executable, "-m", "flagsim.cli.main", *args, f"hydra.run.dir={job}", "resume=true"]
    subprocess.run(cmd, check=True)
    with xr.open_dataset(job / "result.h5", engine="h5netcdf") as ds:
        touching = np.flatnonzero((ds.contact_force.values > 0).any(axis=1))
        if touching.size == 0:
            print(f"{name}: no contact by t = {float(ds.time[-1]):.3g} s")
            return None
        first = int(touching[0])
        t_contact = float(ds.time[first])
        frame = ds.isel(time=max(0, first - round(lead / 1e-3))).load()
    X, D = frame.X.values.reshape(-1, 3), frame.D.values.reshape(-1, 3, 3)
    valid = np.isfinite(X[:, 0])
    path = ROOT / "tests" / "data" / f"quick_contact_{name}.npz"
    np.savez_compressed(
        path,
        X=X[valid],
        D=D[valid],
        t=float(frame.time),
        t_contact=t_contact,
        overrides=np.array(overrides),
    )
    print(f"{name}: first contact at {t_contact:.3f} s; {path.name} at {float(frame.time):.3f} s")
    return path


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("names", nargs="*", help=f"any of {', '.join(EXPERIMENTS)} (default: all)")
    p.add_argument("--out", type=Path, default=Path("results/contact_states"))
    args = p.parse_args(argv)
    if unknown := sorted(set(args.names) - set(EXPERIMENTS)):
        p.error(f"no experiment {', '.join(unknown)}; choose from {', '.join(EXPERIMENTS)}")
    for name in args.names or EXPERIMENTS:
        contact_state(name, args.out)


if __name__ == "__main__":
    main()
