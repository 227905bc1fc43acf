"""Measuring a helix from points: axis, radius and pitch (test helper)."""

import numpy as np


def fit_helix(X: np.ndarray):
    """Axis direction, axis point, radius and signed pitch (< 0 left-handed) of points X.

    The axis is perpendicular to every second difference of a uniform helix; the radius
    comes from a circle fit in the plane across it, the pitch from the rise per turn.
    """
    dd = np.diff(X, 2, axis=0)
    a = np.linalg.svd(dd)[2][-1]
    if a @ (X[-1] - X[0]) < 0:
        a = -a
    e1 = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    xy = np.c_[X @ e1, X @ e2]
    A = np.c_[2 * xy, np.ones(len(xy))]
    sol = np.linalg.lstsq(A, (xy**2).sum(1), rcond=None)[0]
    c = sol[:2]
    radius = np.sqrt(sol[2] + c @ c)
    turn = np.unwrap(np.arctan2(xy[:, 1] - c[1], xy[:, 0] - c[0]))
    pitch = 2 * np.pi * np.polyfit(turn, X @ a, 1)[0]
    point = c[0] * e1 + c[1] * e2
    return a, point, radius, pitch
