"""The flow a flagellum's loads drive beside it, split by what applies them: how a motor
model acts on a neighbour's hook (docs/modelling.md, "Motor"); and the loads
a fixed shape needs to turn rigidly, to tell the discrete hydrodynamics of a scene's
geometry from its dynamics (docs/accuracy.md)."""

from __future__ import annotations

import numpy as np

from flagsim.dynamics.rhs import Model
from flagsim.hydro import rs_velocity
from flagsim.kernels.stokes import dense_mobility


def lateral_flow(model: Model, X: np.ndarray, radius: float, heights: list[float]) -> list[dict]:
    """The flow beside the first flagellum at 8 points on a circle of ``radius`` (um) about
    its motor axis at each of ``heights`` (um up the axis from the motor): the radial,
    azimuthal (positive with a CCW motor's turn) and axial velocity (um/s, means over the 8),
    split into what the tether's reaction drives ("reaction": the motor node's load, or the
    cell body's; nothing with the anchored motor) and the rest of the loads ("rest").
    ``model`` holds the loads of positions X (after :meth:`Model.loads`)."""
    sc, motor, axis = model.scene, model.scene.flagella[0].motor, _axis(model)
    e1 = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    phi = np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False)
    radial = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
    around = np.cross(axis, radial)
    parts = model.load_parts()
    split = {
        "reaction": [(X, *parts["motor"], sc.eps), *model.sources(X)[1:]],
        "rest": [(X, *_rest(parts), sc.eps)],
    }
    rows = []
    for h in heights:
        points = np.asarray(motor.position) + h * axis + radius * radial
        for name, sources in split.items():
            u = sum(rs_velocity(points, *src, sc.fluid.viscosity) for src in sources)
            rows.append(
                {
                    "height_um": h,
                    "part": name,
                    "radial_um_s": float(np.mean((u * radial).sum(1))),
                    "azimuthal_um_s": float(np.mean((u * around).sum(1))),
                    "axial_um_s": float(np.mean(u @ axis)),
                }
            )
    return rows


def rod_axial_force(model: Model) -> float:
    """The first flagellum's axial force on the fluid (pN), the tether's reaction left out."""
    g, _ = _rest(model.load_parts())
    return float(g[: model.scene.offsets[1]].sum(0) @ _axis(model) * 1e3)


def motor_torque(model: Model) -> float:
    """The first motor's twisting moment in its first segment (pN nm)."""
    sc = model.scene
    return float(sc.a[0, 2] * (model.omega0[0, 2] - model.omega[0, 2]) * 1e6)


def _axis(model: Model) -> np.ndarray:
    """The first motor's unit axis."""
    axis = np.asarray(model.scene.flagella[0].motor.axis, float)
    return axis / np.linalg.norm(axis)


def _rest(parts: dict) -> tuple[np.ndarray, np.ndarray]:
    """Force and torque of every load but the tether's reaction (hook, filament, contact)."""
    g, m = (sum(parts[k][i] for k in ("hook", "filament", "contact")) for i in (0, 1))
    return g, m


def rigid_rotation_loads(
    X: np.ndarray, eps: float, mu: float, centre: np.ndarray, axis: np.ndarray, rate: float
) -> tuple[np.ndarray, np.ndarray]:
    """Force and torque (N, 3) each blob at X (um) applies to the fluid when all of them turn
    as one rigid body at ``rate`` (Hz) about ``axis`` through ``centre``: node velocities
    Omega x (X - centre), angular velocities Omega, solved on the dense regularized mobility
    (6N unknowns: a few thousand nodes at most)."""
    omega = 2.0 * np.pi * rate * np.asarray(axis, float) / np.linalg.norm(axis)
    target = np.empty((X.shape[0], 6))
    target[:, :3] = np.cross(omega, X - np.asarray(centre, float))
    target[:, 3:] = omega
    M = dense_mobility(np.ascontiguousarray(X, dtype=np.float64), eps, mu)
    loads = np.linalg.solve(M, target.ravel()).reshape(-1, 6)
    return loads[:, :3], loads[:, 3:]


def resampled(s: np.ndarray, X: np.ndarray, keep_below: float, ds: float) -> np.ndarray:
    """The polyline X(s) (one rod, um) through new nodes: those with s < ``keep_below`` as
    they are (the hook), then evenly spaced, about ``ds`` (um) apart, from there to the tip."""
    start = max(keep_below, s[0])
    n = max(1, round((s[-1] - start) / ds))
    grid = np.concatenate([s[s < start - 1e-9], np.linspace(start, s[-1], n + 1)])
    return np.stack([np.interp(grid, s, X[:, c]) for c in range(3)], axis=1)
