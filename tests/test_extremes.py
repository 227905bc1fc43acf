"""At the extremes a run either gives sensible output or stops with a clear error."""

import itertools
import math
import re
from pathlib import Path

import numpy as np
import pytest

import flagsim
from flagsim.analysis.metrics import hook_angle_deg
from flagsim.config.build import ConfigError
from flagsim.simulation.guard import BlowupError

from .conftest import Stored, replay, stored

BASE = {
    "t_end": 0.01,
    "discretization": {"ds": 0.1},
    "solver": {"integrator": "euler", "dt": 1e-6},
    "output": {"every": 1e-3},
}
L3 = {"filament": {"length": 2.94}}


def sensible(ds):
    """Finite, nearly inextensible, and the motor node where the tether holds it."""
    X = ds.X.values
    finite = np.isfinite(X[:, :, :, 0])
    assert np.isfinite(ds.energy.values).all() and np.isfinite(ds.flux.values).all()
    seg = np.linalg.norm(np.diff(X, axis=2), axis=-1)
    seg = seg[np.isfinite(seg)]
    h = float(ds.attrs["ds_um"])
    assert np.all(np.abs(seg / h - 1) < 0.1)
    assert finite[:, :, 0].all()
    np.testing.assert_allclose(X[:, :, 0], X[:1, :, 0].repeat(X.shape[0], 0), atol=1e-12)


@pytest.mark.parametrize(
    "name, cfg",
    [
        ("hook a/80", {"flagellum": {**L3, "hook": {"bend_ratio": 1 / 80}}}),
        ("hook as stiff as the filament", {"flagellum": {**L3, "hook": {"bend_ratio": 1.0}}}),
        ("long soft hook", {"flagellum": {**L3, "hook": {"length": 0.3, "bend_ratio": 1 / 80}}}),
        ("300 Hz motor", {"flagellum": L3, "motor": {"rate": 300.0}}),
        ("0.5 um filament", {"flagellum": {"filament": {"length": 0.5}}}),
        pytest.param(
            "20 um filament",
            {"flagellum": {"filament": {"length": 20.0}}, "t_end": 0.003},
            marks=pytest.mark.slow,
        ),
        (  # anchored: the point motor's reaction, in a blob over the hook, winds the hook's
            # segment 150 deg against the motor by 5 ms (the guard stops it, naming the motor)
            "large blob, eps = 8 ds",
            {
                "flagellum": L3,
                "discretization": {"ds": 0.1, "eps_over_ds": 8},
                "motor": {"tether_reaction_on_fluid": False},
            },
        ),
        (  # a body smaller than that blob is refused: 0.5 um blew up within 0.1 ms
            "large blob on a cell body as wide",
            {
                "flagellum": L3,
                "discretization": {"ds": 0.1, "eps_over_ds": 8},
                "motor": {"body_radius": 0.8},
            },
        ),
        (
            "starting nearly in contact",
            {"flagellum": L3, "scene": {"layout": "parallel", "separation": 0.45}},
        ),
    ],
)
@pytest.mark.parametrize(
    "solver",
    [
        pytest.param({"integrator": "euler", "dt": 1e-6}, id="euler"),
        pytest.param({"integrator": "implicit", "dt": 1e-5}, id="implicit", marks=pytest.mark.slow),
    ],
)
def test_extreme_runs_are_sensible(name, cfg, solver):
    ds = flagsim.simulate({**BASE, **cfg, "solver": solver})
    assert ds.attrs["complete"] == 1, name
    sensible(ds)


def test_small_blob_is_refused_with_the_step_it_needs():
    with pytest.raises(ConfigError, match=r"stability limit .* solver\.dt <="):
        flagsim.simulate({**BASE, "flagellum": L3, "discretization": {"ds": 0.1, "eps_over_ds": 1}})


def test_forcing_an_unstable_step_stops_with_a_clear_error():
    cfg = {
        **BASE,
        "flagellum": L3,
        "solver": {"integrator": "euler", "dt": 1e-5, "allow_unstable": True},
    }
    with pytest.warns(UserWarning), pytest.raises(BlowupError, match=r"reduce solver\.dt"):
        flagsim.simulate(cfg)


