"""How hard a run's motors strain and wind their hooks, frame by frame: a Markdown table for
docs/modelling.md ("A hook sheared by its own motor") and docs/stability.md ("At the
extremes": a coarse hook wound against its motor).

    python experiments/hook_strain.py RESULT.h5 [--flagellum 0]

For a result recorded with ``output.triads=true``: per output time, the largest shear/
stretch strain of the flagellum's first segment (at its motor), the largest of its other
segments, the angle between the two triads of the first segment and the largest of the
others' (deg; the guard stops a run past 150: the discrete strains change branch near 180),
the share of shear + stretch in its elastic energy (a physical rod: well under
1 %), and the motor torque (pN nm).  The scene is rebuilt from the run's own config.
"""

from __future__ import annotations

import argparse

import numpy as np
import xarray as xr
from omegaconf import OmegaConf

from flagsim.analysis.metrics import frame_strains
from flagsim.config.build import build_scene_from, to_config
from flagsim.dynamics.rhs import Model
from flagsim.kernels.rod import energies
from flagsim.model.geometry import segment_turns

PN_NM = 1e-6  # g um^2/s^2 in pN nm


Row = tuple[float, float, float, float, float, float, float]


def rows(ds: xr.Dataset, f: int) -> list[Row]:
    """(t s, motor segment's strain, largest other strain, motor segment's turn deg, largest
    other turn deg, shear+stretch share, torque pN nm) per frame after the first."""
    if "D" not in ds:
        raise SystemExit("the result has no triads: rerun with output.triads=true")
    cfg = OmegaConf.to_container(OmegaConf.create(str(ds.attrs["config"])), resolve=True)
    model = Model(build_scene_from(to_config(cfg)))
    sc = model.scene
    first, last = int(sc.offsets[f]) - f, int(sc.offsets[f + 1]) - f - 1  # its segments
    out = []
    for k in range(1, ds.time.size):
        omega, sigma = frame_strains(ds, sc, k)
        e = energies(omega, sigma, sc.a, sc.b, model.omega0, sc.ds)[first:last]
        size = np.abs(sigma[first:last]).max(axis=1)
        D = ds.D.values[k].reshape(-1, 3, 3)
        turn = segment_turns(D, sc.seg[first:last])
        share = (e[:, 2] + e[:, 3]).sum() / e.sum()
        torque = float(ds.motor_torque.values[k, f]) / PN_NM
        row = (float(ds.time[k]), size[0], size[1:].max(), turn[0], turn[1:].max(), share, torque)
        out.append(row)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("result")
    parser.add_argument("--flagellum", type=int, default=0)
    args = parser.parse_args()
    with xr.open_dataset(args.result, engine="h5netcdf") as ds:
        table = rows(ds.load(), args.flagellum)
    head = [
        "t (s)",
        "motor segment's strain",
        "largest other",
        "motor segment's turn (deg)",
        "largest other",
        "shear + stretch",
        "torque (pN nm)",
    ]
    print("| " + " | ".join(head) + " |")
    print("|---" * len(head) + "|")
    for t, motor, other, turn, other_turn, share, torque in table:
        print(
            f"| {t:.3f} | {motor:.4f} | {other:.4f} | {turn:.1f} | {other_turn:.1f} "
            f"| {share:.2%} | {torque:.3g} |"
        )


if __name__ == "__main__":
    main()
