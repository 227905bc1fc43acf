"""How large a forward-Euler step a scene can take.

Explicit stepping of the rod in regularized Stokes flow is limited by its stiffest local
modes (NUMERICS.md; the far field is smooth).  Fitted to measured limits on this code
(`flagsim.dynamics.stability` docstring table, docs/stability.md), with mu the viscosity,
eps the blob, b the largest shear/stretch modulus and a the largest bend/twist modulus:

    stretch/shear:  dt < 27 mu eps^2 / b
    bend/twist:     dt < 4.3 mu eps^4 / a
    motor node whose reaction the tether absorbs (tether_reaction_on_fluid = false) or a
    cell body carries (body_radius > 0):
                    dt < 4 pi mu eps ds / b   (node 1's pull is not balanced in the fluid)

The coefficients fit the edges of a spinning-up 3 um flagellum over 2000 steps (within 10 %
over ds, eps and the moduli: `python benchmarks/run.py stability`, docs/stability.md).
A 9 um flagellum's edge is lower: at ds = 0.06 um, 0.94 of the fit gives bounded garbage, not a
blow-up (docs/stability.md), so the limit enforced is SAFETY = 0.85 of the fit; a 9 um
flagellum holds at 0.95 of that and not at 1.3 (tests/test_stability.py).  At the paper's
resolution that is 1.27e-7 s: its 1.25e-7 s is just below.
"""

from __future__ import annotations

import math

import numpy as np

from flagsim.model.scene import Scene

SAFETY = 0.85


def euler_limit(scene: Scene) -> tuple[float, str]:
    """The largest forward-Euler step (s) flagsim allows, and the mode that sets it."""
    mu, eps = scene.fluid.viscosity, scene.eps
    b = float(np.max(scene.b))
    a = float(np.max(scene.a))
    limits = {
        "stretch/shear": 27.0 * mu * eps**2 / b,
        "bend/twist": 4.3 * mu * eps**4 / a,
    }
    unbalanced = [  # the reaction not at the motor node's own blob
        fl.motor is not None and (not fl.motor.tether_reaction_on_fluid or fl.motor.body_radius > 0)
        for fl in scene.flagella
    ]
    if any(unbalanced):
        limits["unbalanced motor node"] = 4.0 * math.pi * mu * eps * float(scene.ds.min()) / b
    mode = min(limits, key=limits.get)
    return SAFETY * limits[mode], mode


def implicit_gain(block: int, ds: float, eps: float) -> float:
    """How many times Euler's limit the implicit stepper with blocks of ``block`` nodes takes.

    What counts is the block's length in blobs, x = block ds / eps: the stiff modes are a few
    eps long (NUMERICS.md).  12 x^2.7, fitted below the edges measured with `python
    benchmarks/run.py stability --implicit` (docs/stability.md): 3 and 9 um flagella
    spinning up at the paper's physics with blocks of 4, 8, 16 nodes, and 9 um at ds = 0.06
    um; the fit is 0.63-0.83 of every measured edge.
    """
    return 12.0 * (block * ds / eps) ** 2.7


def step_limit(scene: Scene, integrator: str, block: int = 32) -> tuple[float, str]:
    """The largest step (s) flagsim allows ``integrator`` on ``scene``, and what sets it."""
    limit, mode = euler_limit(scene)
    if integrator == "implicit":
        gain = implicit_gain(block, float(scene.ds.min()), scene.eps)
        return gain * limit, f"{mode} modes beyond blocks of {block} nodes"
    return limit, f"{mode} modes"
