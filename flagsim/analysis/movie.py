"""An MP4 of a run's 3-D motion, like the paper's supplemental movies (``flagsim-movie``).

Flagella are coloured by torsion (blue left-handed, red right-handed, as in Fig. 5);
tracers, if recorded, are grey dots.  Uses the ffmpeg that ships with imageio-ffmpeg.
"""

from __future__ import annotations

from pathlib import Path

import imageio_ffmpeg
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib import animation
from mpl_toolkits.mplot3d.art3d import Line3DCollection


def write_movie(result: Path, out: Path, fps: int = 25, dpi: int = 80) -> Path:
    """Render every frame of ``result`` into the MP4 ``out``."""
    plt.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
    with xr.open_dataset(result, engine="h5netcdf") as ds:
        X = ds.X.values
        torsion = ds.torsion.values
        time = ds.time.values
        tracers = ds.tracers.values if "tracers" in ds else None
    fig = plt.figure(figsize=(5, 7))
    ax = fig.add_subplot(projection="3d")
    lo, hi = np.nanmin(X, axis=(0, 1, 2)), np.nanmax(X, axis=(0, 1, 2))
    span = max(hi - lo) / 2
    mid = (hi + lo) / 2
    ax.set(
        xlim=(mid[0] - span / 2, mid[0] + span / 2),
        ylim=(mid[1] - span / 2, mid[1] + span / 2),
        zlim=(lo[2], hi[2]),
        xlabel="x (um)",
        ylabel="y (um)",
        zlabel="z (um)",
    )
    ax.set_box_aspect((1, 1, 2))
    lines = [Line3DCollection([], cmap="coolwarm", linewidths=2) for _ in range(X.shape[1])]
    for ln in lines:
        ln.set_clim(-5, 5)
        ax.add_collection(ln)
    dots = ax.plot([], [], [], ".", color="0.6", ms=3)[0] if tracers is not None else None
    title = ax.set_title("")

    def draw(i):
        for f, ln in enumerate(lines):
            pts = X[i, f][np.isfinite(X[i, f, :, 0])]
            ln.set_segments(np.stack([pts[:-1], pts[1:]], axis=1))
            ln.set_array(torsion[i, f, : len(pts) - 1])
        if dots is not None:
            dots.set_data_3d(*tracers[i].T)
        title.set_text(f"t = {time[i]:.4f} s")
        return [*lines, title]

    anim = animation.FuncAnimation(fig, draw, frames=len(time), blit=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=animation.FFMpegWriter(fps=fps), dpi=dpi)
    plt.close(fig)
    return out