def test_float32_kernel_tracks_float64():
    """solver.precision=float32 sums the flow in single precision: the trajectory and the
    flux agree with float64 to far below the discretization error."""
    runs = {
        p: flagsim.simulate({**BASE, "solver": {"integrator": "euler", "dt": 1e-6, "precision": p}})
        for p in ("float64", "float32")
    }
    a, b = runs["float64"], runs["float32"]
    sensible(b)
    assert float(np.abs(a.X - b.X).max()) < 1e-4  # um, after 10 ms
    np.testing.assert_allclose(b.flux.values[1:], a.flux.values[1:], rtol=1e-3)
    np.testing.assert_allclose(b.energy.values, a.energy.values, rtol=1e-3, atol=1e-9)


def greenhill_torque(bend: float, length: float) -> float:
    """Torque (g um^2/s^2) past which a twisted straight rod of bending modulus ``bend``
    (g um^3/s^2) and ``length`` (um) with pinned ends buckles (Greenhill): 2 pi A / L."""
    return 2 * math.pi * bend / length


HOOK = 0.4  # um: four segments at ds = 0.1 um
FILAMENT_BEND = 0.0035  # a, Table II


@pytest.mark.slow
def test_a_long_soft_hook_buckles_past_greenhills_torque():
    """Fig. 10's corner: a hook too long and too soft buckles.  Greenhill's torque decides
    which: below it the hook stays straight and passes the motor's torque to the filament;
    past it the hook buckles, bends over and passes no more than about that torque to the
    filament.  The buckled run goes on to its end: buckling, not a crash.

    A 3 um flagellum at 300 Hz on a 0.4 um hook, a/10 and a/40, its motor anchored outside
    the fluid (so the hook carries the filament's whole drag torque, ~3.5e3 pN nm)."""
    cfg = {
        "t_end": 0.04,
        "discretization": {"ds": 0.1, "eps_over_ds": 2.5},
        "solver": {"integrator": "euler", "dt": 3e-7},
        "output": {"every": 1e-3},
        "motor": {"rate": 300.0, "tether_reaction_on_fluid": False},
    }
    long_hooks = {
        ratio: flagsim.simulate(
            {**cfg, "flagellum": {**L3, "hook": {"length": HOOK, "bend_ratio": ratio}}}
        )
        for ratio in (0.1, 0.025)
    }
    late = {r: ds.time.values >= 0.02 for r, ds in long_hooks.items()}
    torque = {r: float(ds.motor_torque.values[late[r], 0].mean()) for r, ds in long_hooks.items()}
    for ds in long_hooks.values():
        assert ds.attrs["complete"] == 1
        sensible(ds)
    stiff, soft = (greenhill_torque(r * FILAMENT_BEND, HOOK) for r in (0.1, 0.025))
    # the stiff hook: below its critical torque, and straight
    assert torque[0.1] < stiff
    assert hook_angle_deg(long_hooks[0.1]).max() < 15.0
    # the same drive is past the soft hook's critical torque: it buckles
    assert soft < torque[0.1]
    assert torque[0.025] < 1.2 * soft
    assert hook_angle_deg(long_hooks[0.025]).max() > 20.0


CONTACT_STATES = sorted(
    (Path(__file__).parent / "data").glob("quick_contact_*.npz"), key=lambda p: p.name
)


@pytest.mark.parametrize("path", CONTACT_STATES, ids=[p.stem for p in CONTACT_STATES])
@pytest.mark.slow
def test_every_multi_flagella_experiment_runs_through_first_contact_at_quick(path):
    """Each experiment with several flagella, at `resolution=quick`, from 3 ms before its
    first contact (states made by experiments/contact_states.py, which also ran each one
    past contact) to 2 ms after it: no rejected substep, the contact recorded,
    strains those of a rod (a coarser preset once blew up at first contact)."""
    from flagsim.config.solver import stepper_from

    run = stored(path.stem, "resolution=quick", "tracers.count=0")
    model, solver = run.model, run.config.solver
    stepper = stepper_from(solver, model.scene.eps, solver.dt)
    touched = []

    def watch(state, t):
        touched.append(model.contact_pairs)
        assert np.abs(model.sigma).max() < solver.max_strain

    steps = round((float(run.data["t_contact"]) + 2e-3 - run.t) / solver.dt)
    state, _ = replay(model, stepper, run.state(), run.t, solver.dt, steps, watch)
    assert max(touched) > 0 and stepper.rejected == 0
    assert np.isfinite(state.X).all()


