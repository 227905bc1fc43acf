"""Where the motors sit and where they point: the paper's layouts as functions.

Each returns a list of (position um, unit axis) placements, one per flagellum.
"""

from __future__ import annotations

import math

import numpy as np

from flagsim.model.motor import align_z

Placement = tuple[tuple[float, float, float], tuple[float, float, float]]
UP = (0.0, 0.0, 1.0)


def single() -> list[Placement]:
    """One motor at the origin turning about +z (Figs. 4-7)."""
    return [((0.0, 0.0, 0.0), UP)]


def ring(n: int, radius: float) -> list[Placement]:
    """``n`` motors evenly on a circle of ``radius`` in the xy plane, axes +z (Figs. 8-9)."""
    return [
        ((radius * math.cos(2 * math.pi * i / n), radius * math.sin(2 * math.pi * i / n), 0.0), UP)
        for i in range(n)
    ]


def angled(separation: float, half_angle: float) -> list[Placement]:
    """Two motors ``separation`` apart on x whose axes make 2 ``half_angle`` (degrees).

    half_angle > 0 splays the axes apart, < 0 turns them toward each other; 0 is the
    parallel pair of Fig. 10, > 0 the setting of Fig. 11.
    """
    phi = math.radians(half_angle)
    return [
        ((-separation / 2, 0.0, 0.0), (-math.sin(phi), 0.0, math.cos(phi))),
        ((separation / 2, 0.0, 0.0), (math.sin(phi), 0.0, math.cos(phi))),
    ]


def central(tip: np.ndarray, tilt: float, tip_distance: float) -> list[Placement]:
    """Three motors around a central one (Figs. 12-14); the central one is the last.

    The outer axes lean ``tilt`` degrees away from the centre (toward it if negative); the
    outer motors sit on the circle that puts their tips, on average, ``tip_distance`` um from
    the central tip.  ``tip`` is the free end of the reference flagellum in its motor frame.
    """
    th = math.radians(tilt)

    def outer(rho: float) -> list[Placement]:
        out = []
        for i in range(3):
            a = 2 * math.pi * i / 3
            radial = np.array([math.cos(a), math.sin(a), 0.0])
            axis = math.sin(th) * radial + math.cos(th) * np.array(UP)
            out.append((tuple(rho * radial), tuple(axis)))
        return out

    def mean_distance(rho: float) -> float:
        return float(
            np.mean(
                [
                    np.linalg.norm(np.asarray(p) + align_z(np.asarray(ax)) @ tip - tip)
                    for p, ax in outer(rho)
                ]
            )
        )

    lo, hi = 0.0, tip_distance + 2 * np.linalg.norm(tip)
    if mean_distance(lo) > tip_distance:
        raise ValueError(
            f"scene.tip_distance = {tip_distance} um cannot be reached with scene.tilt = "
            f"{tilt} deg: even motors at the centre put the tips {mean_distance(lo):.3g} um apart"
        )
    for _ in range(60):  # bisection: the distance grows with the motor radius
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mean_distance(mid) < tip_distance else (lo, mid)
    return [*outer(0.5 * (lo + hi)), ((0.0, 0.0, 0.0), UP)]
