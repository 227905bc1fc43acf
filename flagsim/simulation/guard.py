"""Stop a run that is blowing up, saying where and what to change."""

from __future__ import annotations

import math

import numpy as np

from flagsim.dynamics.steppers import BlowupError
from flagsim.kernels.rod import energies
from flagsim.model.geometry import segment_turns
from flagsim.model.scene import hook_segments

__all__ = ["BlowupError", "BlowupGuard"]


# A rod at rest or turning holds almost all of its elastic energy in bend and twist (a
# spinning-up 9 um flagellum: shear + stretch ~1e-4 of it); an unstable step that saturates
# instead of diverging ("bounded garbage": strains ~0.3, fluxes of thousands of um^3/s) puts
# ~97 % of it into shear and stretch.
MAX_SHEAR_STRETCH_SHARE = 0.5
ENERGY_FLOOR = 1e-12  # g um^2/s^2: below it the shares are round-off
# The two triads of one segment turned this far apart: past what one segment of the rod
# represents, and near 180 deg its discrete strains change branch, a jump no step removes.
# A coarse pair's hooks bent and wound against their motors got there by 0.04 s (two
# flagella 1.2 um apart at ds = 0.1 um, from 20 deg at rest), and Euler ran on through it.
# At the paper's spacing a segment turns a few degrees.
MAX_SEGMENT_TURN_DEG = 150.0
# Simulated time between two checks at most: that pair's wound hook turned from 146 deg to
# past 180 within 2 ms (two checks of 100 implicit steps, where it read 73 deg, wrapped);
# checked each 0.1 ms it cannot pass 150 unseen.
MAX_CHECK_INTERVAL_S = 1e-4


def check_interval(dt: float, output_every: int) -> int:
    """Steps between two checks of the guard at step dt (s): at every output frame, every
    100 steps and every MAX_CHECK_INTERVAL_S at most."""
    return max(1, min(output_every, 100, int(MAX_CHECK_INTERVAL_S / dt)))


class BlowupGuard:
    """Every ``every`` steps check the state is finite, shear/stretch stay below
    ``max_strain``, no segment's triads turn more than MAX_SEGMENT_TURN_DEG apart, and shear +
    stretch hold less than MAX_SHEAR_STRETCH_SHARE of the elastic energy.

    Uses the strains the last right-hand side left in the model and one pass over the
    state's triads, so it costs almost nothing.
    """

    def __init__(self, every: int, max_strain: float = 1.0):
        self.every = every
        self.max_strain = max_strain

    def __call__(self, sim) -> None:
        model = sim.model
        bad_x = ~np.isfinite(sim.state.X).all(axis=1)
        strain = np.abs(model.sigma).max(axis=1)
        bad_s = ~(strain <= self.max_strain)
        sc = model.scene
        turn = segment_turns(sim.state.D, sc.seg)
        bad_t = ~(turn <= MAX_SEGMENT_TURN_DEG)
        if not (bad_x.any() or bad_s.any() or bad_t.any()):
            e = energies(model.omega, model.sigma, sc.a, sc.b, model.omega0, sc.ds).sum(axis=0)
            share = (e[2] + e[3]) / max(e.sum(), ENERGY_FLOOR)
            if share > MAX_SHEAR_STRETCH_SHARE:
                sim.stop_reason = "blew up"
                raise BlowupError(
                    f"simulation went unstable at t = {sim.t:.6g} s (step {sim.step}): shear and "
                    f"stretch hold {share:.0%} of the elastic energy (a physical rod: under 1 %), "
                    "the signature of a step past the stability limit that saturates instead of "
                    f"diverging: reduce solver.dt (now {sim.dt:.3g} s), for example halve it.  "
                    "Frames up to here are kept."
                )
            return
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
            k = int(np.flatnonzero(bad_s)[0]) if bad_s.any() else int(np.nanargmax(turn))
            node = int(sc.seg[k])
            what = (
                f"shear/stretch strain {strain[k]:.3g} > {self.max_strain}"
                if bad_s[k]
                else f"the triads of one segment {turn[k]:.0f} deg apart (> "
                f"{MAX_SEGMENT_TURN_DEG:.0f}: past what one segment represents)"
            )
            advice = (
                "Either the step is unstable (reduce solver.dt, for example halve it) or the "
                "rod itself folds there, as a coarse or soft hook can after a motor reversal: "
                "if a smaller step stops at the same place, refine discretization.ds, stiffen "
                "the hook, or raise solver.max_strain."
            )
        f = int(np.searchsorted(sc.offsets, node, side="right") - 1)
        # a fold of the hook alone (an unstable step strains the whole rod at once)
        bad_nodes = sc.seg[np.flatnonzero(bad_s | bad_t)] - sc.offsets[f]
        on_hook = not bad_x.any() and bool(
            np.all((0 <= bad_nodes) & (bad_nodes <= hook_segments(sc, f)))
        )
        if on_hook and _point_motor_over_hook(sc, f):
            advice = _point_motor_advice(sc, f)
        # recorded in the result (run_status), so a sweep table can tell the two apart
        sim.stop_reason = "hook folded" if on_hook else "blew up"
        raise BlowupError(
            f"simulation blew up at t = {sim.t:.6g} s (step {sim.step}): {what} on flagellum "
            f"{f}, node {node - sc.offsets[f]}.  {advice}  Frames up to here are kept."
        )


def _point_motor_over_hook(scene, f: int) -> bool:
    """Whether flagellum ``f``'s motor puts its tether's reaction into the fluid at its own
    node (the point motor) with a blob wider than the hook, so that it acts on the hook."""
    fl = scene.flagella[f]
    motor = fl.motor
    return (
        motor is not None
        and motor.tether_reaction_on_fluid
        and motor.body_radius == 0
        and scene.eps > fl.hook_length
    )


def _point_motor_advice(scene, f: int) -> str:
    # Measured (docs/modelling.md, "A hook sheared by its own motor"): at eps = 5.5 ds on a
    # 10.5 um filament the paper's Euler step settles at a 12 % shear of the motor's
    # segment and 5e4 pN nm; with a cell body the same rod holds 0.09 % and 2.3e3 pN nm.
    hook = scene.flagella[f].hook_length
    body = max(0.5, math.ceil(scene.eps * 10) / 10)  # a body smaller than the blob is refused
    return (
        "The point motor is the likely cause: its tether's reaction enters the fluid at the "
        f"motor node's own blob (eps = {scene.eps:.3g} um, over the whole {hook:.3g} um hook), "
        "where it turns the fluid against the hook, and at large blobs the hook shears "
        "instead of turning (docs/modelling.md, 'A hook sheared by its own motor').  Rerun "
        f"with the reaction on a cell body (motor.body_radius={body:.3g}) or kept out of the fluid "
        "(motor.tether_reaction_on_fluid=false), or with a smaller blob "
        "(discretization.eps_over_ds); if the hook folds there too, it folds."
    )
