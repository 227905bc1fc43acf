"""An MP4 of a run's 3-D motion, like the paper's supplemental movies (``flagsim-movie``).

Flagella are coloured by torsion (blue left-handed, red right-handed, as in Fig. 5);
tracers, if recorded, are grey dots; a cell body (``body_center``, ``body_quaternion``) is
a grey mesh of its meridians and parallels, and the view follows it.  Uses the ffmpeg that
ships with imageio-ffmpeg.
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
from omegaconf import OmegaConf

from flagsim.config.build import to_config
from flagsim.dynamics.body import quaternion_matrix
from flagsim.model.body import Shape


def body_mesh(shape: Shape, meridians: int = 12, parallels: int = 9) -> np.ndarray:
    """Segments (K, 2, 3) um of the body's meridians and parallels, in its body frame."""
    t = np.linspace(0.0, 1.0, 4 * parallels + 1)
    rho, z = shape.profile(t)
    phi = np.linspace(0.0, 2 * np.pi, 4 * meridians + 1)
    ring = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    out = []
    for a in phi[:-1:4]:  # meridians: rear pole to front
        line = np.stack([rho * np.cos(a), rho * np.sin(a), z], axis=1)
        out.append(np.stack([line[:-1], line[1:]], axis=1))
    for k in range(4, t.size - 1, 4):  # parallels
        line = np.column_stack([rho[k] * ring, np.full(phi.size, z[k])])
        out.append(np.stack([line[:-1], line[1:]], axis=1))
    return np.concatenate(out)


def body_frames(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The body's mesh (body frame), centres (time, 3) and rotations (time, 3, 3), or None."""
    if "body_center" not in ds:
        return None
    config = to_config(OmegaConf.create(str(ds.attrs["config"])))
    rotations = np.array([quaternion_matrix(q) for q in ds.body_quaternion.values])
    return body_mesh(config.body.shape_model()), ds.body_center.values, rotations


def write_movie(result: Path, out: Path, fps: int = 25, dpi: int = 80) -> Path:
    """Render every frame of ``result`` into the MP4 ``out``."""
    plt.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
    with xr.open_dataset(result, engine="h5netcdf") as ds:
        X = ds.X.values
        torsion = ds.torsion.values
        time = ds.time.values
        tracers = ds.tracers.values if "tracers" in ds else None
        body = body_frames(ds)
    # the view's centre: fixed, or a swimming body's centre, framing the cell about it
    centre = body[1] if body is not None else np.zeros((len(time), 3))
    rel = X - centre[:, None, None, :]
    lo, hi = np.nanmin(rel, axis=(0, 1, 2)), np.nanmax(rel, axis=(0, 1, 2))
    if body is not None:
        lo = np.minimum(lo, body[0].min(axis=(0, 1)))
        hi = np.maximum(hi, body[0].max(axis=(0, 1)))
    half = max(hi - lo) / 4
    mid = (hi + lo) / 2
    fig = plt.figure(figsize=(5, 7))
    ax = fig.add_subplot(projection="3d")
    ax.set(xlabel="x (um)", ylabel="y (um)", zlabel="z (um)")
    ax.set_box_aspect((1, 1, 2))
    lines = [Line3DCollection([], cmap="coolwarm", linewidths=2) for _ in range(X.shape[1])]
    for ln in lines:
        ln.set_clim(-5, 5)
        ax.add_collection(ln)
    mesh = Line3DCollection([], colors="0.55", linewidths=0.6)
    if body is not None:
        ax.add_collection(mesh)
    dots = ax.plot([], [], [], ".", color="0.6", ms=3)[0] if tracers is not None else None
    title = ax.set_title("")

    def draw(i):
        c = centre[i] + mid
        ax.set(
            xlim=(c[0] - half, c[0] + half),
            ylim=(c[1] - half, c[1] + half),
            zlim=(centre[i][2] + lo[2], centre[i][2] + hi[2]),
        )
        for f, ln in enumerate(lines):
            pts = X[i, f][np.isfinite(X[i, f, :, 0])]
            ln.set_segments(np.stack([pts[:-1], pts[1:]], axis=1))
            ln.set_array(torsion[i, f, : len(pts) - 1])
        if body is not None:
            mesh.set_segments(body[1][i] + body[0] @ body[2][i].T)
        if dots is not None:
            dots.set_data_3d(*tracers[i].T)
        title.set_text(f"t = {time[i]:.4f} s")
        return [*lines, mesh, title]

    anim = animation.FuncAnimation(fig, draw, frames=len(time), blit=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=animation.FFMpegWriter(fps=fps), dpi=dpi)
    plt.close(fig)
    return out