def test_a_contact_split_between_two_clusters_no_longer_overshoots():
    """Fig. 10's pair at quick (hook 120 nm at a/40), from its state at 0.424 s, where a
    contact pair split between two implicit clusters overshot at 0.425 s while nodes in
    contact kept the lab frame and their rod neighbours turned: its substeps strained the rod
    at the contact from 0.02 to 0.27 in four, and the guard stopped the sweep's job there
    (shear + stretch 82 % of the elastic energy); the strain-jump check rejected the first
    jump.  With the contacts taken apart from the co-rotated rod operator the strains stay a
    rod's (0.02) with the strain-jump and overlap checks both off.  (The checks themselves:
    `test_a_hook_the_point_motor_shears_is_followed_as_eulers_step_follows_it`,
    `test_a_substep_that_pushes_new_points_deep_into_contact_is_rejected`.)"""
    from flagsim.dynamics.implicit import implicit_stepper

    run = _stored("fig10_quick_overshoot", "resolution=quick")
    model, solver = run.model, run.config.solver
    stepper = implicit_stepper(block=solver.block, max_strain_jump=np.inf, max_overlap=1.0)
    stepper.recall(run.memory)
    rejected, strains = stepper.rejected, []
    replay(model, stepper, run.state(), run.t, solver.dt, 110, _strain_into(strains, model))
    assert model.contact_pairs > 0 and stepper.rejected == rejected
    assert max(strains) < 0.025


@pytest.mark.slow
def test_a_strain_astride_two_clusters_no_longer_creeps():
    """Fig. 10's pair at the paper's physics (60 nm hook at a/80, cell body), from its state
    at 0.51575 s: while nodes in contact kept the lab frame and their rod neighbours turned,
    clusters of 4 blocks there let the strain of a segment astride two clusters grow 5 % a
    substep, smoothly (no zigzag for the watch, no jump for the strain check), to 0.4 by
    0.5165 s, where the blow-up guard stopped the run; the creep check grew the clusters.
    With the contacts taken apart from the co-rotated rod operator the strain stays a rod's
    with the creep check off and the clusters as they were."""
    from flagsim.dynamics.implicit import implicit_stepper

    run = _stored("fig10_paper_creep", "motor.body_radius=1.0")
    model, solver = run.model, run.config.solver
    stepper = implicit_stepper(block=solver.block, merge=solver.merge, creep=np.inf)
    stepper.recall(run.memory)
    strains = []
    replay(model, stepper, run.state(), run.t, solver.dt, 150, _strain_into(strains, model))
    assert model.contact_pairs > 0 and stepper.cluster_blocks == 4
    assert max(strains) < 0.01


def test_a_strain_growing_a_few_percent_a_substep_is_caught_as_a_creep():
    """The creep check on the run that needed it (Fig. 10's pair at the paper's physics,
    0.5158 s: one segment's strain 0.012 -> 0.078 in 35 substeps, 5 % a substep): caught
    after ``wobble_steps`` substeps of it; a rod relaxing (strain falling), a strain rising
    1 % a substep, or one below ``creep_floor`` are not."""
    from flagsim.dynamics.implicit import ImplicitControl, implicit_stepper

    def caught(strains):
        stepper = implicit_stepper()
        return [stepper._creeping(a, b) for a, b in itertools.pairwise(strains)]

    creep = ImplicitControl().wobble_steps
    run = 0.012 * 1.054 ** np.arange(36)
    assert run[-1] > 0.075 and any(caught(run))
    first = caught(run).index(True)
    assert run[first + 1] < 0.05 and first + 1 >= creep
    assert not any(caught(run[::-1]))
    assert not any(caught(0.03 * 1.01 ** np.arange(36)))
    assert not any(caught(0.001 * 1.05 ** np.arange(36)))


