"""Diagnostics recorded at output cadence, and the dataset they make."""

from __future__ import annotations

import numpy as np
import xarray as xr

from flagsim.hydro import Disk, disk_quadrature, rs_velocity

ENERGY_KINDS = ("bend", "twist", "shear", "stretch")


class Recorder:
    """Every ``every`` steps, store positions, elastic energies and the flux through ``disk``."""

    def __init__(self, every: int, disk: Disk):
        self.every = every
        self.disk = disk
        self._quad = disk_quadrature(disk)
        self._normal = np.asarray(disk.normal, float)
        self.t: list[float] = []
        self.X: list[np.ndarray] = []
        self.energy: list[np.ndarray] = []
        self.flux: list[float] = []

    def __call__(self, sim) -> None:
        if self.t and sim.t <= self.t[-1]:
            return
        model = sim.model
        e = model.energy(sim.X, sim.D)  # also leaves this state's loads in model.g, model.m
        pts, w = self._quad
        u = rs_velocity(pts, sim.X, model.g, model.m, model.scene.eps, model.scene.fluid.viscosity)
        self.t.append(sim.t)
        self.X.append(sim.X.copy())
        self.energy.append(e.sum(axis=0))
        self.flux.append(float(w @ (u @ self._normal)))

    def dataset(self, scene) -> xr.Dataset:
        """Frames so far as a self-describing dataset (units in attributes)."""
        sizes = np.diff(scene.offsets)
        nf, npt = sizes.size, int(sizes.max())
        # Flagella with fewer points are padded with NaN; s is the longest one's.
        X = np.full((len(self.t), nf, npt, 3), np.nan)
        frames = np.asarray(self.X).reshape(len(self.t), scene.n_nodes, 3)
        for f in range(nf):
            X[:, f, : sizes[f]] = scene.view(frames.swapaxes(0, 1), f).swapaxes(0, 1)
        s = scene.view(scene.s, int(np.argmax(sizes)))
        energy = np.asarray(self.energy).reshape(-1, len(ENERGY_KINDS))
        return xr.Dataset(
            {
                "X": (
                    ("time", "flagellum", "point", "xyz"),
                    X,
                    {"units": "um", "long_name": "centreline position"},
                ),
                "energy": (
                    ("time", "kind"),
                    energy,
                    {"units": "g um2 s-2", "long_name": "elastic energy, Eq. (11)"},
                ),
                "flux": (
                    ("time",),
                    np.asarray(self.flux),
                    {
                        "units": "um3 s-1",
                        "long_name": "volumetric flux through the disk along its normal",
                    },
                ),
            },
            coords={
                "time": ("time", np.asarray(self.t), {"units": "s"}),
                "s": ("point", s, {"units": "um", "long_name": "arc length from the motor"}),
                "kind": ("kind", list(ENERGY_KINDS)),
                "xyz": ("xyz", ["x", "y", "z"]),
                "flagellum": ("flagellum", np.arange(nf)),
            },
            attrs={
                "flux_disk_center_um": list(self.disk.center),
                "flux_disk_normal": list(self.disk.normal),
                "flux_disk_radius_um": self.disk.radius,
            },
        )
