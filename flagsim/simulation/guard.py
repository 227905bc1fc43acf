"""Stop a run that is blowing up, saying where and what to change."""

from __future__ import annotations

import numpy as np

from flagsim.dynamics.steppers import BlowupError
from flagsim.model.scene import hook_segments

__all__ = ["BlowupError", "BlowupGuard"]


class BlowupGuard:
    """Every ``every`` steps check the state is finite and shear/stretch stay below ``max_strain``.

    Uses the strains the last right-hand side left in the model, so it costs almost nothing.
    """

    def __init__(self, every: int, max_strain: float = 1.0):
        self.every = every
        self.max_strain = max_strain

    def __call__(self, sim) -> None:
        model = sim.model
        bad_x = ~np.isfinite(sim.state.X).all(axis=1)
        strain = np.abs(model.sigma).max(axis=1)
        bad_s = ~(strain <= self.max_strain)
        if not (bad_x.any() or bad_s.any()):
            return
        sc = model.scene
        if bad_x.any():
            node = int(np.flatnonzero(bad_x)[0])
            what = "a non-finite position"
            advice = (
                f"The time step dt = {sim.dt:.3g} s is probably past the explicit stability "
                "limit: reduce solver.dt (for example halve it) or enlarge the blob."
            )
            touched = model.last_contact_t
            if touched is not None and sim.t - touched <= 100 * self.every * sim.dt:
                advice += (
                    f"  The flagella were in contact (t = {touched:.6g} s): the repulsion "
                    "stiffens the system beyond the estimated limit, which covers the rods "
                    "only (docs/stability.md); halve solver.dt or use "
                    "solver.integrator=adaptive, which finds the smaller step by itself."
                )
        else:
            node = int(sc.seg[np.flatnonzero(bad_s)[0]])
            what = f"shear/stretch strain {strain[bad_s][0]:.3g} > {self.max_strain}"
            advice = (
                "Either the step is unstable (reduce solver.dt, for example halve it) or the "
                "rod itself folds there, as a coarse or soft hook can after a motor reversal: "
                "if a smaller step stops at the same place, refine discretization.ds, stiffen "
                "the hook, or raise solver.max_strain."
            )
        f = int(np.searchsorted(sc.offsets, node, side="right") - 1)
        # a fold of the hook alone (an unstable step strains the whole rod at once)
        bad_nodes = sc.seg[np.flatnonzero(bad_s)] - sc.offsets[f]
        on_hook = not bad_x.any() and bool(
            np.all((0 <= bad_nodes) & (bad_nodes <= hook_segments(sc, f)))
        )
        # recorded in the result (run_status), so a sweep table can tell the two apart
        sim.stop_reason = "hook folded" if on_hook else "blew up"
        raise BlowupError(
            f"simulation blew up at t = {sim.t:.6g} s (step {sim.step}): {what} on flagellum "
            f"{f}, node {node - sc.offsets[f]}.  {advice}  Frames up to here are kept."
        )