@pytest.mark.slow
def test_a_bundles_loads_show_no_sawtooth_between_refreshes():
    """Fig. 10's pair at quick, bundled (0.565 s): with the factorization up to 20 substeps
    old the flux follows the one of a factorization fresh at every substep, which is forward
    Euler's at a converged 2.5e-8 s to 0.3 um^3/s from this state (`flagsim-probe refresh`,
    docs/accuracy.md).  While nodes in contact kept the lab frame with their rod blocks
    (before the contacts were taken apart from the co-rotated rod operator) their stiff
    strains drifted off the slow manifold as the rods spun: 20 substeps after a refresh the
    flux read ~4 um^3/s high."""
    from flagsim.config.build import flux_disk
    from flagsim.dynamics.implicit import implicit_stepper
    from flagsim.hydro import disk_flux

    run = _stored("fig10_quick_bundle", "motor.body_radius=1.0")
    model, solver = run.model, run.config.solver
    disk, mu = flux_disk(run.config, model.scene), model.scene.fluid.viscosity
    flux = {}
    for refresh in (20, 1):
        stepper = implicit_stepper(block=solver.block, merge=solver.merge, refresh=refresh)
        stepper.recall(run.memory)
        flux[refresh] = []

        def measure(state, t, fluxes=flux[refresh]):
            model.energy(state, t)
            fluxes.append(sum(disk_flux(disk, *s, mu) for s in model.sources(state.X)))

        replay(model, stepper, run.state(), run.t, solver.dt, 20, measure)
        assert model.contact_pairs > 0
    assert np.abs(np.subtract(flux[20], flux[1])).max() < 0.5


def _stored(name: str, *more: str) -> Stored:
    """tests/data/NAME.npz read with the point motor (motor.body_radius=0), the model of the
    runs most states come from; a state of a run on a cell body passes its radius in
    ``more``."""
    return stored(name, "motor.body_radius=0", *more)


def _stored_run_state(name: str, *more: str):
    """(data, config, model, stepper memory) of :func:`_stored`."""
    run = _stored(name, *more)
    return run.data, run.config, run.model, run.memory


def _contact(X: np.ndarray, scene) -> tuple[float, float]:
    """(the closest distance, um, of two flagella's points within D_m, inf if none; their
    pairs' summed depths inside D_m, in D_m)."""
    from flagsim.kernels.contact import close_pairs

    dm = scene.contact.distance
    pairs = close_pairs(X, scene.owner, dm)
    d = np.linalg.norm(X[pairs[:, 0]] - X[pairs[:, 1]], axis=1)
    return float(d.min(initial=np.inf)), float((1 - d / dm).sum())


def _strain_into(strains: list, model):
    """A replay's watch that keeps the largest shear/stretch strain after each step."""
    return lambda state, t: strains.append(np.abs(model.sigma).max())


@pytest.mark.slow
def test_a_substep_that_brings_many_shallow_new_contacts_is_rejected():
    """Fig. 12 at quick, from its state at 0.4645 s: there one 1e-5 s substep brought 58 new
    point pairs within D_m, none 2 % inside it, but their depths adding to 0.25 D_m (the
    bundle's pairs together hold ~0.01), and that frame's contact force and flux jumped
    (-158 um^3/s between 30s).  With the overlap check off it happens again; with it the
    substep is rejected and the contact's summed depth stays that of a bundle."""
    from flagsim.dynamics.implicit import (
        REJECTIONS,
        REMEDY_CAUSES,
        ImplicitControl,
        implicit_stepper,
    )

    run = _stored("fig12_quick_shallow_overshoot")
    model, solver = run.model, run.config.solver
    summed = {}
    for overlap in (1.0, ImplicitControl().max_overlap):  # 1: never too deep
        stepper = implicit_stepper(block=solver.block, merge=solver.merge, max_overlap=overlap)
        stepper.recall(run.memory)
        rejected = stepper.rejected
        depths = [0.0]

        def deepest(state, t, depths=depths):
            depths.append(_contact(state.X, model.scene)[1])
            return max(depths) > 0.2  # what follows an overshoot is not this test's

        # the overshoot comes with the first substep
        replay(model, stepper, run.state(), run.t, solver.dt, 10, deepest)
        summed[overlap] = max(depths)
        if overlap < 1:
            assert stepper.rejected > rejected
            # each rejection counted once under its cause (progress log, run status)
            rejections = dict(zip(REMEDY_CAUSES, stepper.remedies, strict=True))
            assert rejections["overlap"] > 0
            assert sum(rejections[c] for c in REJECTIONS) == stepper.rejected - rejected
    assert summed[1.0] > 0.2  # the overshoot, as in the run
    assert summed[ImplicitControl().max_overlap] < 0.1


