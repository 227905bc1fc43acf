"""How large a forward-Euler step a scene can take.

Explicit stepping of the rod in regularized Stokes flow is limited by its stiffest local
modes (NUMERICS.md; the far field is smooth).  Fitted to measured limits on this code
(`flagsim.dynamics.stability` docstring table, docs/stability.md), with mu the viscosity,
eps the blob, b the largest shear/stretch modulus and a the largest bend/twist modulus:

    stretch/shear:  dt < 27 mu eps^2 / b
    bend/twist:     dt < 4.3 mu eps^4 / a
    motor node whose reaction the tether absorbs (tether_reaction_on_fluid = false):
                    dt < 4 pi mu eps ds / b   (node 1's pull is not balanced in the fluid)

Measured edges (2000 steps of a spinning-up 3 um flagellum, paper moduli): ds, eps ->
dt_max: 0.1, 0.35 -> 4.2e-6 s; 0.1, 0.175 -> 0.97e-6; 0.1, 0.7 -> 1.9e-5; 0.06, 0.21 ->
1.45e-6; 0.05, 0.35 -> 4.1e-6; 0.03, 0.105 -> 1.5e-7 (the paper's 1.25e-7 s is just below).
"""

from __future__ import annotations

import math

import numpy as np

from flagsim.model.scene import Scene


def euler_limit(scene: Scene) -> tuple[float, str]:
    """The estimated largest stable forward-Euler step (s) and the mode that sets it."""
    mu, eps = scene.fluid.viscosity, scene.eps
    b = float(np.max(scene.b))
    a = float(np.max(scene.a))
    limits = {
        "stretch/shear": 27.0 * mu * eps**2 / b,
        "bend/twist": 4.3 * mu * eps**4 / a,
    }
    absorbed = [
        fl.motor is not None and not fl.motor.tether_reaction_on_fluid for fl in scene.flagella
    ]
    if any(absorbed):
        limits["unbalanced motor node"] = 4.0 * math.pi * mu * eps * float(scene.ds.min()) / b
    mode = min(limits, key=limits.get)
    return limits[mode], mode