@pytest.mark.slow
def test_a_rejected_substeps_shortening_is_brief_and_a_modes_is_held():
    """After the shallow overshoot above is rejected (twice, down to dt/4) the substep
    comes back to dt within ``retry_hold`` substeps at each level (24 steps), the contact's
    summed depth staying a bundle's; held as long as a mode's (``hold``) it is still dt/4.
    A mode's shortening is kept under a rejection's, its hold counted through it: restarted
    by each rejection, it never ended in a bundle (Fig. 12 resumed at 1.06 s)."""
    from flagsim.dynamics.implicit import REMEDY_CAUSES, ImplicitControl, implicit_stepper

    run = _stored("fig12_quick_shallow_overshoot")
    model, dt = run.model, run.config.solver.dt
    ends = {}
    for retry_hold in (ImplicitControl().retry_hold, ImplicitControl().hold):
        solver = run.config.solver
        stepper = implicit_stepper(block=solver.block, merge=solver.merge, retry_hold=retry_hold)
        stepper.recall(run.memory)
        depths = [0.0]

        def watch(state, t, depths=depths):
            depths.append(_contact(state.X, model.scene)[1])

        replay(model, stepper, run.state(), run.t, dt, 24, watch)
        overlaps = stepper.remedies[REMEDY_CAUSES.index("overlap")]
        ends[retry_hold] = stepper.h, max(depths), overlaps
    (brief, brief_depth, rejected), (held, _, _) = ends.values()
    assert rejected >= 2 and brief == dt and held == dt / 4
    assert brief_depth < 0.1
    # a mode's substep (dt/2) stays under a rejection's shortening (dt/4, 5 substeps), and
    # its 100 substeps' hold counts them
    stepper = implicit_stepper(merge=4, first_merge=4, hold=100, retry_hold=5)
    stepper.step_state.h = dt
    stepper._remedy(dt, 0.0, dt, mode=True)
    stepper._remedy(dt / 2, 0.0, dt, mode=False)
    held = []
    for _ in range(101):
        stepper._lengthen(dt)
        held.append(stepper.h / dt)
    assert held[:4] == [0.25] * 4 and held[4:99] == [0.5] * 95 and held[99:] == [1.0, 1.0]
    # rejections every 50 substeps during the mode's hold do not keep it from ending
    stepper._remedy(dt, 0.0, dt, mode=True)
    for k in range(1, 101):
        if k % 50 == 30:
            stepper._remedy(dt / 2, 0.0, dt, mode=False)
        stepper._lengthen(dt)
    assert stepper.h == dt
    # a checkpoint from before the two were told apart: its shortening is taken as a
    # rejection's (in a bundle nearly all are)
    stepper = implicit_stepper(hold=100, retry_hold=5)
    stepper.recall({"h": np.float64(dt / 2), "held_for": np.int64(0)})
    for _ in range(5):
        stepper._lengthen(dt)
    assert stepper.h == dt


@pytest.mark.slow
def test_a_bundles_new_stretch_of_contact_no_longer_overshoots():
    """Fig. 12's bundle at the paper's physics (point motor), from its state at 1.335 s:
    there one 5 us substep (the 27th step) brought a new stretch of two flagella together,
    121 new point pairs within D_m and down to 80 % inside it, which stopped the run on the
    guard (shear + stretch half the elastic energy); the overlap check rejected that
    substep.  A third of that stretch's deepest pairs (33 of 95) lay across two clusters,
    each point alone with its own cluster's mobility.  With a contact's columns reaching the
    clusters near it (one term a pair, its true relative mobility) the same steps with the
    overlap and strain-jump checks both off reject nothing and keep every pair of points of
    two flagella outside 0.99 D_m.  (The checks themselves:
    `test_a_substep_that_pushes_new_points_deep_into_contact_is_rejected`,
    `test_a_substep_that_brings_many_shallow_new_contacts_is_rejected`.)"""
    from flagsim.dynamics.implicit import implicit_stepper

    run = _stored("fig12_new_contact_overshoot")
    model, solver = run.model, run.config.solver
    stepper = implicit_stepper(
        block=solver.block, merge=solver.merge, max_overlap=1.0, max_strain_jump=np.inf
    )
    stepper.recall(run.memory)
    closest = [model.scene.contact.distance]

    def watch(state, t):
        closest.append(_contact(state.X, model.scene)[0])

    replay(model, stepper, run.state(), run.t, solver.dt, 32, watch)
    assert stepper.rejected == int(run.memory["rejected"])
    assert model.contact_pairs > 100
    assert min(closest) > 0.99 * model.scene.contact.distance


def test_a_substep_that_pushes_new_points_deep_into_contact_is_rejected():
    """The overlap check on two rods: a substep that brings points of the second within D_m
    of the first, one pair 20 % inside it, or several whose depths add to more than 0.1 D_m,
    is rejected; one new pair 5 % inside, or a pair already in contact pressed deeper, is
    not (contacts under load sit within 0.5 % of D_m)."""
    from flagsim.config.build import build_scene_from, to_config
    from flagsim.dynamics.implicit import implicit_stepper
    from flagsim.dynamics.rhs import Model, State

    short = {"flagellum": {"filament": {"length": 2.94}}, "discretization": {"ds": 0.1}}
    model = Model(build_scene_from(to_config({**short, "scene": {"layout": "parallel"}})))
    sc, stepper, state = model.scene, implicit_stepper(), model.initial_state()
    dm, first, second = sc.contact.distance, 20, sc.offsets[1] + 20

    def moved(depths, start=state):
        X = start.X.copy()
        for k, depth in enumerate(depths):  # node second + k placed this deep by first + k
            e = X[second + k] - X[first + k]
            X[second + k] = X[first + k] + (1.0 - depth) * dm * e / np.linalg.norm(e)
        return State(X, state.D, state.P)

    assert stepper._overlapping(model, state, moved([0.2]))
    assert stepper._overlapping(model, state, moved([0.04, 0.04, 0.04]))
    assert not stepper._overlapping(model, state, moved([0.05]))
    touching = moved([0.0])
    assert not stepper._overlapping(model, touching, moved([0.08], touching))


@pytest.mark.slow
def test_a_coarse_hook_wound_up_against_its_motor_stops_the_run_saying_where():
    """Two flagella 1.2 um apart at ds = 0.1 um (eps = 0.35 um), on point motors: each
    neighbour's flow bends and winds the other's one-segment hook against its motor, the
    segment's two triads turning from 20 toward 180 deg apart by 0.05 s (forward Euler at
    1e-6 s the same, and it ran on through it; a lone flagellum does not), where the
    discrete strain changes branch.  The guard stops the run at 150 deg, saying which
    flagellum and node, however far apart the frames (it checks every 0.1 ms: flagellum
    1's hook turns from 146 deg to past 180 within 2 ms, unseen by checks at frames 2 ms
    apart); the implicit stepper, were it to meet the branch change first as a strain
    jump no substep removes, says where and how far its triads have turned."""
    from flagsim.config.build import build_scene_from, to_config
    from flagsim.dynamics.implicit import _where_strained
    from flagsim.dynamics.rhs import Model
    from flagsim.kernels.rod import strains

    cfg = {
        "discretization": {"ds": 0.1},
        "solver": {"integrator": "implicit", "dt": 2e-5},
        "t_end": 0.06,
        "output": {"every": 2e-3},
        "scene": {"layout": "parallel"},
    }
    with pytest.raises(BlowupError, match=r"t = 0.03\d+ s .* segment 15\d deg apart .* node 0"):
        flagsim.simulate(cfg)
    model = Model(build_scene_from(to_config(cfg)))
    sc, state = model.scene, model.initial_state()
    D = state.D[1].copy()  # flagellum 0's first free node turned 170 deg about its D^3
    c, s = np.cos(np.radians(170)), np.sin(np.radians(170))
    state.D[1] = np.stack([c * D[0] + s * D[1], -s * D[0] + c * D[1], D[2]])
    omega, sigma = np.empty_like(model.omega), np.empty_like(model.sigma)
    strains(state.X, state.D, sc.seg, sc.ds, omega, sigma)
    said = _where_strained(sc, state, sigma)
    assert re.search(r"flagellum 0 to .* where its triads are 1[2-8]\d deg apart", said), said
    assert "discretization.hook_ds" in said
