"""The large-step integrator: its pieces against independent computations, its order, and
steps where forward Euler blows up."""

from pathlib import Path

import numpy as np
import pytest

import flagsim
from flagsim.analysis.metrics import frame_strains
from flagsim.config.build import ConfigError, build_scene_from, to_config
from flagsim.dynamics.implicit import ImplicitControl, LinearlyImplicit, implicit_stepper
from flagsim.dynamics.operator import ContactBasis, node_blocks
from flagsim.dynamics.rhs import Model, State
from flagsim.dynamics.stability import euler_limit
from flagsim.dynamics.steppers import STEPPERS, BlowupError
from flagsim.hydro import rs_velocities
from flagsim.kernels.rod import loads, rotate_frames
from flagsim.kernels.stokes import pair_mobility

from .conftest import replay, saved_state, straight
from .test_steppers import run_to

SHORT = {"flagellum": {"filament": {"length": 2.94}}, "discretization": {"ds": 0.1}}


def _model(cfg=SHORT) -> Model:
    return Model(build_scene_from(to_config(cfg)))


def test_pair_mobilities_make_the_kernels_sums():
    """Pair by pair, M (g, m) must be the regularized Stokes sums themselves."""
    rng = np.random.default_rng(0)
    X = rng.normal(size=(12, 3)) * 0.3
    g, m = rng.normal(size=(12, 3)), rng.normal(size=(12, 3))
    eps, mu = 0.105, 1e-6
    M = np.zeros((72, 72))
    P = np.empty((6, 6))
    for i in range(12):
        for j in range(12):
            pair_mobility(*(X[i] - X[j]), eps, mu, P)
            M[6 * i : 6 * i + 6, 6 * j : 6 * j + 6] = P
    uw = M @ np.hstack([g, m]).ravel()
    u, w = rs_velocities(X, X, g, m, eps, mu)
    np.testing.assert_allclose(uw.reshape(12, 6), np.hstack([u, w]), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(M, M.T, atol=1e-12 * np.abs(M).max())  # reciprocity
    assert np.linalg.eigvalsh(M).min() > 0  # positive definite


def test_blocks_stay_within_one_flagellum():
    model = _model({**SHORT, "scene": {"layout": "parallel"}})
    start, size = node_blocks(model.scene, 8)
    owner = model.scene.owner
    assert size.sum() == model.scene.n_nodes and size.max() == 8
    assert all(owner[s] == owner[s + n - 1] for s, n in zip(start, size, strict=True))


def test_load_jacobian_predicts_the_change_of_the_loads():
    """J applied to a random small motion (positions and triad turns) against the loads'
    change along it, the triads turned exactly (Rodrigues)."""
    model = _model()
    sc = model.scene
    rng = np.random.default_rng(1)
    state = model.initial_state()
    state.X += 1e-3 * rng.normal(size=state.X.shape)  # away from equilibrium
    J = model.load_jacobian(state)
    dq = rng.normal(size=(sc.n_nodes, 6))

    def loads_at(s):
        D = np.empty_like(state.D)
        rotate_frames(state.D, dq[:, 3:], s, D)
        g, m = np.zeros((sc.n_nodes, 3)), np.zeros((sc.n_nodes, 3))
        om, si = np.zeros((sc.seg.size, 3)), np.zeros((sc.seg.size, 3))
        loads(state.X + s * dq[:, :3], D, sc.seg, sc.ds, sc.a, sc.b, model.omega0, g, m, om, si)
        return np.hstack([g, m])

    h = 1e-7
    change = (loads_at(h) - loads_at(-h)) / (2 * h)
    predicted = np.zeros_like(change)
    for k in range(sc.n_nodes):
        for c in range(3):
            j = k + c - 1
            if 0 <= j < sc.n_nodes:
                predicted[k] += J[k, c] @ dq[j]
    assert np.abs(predicted - change).max() < 1e-6 * np.abs(change).max()


def test_each_contact_term_carries_its_pairs_slope_of_repulsion_along_the_line_of_centres():
    """The stepper's contact terms (ContactBasis' K) against the repulsion kernel itself: a
    term's stiffness is minus the slope of its pair's force along their line of centres,
    by central differences of that pair's force, and positive (it resists approach)."""
    from flagsim.kernels.contact import add_repulsion

    model = _model({**SHORT, "scene": {"layout": "parallel", "separation": 0.3}})
    sc = model.scene
    state = model.initial_state()
    state.X[sc.owner == 1, 0] -= 0.25  # pushed within D_m of each other
    model.loads(state.X, state.D, 0.0)
    stepper = LinearlyImplicit()
    stepper.operator.factor(model, state, 1e-5)
    nodes, dirs, k = stepper.operator.contact_terms(model, state, model.pairs)
    assert k.size > 10 and (k > 0).all()
    dm, cs = sc.contact.distance, sc.contact.stiffness
    for t in range(k.size):
        i, e = nodes[t, 0], dirs[t, 0]
        for a, b in model.pairs[(model.pairs == i).any(axis=1)]:
            u = (state.X[a] - state.X[b]) / np.linalg.norm(state.X[a] - state.X[b])
            if abs(abs(u @ e) - 1.0) < 1e-12:
                break
        else:
            raise AssertionError(f"term {t} is along no pair of node {i}")

        def push(s, a=a, b=b, u=u):  # the force on a along u, a moved by s along u
            X = state.X.copy()
            X[a] += s * u
            g = np.zeros_like(X)
            add_repulsion(X, np.array([[a, b]]), sc.ds_node, dm, cs, g)
            return g[a] @ u

        slope = (push(1e-6) - push(-1e-6)) / 2e-6
        assert k[t] == pytest.approx(-slope, rel=1e-6)


def test_a_state_at_rest_stays_exactly_at_rest():
    model = _model({**SHORT, "motor": {"rate": 0.0}})
    state = run_to(LinearlyImplicit(), model, 2e-3, 1e-4)
    np.testing.assert_allclose(state.X, model.scene.X0, atol=1e-13)


def test_motor_exact_and_triads_orthonormal_at_large_steps():
    model = _model({**SHORT, "motor": {"rate": 300.0}})
    stepper = LinearlyImplicit()
    dt = 2e-5
    state = run_to(stepper, model, 4e-3, dt)
    k = model.scene.motor_node[0]
    np.testing.assert_allclose(state.X[k], model.scene.X0[k], atol=1e-14)
    angle = 2 * np.pi * 300.0 * 4e-3
    c, s = np.cos(angle), np.sin(angle)
    D0 = model.scene.D0[k]
    np.testing.assert_allclose(state.D[k, 0], c * D0[0] + s * D0[1], atol=1e-12)
    gram = np.einsum("kij,klj->kil", state.D, state.D)
    np.testing.assert_allclose(gram, np.broadcast_to(np.eye(3), gram.shape), atol=1e-13)


def test_the_implicit_step_converges_at_first_order(short_rod):
    """A straight rod relaxing toward its intrinsic helix while the motor turns, at steps
    from 1 to 4 times forward Euler's limit."""
    from flagsim.model.polymorph import TABLE_I

    form = TABLE_I["normal"]
    model = Model(straight(short_rod(), (0.0, form.kappa0, form.tau0)))
    t_end, dt = 1.6e-4, 8e-6
    reference = run_to(STEPPERS["heun"], model, t_end, 5e-8).X
    errors = [
        np.abs(run_to(implicit_stepper(refresh=1), model, t_end, dt / k).X - reference).max()
        for k in (1, 2, 4)
    ]
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.3)
    assert errors[1] / errors[2] == pytest.approx(2.0, rel=0.3)


@pytest.mark.parametrize("motor", [{}, {"body_radius": 0.5}], ids=["point motor", "cell body"])
def test_bounded_and_accurate_at_thirty_times_the_step_where_euler_blows_up(motor):
    model = _model({**SHORT, "motor": motor})
    dt = 30 * euler_limit(model.scene)[0]
    t_end = 200 * dt
    with np.errstate(all="ignore"):
        euler = run_to(STEPPERS["euler"], model, t_end, dt)
    assert not (np.isfinite(euler.X).all() and np.abs(model.sigma).max() < 1)
    # 8 nodes of this coarse rod are 2.3 blobs; the default 16 would hold half the rod
    stepper = implicit_stepper(block=8)
    state = run_to(stepper, model, t_end, dt)
    assert stepper.rejected == 0 and np.abs(model.sigma).max() < 0.05
    fine = run_to(STEPPERS["euler"], model, t_end, dt / 40)
    # at 100 steps a motor turn: within 2 % of the rod's length of Euler at 1/40 of the step
    assert np.abs(state.X - fine.X).max() < 0.05


def test_a_failing_step_is_retried_smaller_and_then_stops_clearly():
    model = _model()
    picky = implicit_stepper(max_turn=1e-3)  # any turn of more than 1 mrad a step "fails"
    run_to(picky, model, 1e-3, 4e-5)  # the motor turns 25 mrad a step
    assert picky.rejected > 0 and picky.accepted > 1e-3 / 4e-5
    hopeless = implicit_stepper(max_turn=1e-9, max_halvings=3)
    with pytest.raises(BlowupError, match=r"implicit step failed at t = .* substep"):
        run_to(hopeless, _model(), 1e-3, 4e-5)


def test_a_step_past_the_implicit_limit_is_refused_naming_it():
    with pytest.raises(ConfigError, match=r"limit .* of the implicit stepper .* solver\.block"):
        flagsim.simulate({**SHORT, "solver": {"integrator": "implicit", "dt": 0.5}})


def test_two_flagella_through_contact_track_euler_and_record_the_contact_force():
    """Two flagella whose axes converge by 10 degrees touch after ~16 ms: at 50 x Euler's
    step the implicit run follows Euler's through the contact, and records the repulsion."""
    cfg = {
        **SHORT,
        "scene": {"layout": "angled", "separation": 0.6, "half_angle": -5.0},
        "t_end": 0.02,
        "output": {"every": 1e-3},
    }
    runs = {
        name: flagsim.simulate({**cfg, "solver": {"integrator": name, "dt": dt}})
        for name, dt in (("implicit", 1e-5), ("euler", 2e-7))
    }
    for ds in runs.values():
        assert ds.attrs["complete"] == 1 and np.isfinite(ds.X.values).all()
        assert (ds.contact_force.values[-3:] > 0).all()  # in contact over the last 3 ms
    implicit, euler = runs["implicit"], runs["euler"]
    assert implicit.attrs["substeps_rejected"] == 0
    assert np.abs(implicit.X.values - euler.X.values).max() < 0.03  # um (measured: 0.012)


def test_four_flagella_in_a_bundle_at_the_papers_physics_step_through_contact():
    """Fig. 8's ring at t = 0.1566 s (a state of the implicit run, blocks of 16, where the
    four flagella press together near s = 2.9 um): 100 steps of 5 us through the contacts
    with the default stepper.

    Two faults stopped this run (docs/stability.md, "Step control"): a reused
    operator that turned the contacts' stiffness with each node's triad (4 contacts became
    60, halvings without end, 30 rejected substeps here), and blocks of 8 nodes, too short
    for four rods within a blob of each other (the step map's eigenvalue -1.4 there)."""
    data = np.load(Path(__file__).parent / "data" / "fig8_bundle.npz")
    cfg = to_config(
        {
            "scene": {"layout": "ring", "n": 4},
            "discretization": {"ds": 0.03, "eps_over_ds": 3.5},
            "solver": {"precision": "float32"},
        }
    )
    model = Model(build_scene_from(cfg), "float32")
    state = State(data["X"].copy(), data["D"].copy(), np.zeros((0, 3)))
    np.testing.assert_allclose(
        state.X[model.scene.motor_node], model.scene.X0[model.scene.motor_node]
    )
    stepper = implicit_stepper(block=cfg.solver.block)
    t, dt, touched = float(data["t"]), 5e-6, 0
    for _ in range(100):
        state = stepper(model, state, t, dt)
        t += dt
        touched = max(touched, model.contact_pairs)
    model.loads(state.X, state.D, t)
    assert touched > 0  # the flagella did touch
    assert stepper.rejected == 0
    assert np.abs(model.sigma).max() < 0.15  # shear/stretch strain (0.08 at the start)


@pytest.fixture(scope="module")
def coarse_run(tmp_path_factory) -> str:
    """A job directory of a 1 ms run of a short coarse rod, with its checkpoint."""
    import subprocess
    import sys

    run = tmp_path_factory.mktemp("coarse_run")
    args = ["discretization.ds=0.1", "flagellum.filament.length=2.94", "t_end=1e-3"]
    subprocess.run(
        [sys.executable, "-m", "flagsim.cli.main", *args, f"hydra.run.dir={run}"],
        check=True,
        capture_output=True,
        timeout=300,
    )
    return str(run)


def test_flux_disks_at_a_runs_checkpoint_include_the_runs_own_disk(coarse_run):
    """`flagsim-probe flux-disks`: at height 0 the disk of the run's own radius gives the
    flux of the run's last frame (its checkpoint), recomputed from the state alone."""
    import xarray as xr

    from flagsim.analysis.probes import flux_disks

    rows = flux_disks(coarse_run, None, [0.5, 1.0], [-1.0, 0.0]).to_dict("records")
    with xr.open_dataset(Path(coarse_run) / "result.h5", engine="h5netcdf") as ds:
        last = float(ds.flux.values[-1])
        assert ds.attrs["flux_disk_radius_um"] == 1.0
    assert [r["height_um"] for r in rows] == [-1.0, 0.0] and rows[1]["t_s"] == pytest.approx(1e-3)
    assert rows[1]["radius_1_um"] == pytest.approx(last, rel=1e-9)
    assert last > 0 and rows[0]["radius_1_um"] != rows[1]["radius_1_um"]


def test_lateral_flow_beside_a_run_is_force_free_far_away(coarse_run):
    """`flagsim-probe lateral-flow`: the motor torque recomputed from the checkpoint is the
    run's last frame's, and far from the point motor's flagellum (200 um) its reaction's
    flow and the rest's cancel (no net force or torque: what is left falls off faster)."""
    import xarray as xr

    from flagsim.analysis.probes import lateral_flow

    summary, table = lateral_flow(coarse_run, None, 200.0, [1.0])
    rows = table.to_dict("records")
    with xr.open_dataset(Path(coarse_run) / "result.h5", engine="h5netcdf") as ds:
        torque = float(ds.motor_torque.values[-1, 0]) * 1e6  # g um^2 s^-2 -> pN nm
    assert summary["motor_torque_pN_nm"] == pytest.approx(torque, rel=1e-9)
    reaction, rest = (np.array([r[k] for k in r if k.endswith("_um_s")]) for r in rows)
    assert np.linalg.norm(reaction) > 0
    assert np.linalg.norm(reaction + rest) < 0.02 * np.linalg.norm(reaction)


def test_the_step_map_tells_a_stable_block_from_an_unstable_one(coarse_run):
    """`flagsim-probe step-map` at a run's checkpoint: at 30 x Euler's limit blocks of 2
    nodes (predicted gain 2.6) amplify a perturbation, blocks of 16 do not,
    and Euler at 1e-7 s, far below its limit here, does not either."""
    from flagsim.analysis.probes import step_map

    dt = 30 * euler_limit(_model().scene)[0]
    rows = {
        r["stepper"]: r["largest_abs_eigenvalue"]
        for r in step_map(coarse_run, None, dt, [2, 16]).to_dict("records")
    }
    assert rows["implicit, block 2"] > 1.5
    assert rows["implicit, block 16"] < 1.01
    assert rows["euler"] < 1.01


def test_step_convergence_shows_the_first_order_of_a_runs_stepper(coarse_run):
    """`flagsim-probe step-convergence` from a run's checkpoint (a coarse rod, 3x to 11x
    Euler's limit): the tip gap to the finest step shrinks ~3x from 4 dt to 2 dt against
    dt, as a first-order step's does."""
    from flagsim.analysis.probes import step_convergence

    rows = step_convergence(coarse_run, None, 4e-3, [4e-5, 2e-5, 1e-5], 1e-3).to_dict("records")
    gap = {r["dt_s"]: np.array(r["tip_vs_finest_um"].split(), float) for r in rows}
    assert all(r["rejected"] == 0 and r["t0_s"] == pytest.approx(1e-3) for r in rows)
    assert gap[1e-5].shape == (4,) and (gap[1e-5] == 0).all()
    # at each of the 4 output times (measured: 2.3 to 2.9)
    np.testing.assert_allclose(gap[4e-5] / gap[2e-5], 3.0, rtol=0.35)


def test_step_convergence_sets_the_implicit_steppers_own_limits(coarse_run):
    """`--stepper max_turn=1e-3`: a step-control setting by name reaches the stepper (the motor
    turns 25 mrad a step of 4e-5 s, so substeps fail and shorten); a name it does not have
    is refused."""
    from flagsim.analysis.probes import step_convergence

    plain, picky = (
        step_convergence(coarse_run, None, 1e-3, [4e-5], 1e-3, stepper_settings=s).iloc[0]
        for s in ({}, {"max_turn": "1e-3"})
    )
    assert plain["rejected"] == 0 and plain["substeps"] == 25
    assert picky["rejected"] > 0 and picky["substeps"] > 25
    with pytest.raises(ValueError, match="no setting 'wobbel'"):
        step_convergence(coarse_run, None, 1e-3, [4e-5], 1e-3, stepper_settings={"wobbel": 1})


def test_flagella_crossing_near_the_central_one_need_clusters_of_128_nodes():
    """Fig. 12 at t = 0.1237 s (a state of the run with clusters of at most 4 blocks, which
    stopped 0.4 ms later, strain 1.18): the outer flagella pass within a blob of the central
    one at an angle, so one cluster must hold blocks of several flagella.  With 4 blocks of 16
    (64 nodes) the step map flips a perturbation's sign and grows it (eigenvalue -1.03); with
    8 (128 nodes, the default's 4 blocks of 32) no eigenvalue is below -1."""
    from flagsim.analysis.probes import step_map_eigenvalues
    from flagsim.dynamics.implicit import held_step

    model, start, t = saved_state("fig12_crossing", "central", "float64")
    low = {}
    for merge in (4, 8):
        step = held_step(model, start, t, 5e-6, block=16, merge=merge)
        low[merge] = step_map_eigenvalues(model, start, step).real.min()
    assert low[4] < -1.01
    assert low[8] > -1.005


@pytest.mark.parametrize("merge", [1, 4])
def test_contacts_on_the_turned_rod_operator_solve_the_matrix_with_their_stiffness(merge):
    """Two rods with a stretch of one pushed within D_m of the other, the factorization made,
    then every triad turned by 0.3 rad about its own director d3 (as a spinning rod's
    between refreshes): the substep's operator is the factored rod operator turned with the
    triads, R B R^T, plus the contacts' normal stiffness along their lab-frame lines of
    centres, h R M_n R^T sum_t k_t v_t v_t^T (one term +e, -e for a pair, none on a motor
    node; M_n: a load on a node moves the nodes of its own cluster and of the clusters near
    it), built here densely from the pair mobility and solved directly.  Clusters of one
    block put every pair across two, of four blocks within one."""
    model = _model({**SHORT, "scene": {"layout": "parallel", "separation": 0.3}})
    sc, state, h = model.scene, model.initial_state(), 2e-5
    X = state.X.copy()
    second = np.arange(sc.offsets[1], sc.offsets[2])
    push = X[20] - X[second[18]]
    X[second[14:23]] += 0.21 * push / np.linalg.norm(push)
    state = State(X, state.D, state.P)
    model.rates(state, 0.0)
    blocks, offset, coupling, members, cstart, stepper = _cluster_matrix(model, state, h, 8, merge)
    stepper.operator.factor(model, state, h)
    assert stepper.operator.factorizations == 1
    cluster = stepper.operator.clusters_of()[2]
    pairs = model.pairs
    same = cluster[pairs[:, 0]] == cluster[pairs[:, 1]]
    assert pairs.shape[0] > 2 and (same.all() if merge == 4 else not same.any())
    n = sc.n_nodes
    theta = 0.3 * state.D[:, 2]  # about each node's d3
    turned = State(X, np.empty_like(state.D), state.P)
    rotate_frames(state.D, theta, 1.0, turned.D)
    R = np.zeros((6 * n, 6 * n))
    for k in range(n):
        Rk = turned.D[k].T @ state.D[k]
        for o in (6 * k, 6 * k + 3):
            R[o : o + 3, o : o + 3] = Rk
    B = _as_sparse(blocks, offset, coupling, members, cstart).toarray()
    M = np.zeros((6 * n, 6 * n))
    P = np.empty((6, 6))
    near = stepper.operator.near()  # (node, cluster): a load on the node moves that cluster's nodes
    assert near[pairs[:, 0], cluster[pairs[:, 1]]].all()  # the pairs across clusters too
    for k in range(n):
        for i in np.flatnonzero(near[k, cluster]):
            pair_mobility(*(X[i] - X[k]), sc.eps, sc.fluid.viscosity, P)
            M[6 * i : 6 * i + 6, 6 * k : 6 * k + 6] = P
        M[6 * k + np.arange(3), 6 * k + np.arange(3)] += stepper.operator.slip[k]
    held = stepper.operator.held
    M[np.repeat(held, 6)] = 0.0
    K = np.zeros((6 * n, 6 * n))
    for i, j in pairs:
        e = (X[i] - X[j]) / np.linalg.norm(X[i] - X[j])
        k = sc.contact.stiffness * 0.5 * (sc.ds_node[i] + sc.ds_node[j]) / sc.contact.distance
        parts = [(i, e), (j, -e)] if not (held[i] or held[j]) else None
        for terms in [parts] if parts else [[(i, e)], [(j, e)]]:
            v = np.zeros(6 * n)
            for node, d in terms:
                if not held[node]:
                    v[6 * node : 6 * node + 3] = d
            K += k * np.outer(v, v)
    A = R @ B @ R.T + h * (R @ M @ R.T) @ K
    b = np.random.default_rng(1).standard_normal((n, 6))
    b[held] = 0.0
    got = stepper.operator.solve(model, turned, b, model.pairs)
    expected = np.linalg.solve(A, b.ravel()).reshape(n, 6)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9 * np.abs(expected).max())


def test_a_contact_basis_grown_in_batches_solves_the_updated_matrix():
    """Nodes taken into the basis in two batches (as contacts come over the substeps after a
    factorization), terms on one or two of them: y corrected is the dense solve of
    B + Y' K P, Y' the basis columns, P the basis nodes' translational rows, K = sum_t k_t
    a_t a_t^T."""
    rng = np.random.default_rng(3)
    n_nodes = 10
    n = 6 * n_nodes
    B = np.eye(n) + 0.1 * rng.standard_normal((n, n))
    Yp = np.zeros((n, 0))
    basis = ContactBasis(n_nodes)
    order = []
    for batch in ([2, 5, 7], [1, 8]):
        nodes = basis.missing(np.array([*batch, 2, -1]))  # 2 is in already from the 2nd on
        U = rng.standard_normal((n, 3 * nodes.size))
        basis.add(nodes, np.linalg.solve(B, U))
        Yp, order = np.hstack([Yp, U]), order + list(nodes)
    assert basis.size == 5 and basis.missing(np.array([1, 2, 5, 7, 8])).size == 0
    nodes = np.array([[2, 5], [7, -1], [8, 1], [5, -1]])
    dirs = rng.standard_normal((4, 2, 3))
    dirs[nodes < 0] = 0.0
    k = rng.uniform(1, 3, 4)
    P = np.zeros((3 * len(order), n))
    for q, node in enumerate(order):
        P[3 * q + np.arange(3), 6 * node + np.arange(3)] = 1.0
    K = np.zeros((3 * len(order), 3 * len(order)))
    for t in range(4):
        a = np.zeros(3 * len(order))
        for p in range(2):
            if nodes[t, p] >= 0:
                q = order.index(nodes[t, p])
                a[3 * q : 3 * q + 3] = dirs[t, p]
        K += k[t] * np.outer(a, a)
    b = rng.standard_normal(n)
    y = np.linalg.solve(B, b)
    basis.correct(y, nodes, dirs, k)
    np.testing.assert_allclose(y, np.linalg.solve(B + Yp @ K @ P, b), atol=1e-10)


def _cluster_matrix(model, state, h, block, merge, precision="float64"):
    """The implicit matrix of ``state`` in clusters (no contact stiffness), as the stepper
    assembles it: (blocks, offset, coupling, members, cstart, stepper)."""
    from flagsim.dynamics.operator import clusters
    from flagsim.kernels.implicit import cluster_blocks

    sc = model.scene
    members, cstart = clusters(sc, state.X, block, 3 * sc.eps, merge * block)
    stepper = implicit_stepper(block=block)
    stepper.operator.prepare(model)
    stepper.operator.cluster_blocks = merge
    offset = np.concatenate([[0], np.cumsum((6 * np.diff(cstart)) ** 2)])
    blocks = np.zeros(offset[-1], dtype=precision)
    coupling = cluster_blocks(
        state.X, members, cstart, sc.owner, model.load_jacobian(state),
        stepper.operator.slip, stepper.operator.held, h, model.source_table(state.X),
        sc.fluid.viscosity, offset, blocks, np.empty(int(np.diff(cstart).max()) ** 2 * 36),
    )  # fmt: skip
    return blocks, offset, coupling, members, cstart, stepper


def _as_sparse(blocks, offset, coupling, members, cstart):
    import scipy.sparse as sp

    rows, cols, vals = [coupling[0]], [coupling[1]], [coupling[2]]
    for q in range(cstart.size - 1):
        dofs = (6 * members[cstart[q] : cstart[q + 1], None] + np.arange(6)).ravel()
        B = blocks[offset[q] : offset[q + 1]].reshape(dofs.size, dofs.size).T  # column-major
        r, c = np.meshgrid(dofs, dofs, indexing="ij")
        rows.append(r.ravel())
        cols.append(c.ravel())
        vals.append(B.ravel())
    n = 6 * members.size
    return sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), (n, n)
    )


@pytest.mark.parametrize("block", [8, 9])
def test_the_cluster_blocks_are_the_implicit_matrix(block):
    """Two rods 0.3 um apart in blocks merged across rods: the dense blocks and the
    coupling between clusters make I - h M_c J, with M_c the regularized mobility (slip on
    the diagonal) of node pairs in one cluster, zero between clusters, and motor rows the
    identity; built here from the pair mobility and the load Jacobian directly.  Blocks of 9
    end a run of one rod's nodes next to the assembly's tiles of 8 column nodes."""
    model = _model({**SHORT, "scene": {"layout": "parallel", "separation": 0.3}})
    sc, state, h = model.scene, model.initial_state(), 2e-5
    model.rates(state, 0.0)
    blocks, offset, coupling, members, cstart, stepper = _cluster_matrix(model, state, h, block, 4)
    assert (np.diff(cstart) > 8).any() and coupling[0].size > 0  # merged, and coupled
    n = sc.n_nodes
    cluster = np.empty(n, dtype=np.int64)
    cluster[members] = np.repeat(np.arange(cstart.size - 1), np.diff(cstart))
    M = np.zeros((6 * n, 6 * n))
    P = np.empty((6, 6))
    for i in range(n):
        for k in np.flatnonzero(cluster == cluster[i]):
            pair_mobility(*(state.X[i] - state.X[k]), sc.eps, sc.fluid.viscosity, P)
            M[6 * i : 6 * i + 6, 6 * k : 6 * k + 6] = P
        M[6 * i + np.arange(3), 6 * i + np.arange(3)] += stepper.operator.slip[i]
    J = np.zeros((6 * n, 6 * n))
    Jb = model.load_jacobian(state)
    for k in range(n):
        for c in range(3):
            j = k + c - 1
            if 0 <= j < n and sc.owner[j] == sc.owner[k]:
                J[6 * k : 6 * k + 6, 6 * j : 6 * j + 6] = Jb[k, c]
    expected = np.eye(6 * n) - h * M @ J
    held = np.repeat(stepper.operator.held, 6)
    expected[held] = np.eye(6 * n)[held]
    got = _as_sparse(blocks, offset, coupling, members, cstart).toarray()
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12 * np.abs(expected).max())


def test_a_cell_bodys_columns_in_the_implicit_matrix_are_its_flow():
    """With the motor's reaction on a cell body (motor.body_radius), I - A = h M_c J must
    carry the motor node's load change to the body, moved with its moment: checked on a
    random motion against the regularized sums of every node's load (blob eps) and of the
    body's (blob = its radius, centred that far behind the motor), all in one cluster."""
    radius = 0.5
    model = _model({**SHORT, "motor": {"body_radius": radius}})
    sc, state, h = model.scene, model.initial_state(), 2e-5
    state.X[1:] += 1e-3 * np.random.default_rng(2).normal(size=(sc.n_nodes - 1, 3))
    n, mu = sc.n_nodes, sc.fluid.viscosity
    blocks, offset, coupling, members, cstart, stepper = _cluster_matrix(model, state, h, n, 1)
    A = _as_sparse(blocks, offset, coupling, members, cstart).toarray()
    dq = np.random.default_rng(3).normal(size=6 * n)
    Jb, dL = model.load_jacobian(state), np.zeros((n, 6))
    for k in range(n):
        for c in range(3):
            if 0 <= k + c - 1 < n:
                dL[k] += Jb[k, c] @ dq[6 * (k + c - 1) : 6 * (k + c)]
    (motor,) = model.bodied_nodes
    centre = np.array(sc.flagella[0].motor.position) - radius * np.array([0.0, 0.0, 1.0])
    g, m = dL[:, :3].copy(), dL[:, 3:].copy()
    g_body, m_body = g[motor].copy(), m[motor] + np.cross(state.X[motor] - centre, g[motor])
    g[motor] = m[motor] = 0.0
    u, w = rs_velocities(state.X, state.X, g, m, sc.eps, mu)
    ub, wb = rs_velocities(state.X, centre[None], g_body[None], m_body[None], radius, mu)
    expected = h * np.hstack([u + ub + g * stepper.operator.slip[:, None], w + wb]).ravel()
    free = ~np.repeat(stepper.operator.held, 6)
    got = ((np.eye(6 * n) - A) @ dq)[free]
    assert np.abs(wb).max() > 1e-3 * np.abs(w).max()  # the body's part is in the test
    np.testing.assert_allclose(got, expected[free], rtol=0, atol=1e-9 * np.abs(expected).max())


def test_the_cluster_factorization_solves_the_implicit_matrix_exactly():
    """Fig. 8's bundle in clusters of up to 16 blocks, several rods in one: the cluster
    blocks factored dense and the elastic coupling between clusters by Woodbury give the
    sparse direct solution of A x = b, in float64 to round-off, in float32 to its digits,
    for one right-hand side (LAPACK on the big clusters, Numba on the rest), for several at
    once, and for several on two clusters' unknowns alone (solved in those clusters, then
    coupled to the rest)."""
    from scipy.sparse.linalg import splu

    from flagsim.dynamics.operator import ClusterLU

    data = np.load(Path(__file__).parent / "data" / "fig8_bundle.npz")
    cfg = {"scene": {"layout": "ring", "n": 4}, "discretization": {"ds": 0.03, "eps_over_ds": 3.5}}
    model = Model(build_scene_from(to_config(cfg)))
    state = State(data["X"], data["D"], np.zeros((0, 3)))
    model.rates(state, float(data["t"]))
    b = np.random.default_rng(1).standard_normal((6 * model.scene.n_nodes, 2))
    expected = None
    for precision, rtol in (("float64", 1e-10), ("float32", 1e-3)):
        blocks, offset, coupling, members, cstart, _ = _cluster_matrix(
            model, state, 5e-6, 32, 16, precision
        )
        assert (np.diff(cstart) > 2 * 32).any()  # some cluster holds several rods' blocks
        if expected is None:
            A = _as_sparse(blocks, offset, coupling, members, cstart)
            exact = splu(A.tocsc())
            expected = exact.solve(b)
        lu = ClusterLU(blocks, offset, *coupling, members, cstart)
        assert lu._cols.size > 0  # the coupling columns are exercised
        assert lu._big.any() and not lu._big.all()  # both codes solve one right-hand side
        scale = np.abs(expected).max()
        assert np.abs(lu.solve(b) - expected).max() < rtol * scale
        assert np.abs(lu.solve(b[:, 1]) - expected[:, 1]).max() < rtol * scale
        # a right-hand side on two clusters only (a contact basis' columns): those alone
        mine = (6 * members[cstart[1] : cstart[3], None] + np.arange(6)).ravel()
        local = np.zeros_like(b)
        local[mine] = b[mine]
        want = exact.solve(local)
        assert np.abs(want[np.setdiff1d(np.arange(b.shape[0]), mine)]).max() > 0  # coupled
        got = lu.solve_within([1, 2], local)
        assert np.abs(got - want).max() < rtol * np.abs(want).max()


def test_a_singular_cluster_is_a_failed_step_not_a_wrong_one():
    from flagsim.dynamics.operator import ClusterLU

    members, cstart = np.arange(2), np.array([0, 1, 2])
    blocks = np.concatenate([np.eye(6).ravel(), np.diag([1.0, 0, 1, 1, 1, 1]).ravel()])
    none = np.zeros(0, dtype=np.int64)
    with pytest.raises(np.linalg.LinAlgError, match="cluster 1"):
        ClusterLU(blocks, np.array([0, 36, 72]), none, none, np.zeros(0), members, cstart)


def test_a_tight_bundle_needs_blocks_of_32_nodes():
    """Fig. 8's ring at t = 0.316 s (a state of the run with blocks of 16, which went
    unstable 0.1 ms later: a node's move doubling every two steps): the four flagella are
    pressed together over more of their length, and blocks of 16 leave the step map an
    eigenvalue of -1.33; the default 32 none below -1."""
    from flagsim.analysis.probes import step_map_eigenvalues
    from flagsim.dynamics.implicit import held_step

    model, start, t = saved_state("fig8_tight_bundle", precision="float64")
    low = {}
    for block, merge in ((16, 8), (32, 4)):
        step = held_step(model, start, t, 5e-6, block=block, merge=merge)
        low[block] = step_map_eigenvalues(model, start, step).real.min()
    assert low[16] < -1.1
    assert low[32] > -1.005


def test_a_step_map_past_minus_one_is_caught_and_the_substep_shortened():
    """Blocks of 16 in Fig. 8's tight bundle (0.316 s) leave the step map at 5 us an
    eigenvalue of -1.33 (test above): unwatched, the mode grows until substeps are rejected
    (three, pushing new points too deep into contact); watched, its growing velocity jump
    halves the substep while the mode is still ~1e-2 eps (twice in 60 steps), and the run
    goes on with fewer rejections (one; none while nodes in contact kept the lab frame)."""
    model, start, t0 = saved_state("fig8_tight_bundle")
    dt, steps = 5e-6, 60
    ends = {}
    for wobble in (np.inf, ImplicitControl().wobble):
        stepper = implicit_stepper(block=16, merge=8, first_merge=8, wobble=wobble)
        state, t = replay(model, stepper, start, t0, dt, steps)
        model.loads(state.X, state.D, t)
        ends[wobble] = (stepper, np.abs(model.sigma).max())
    (unwatched, _), (watched, strain) = ends.values()
    assert unwatched.rejected > watched.rejected
    assert watched.h < dt
    assert strain < 0.15  # shear/stretch strain stays that of the bundle


def test_a_hook_the_point_motor_shears_is_followed_as_eulers_step_follows_it():
    """fig4a's corner (eps = 5.5 ds, a 10.5 um filament, the point motor): the paper's Euler
    step (1.25e-7 s) shears the motor's segment smoothly, 0.0168, 0.0264, 0.0373, 0.0496,
    0.0654 at 1-5 ms (`flagsim experiment=fig4a discretization.eps_over_ds=5.5
    flagellum.filament.length=10.5 solver=euler t_end=0.006 output.triads=true`,
    docs/modelling.md).  At 5e-6 s the implicit step left that track at 3 ms (0.22, then
    erratic) with no zigzag for the watch to see; checking every substep's strain jump it
    stays on it (0.0028 off at 5 ms with a rejection's shortening held ``retry_hold`` = 30
    substeps, 1e-4 held 1000)."""
    cfg = {
        "discretization": {"eps_over_ds": 5.5},
        "flagellum": {"filament": {"length": 10.5}},
        "t_end": 0.005,
        "output": {"every": 1e-3, "triads": True},
    }
    ds = flagsim.simulate(cfg)
    scene = build_scene_from(to_config(cfg))
    shear = [np.abs(frame_strains(ds, scene, k)[1][0]).max() for k in range(1, ds.time.size)]
    euler = [0.0168, 0.0264, 0.0373, 0.0496, 0.0654]
    assert np.allclose(shear, euler, atol=0.003), shear


def test_clusters_grow_before_the_substep_shortens():
    """The same tight bundle with blocks of 16 in clusters of 4 blocks: failed substeps
    (from the twelfth step on) first grow the clusters, up to the cap, and only then halve the
    substep, which is back at 5 us after ``hold`` substeps (here 20), where clusters held
    at 8 blocks from the start take substeps down to 6e-7 s (the test above).  Grown, they
    stay: shrunk back in a bundle that lasts, they would let its modes grow again."""
    model, state, t = saved_state("fig8_tight_bundle")
    dt, steps = 5e-6, 60
    stepper = implicit_stepper(block=16, first_merge=4, merge=32, hold=20)
    blocks, shortened = [], []

    def watch(state, t):
        blocks.append(stepper.cluster_blocks)
        shortened.append(stepper.h < dt)

    replay(model, stepper, state, t, dt, steps, watch)
    grown = next(i for i, b in enumerate(blocks) if b > 4)
    assert grown < steps - 20 and (np.diff(blocks) >= 0).all()  # never shrunk after
    assert all(b == 32 for b, short in zip(blocks, shortened, strict=True) if short)
    model.loads(state.X, state.D, t)
    assert stepper.h == dt and stepper.accepted <= steps + stepper.control.hold
    assert stepper.rejected <= 4
    assert np.abs(model.sigma).max() < 0.15


def test_a_checkpoint_keeps_the_shortened_substep_so_a_resume_repeats_the_run(tmp_path):
    """A run whose substep was halved resumes from its checkpoint (taken on a refresh, as
    the writer's are) at that substep, with the step watch's memory, to the same state."""
    from types import SimpleNamespace

    from flagsim.simulation.output import load_checkpoint, save_checkpoint

    model, dt = _model(), 4e-5
    whole = implicit_stepper(max_turn=1e-3)  # the motor turns 25 mrad a step: h halves
    state = model.initial_state()
    for i in range(50):
        state = whole(model, state, i * dt, dt)
    assert whole.h < dt
    path = tmp_path / "r.ckpt.npz"
    sim = SimpleNamespace(t=50 * dt, step=50, dt=dt, state=state, stepper=whole)
    save_checkpoint(path, sim, 50 * dt)
    step, X, D, P, memory = load_checkpoint(path)
    resumed = implicit_stepper(max_turn=1e-3)
    resumed.recall(memory)
    a, b = state, State(X, D, P)
    for i in range(step, step + 30):
        a, b = whole(model, a, i * dt, dt), resumed(model, b, i * dt, dt)
    assert resumed.h == whole.h
    np.testing.assert_array_equal(a.X, b.X)


def test_a_contact_pair_across_two_clusters_moves_with_its_true_mobility():
    """Fig. 8's four flagella bundled at the paper's physics (0.70625 s of a run made before
    this fix, 5 us steps): clusters capped at 16 blocks leave a few contact pairs
    across two clusters (flagellum 0 at s = 1.86 um against flagellum 3 at s = 1.92 um).
    While such a pair was two terms, each point alone with its own cluster's mobility (their
    cross mobility, nearly their own at 0.08 um < eps, left explicit), it held a mode of the
    step map past -1: the largest node speed of the rates grew 182 -> 4190 um/s over 32
    steps, alternating between the two flagella, then burst to 2.8e4 um/s, six rejected
    substeps and halvings down to dt / 64 (at the default step such bursts made the
    bundle's flux ~14 % too high, docs/accuracy.md).  A contact's columns now reach the
    clusters near its node, so the pair is one term with its true relative mobility: 40
    steps, no remedy, the speeds a bundle's."""
    from .test_extremes import _stored_run_state

    data, cfg, model, memory = _stored_run_state("fig8_paper_burst", "motor.body_radius=1")
    dt = cfg.solver.dt
    stepper = implicit_stepper(block=cfg.solver.block, merge=cfg.solver.merge)
    stepper.recall(memory)
    state, t = State(data["X"], data["D"], np.zeros((0, 3))), float(data["t"])
    speeds = []
    for _ in range(40):
        state = stepper(model, state, t, dt)
        t += dt
        speeds.append(np.sqrt((model.rates(state, t).V ** 2).sum(axis=1)).max())
    cluster = stepper.operator.clusters_of()[2]  # of the one factorization, at the start
    assert stepper.factorizations == int(memory["factorizations"]) + 1
    assert (cluster[stepper.operator.pairs[:, 0]] != cluster[stepper.operator.pairs[:, 1]]).any()
    assert stepper.rejected == int(memory["rejected"])
    assert (stepper.remedies == memory["remedies"]).all()
    assert max(speeds) < 300  # um/s; 182 at the start


def test_through_a_tight_bundle_the_default_stepper_converges_as_the_step_shrinks():
    """Fig. 8's tight bundle (0.316 s, point pairs within D_m): 0.5 ms at 5, 2.5 and 1.25 us
    with the default stepper, step control on.  The gap to the finest run shrinks as the
    step does (measured 2.0x from 5 to 2.5 us, 0.00032 um at 5 us; with float64 sums,
    against 0.625 us, 1.5x and 2.2x at 5 and 2.5 us where a clean first order gives 2.3x
    and 3x).  While nodes in contact kept the lab frame with their rod blocks,
    5 us ended 0.0018 um off (docs/accuracy.md)."""
    model, start, t0 = saved_state("fig8_tight_bundle")
    ends = {}
    for dt in (5e-6, 2.5e-6, 1.25e-6):
        stepper = LinearlyImplicit()
        state, _ = replay(model, stepper, start, t0, dt, round(5e-4 / dt))
        assert stepper.rejected == 0
        ends[dt] = state.X
    gap = {dt: np.abs(ends[dt] - ends[1.25e-6]).max() for dt in (5e-6, 2.5e-6)}
    assert gap[5e-6] < 1e-3  # um
    assert gap[5e-6] > 1.5 * gap[2.5e-6]


def test_a_lone_rods_loads_show_no_sawtooth_between_refreshes(coarse_run):
    """`flagsim-probe refresh`: without contact every node's block turns with its triad, so
    a factorization 20 steps old follows forward Euler (at a step far below its limit) as
    closely as one fresh at every step, flux and nodes alike (measured: flux within 0.06
    and 0.04 of 4.43 um^3/s); in a bundle the aged one's flux runs +12 off where the fresh
    one's stays within 0.7 (docs/accuracy.md, and
    `test_a_bundle_frame_is_read_just_after_a_refresh`)."""
    from flagsim.analysis.probes import refresh

    euler, aged, fresh = refresh(coarse_run, None, 2e-4, [20, 1], 1e-7, skip=2).to_dict("records")
    assert euler["stepper"].startswith("euler") and aged["factorizations"] == 2
    assert fresh["factorizations"] == 40
    for row in (aged, fresh):
        assert row["largest_gap"] < 0.03 * abs(euler["mean_flux"])
    assert aged["node_gap_um"] < 1.5 * fresh["node_gap_um"]


def test_rotation_resistance_of_a_runs_shape_is_converged_in_the_spacing(coarse_run):
    """`flagsim-probe rotation-resistance`: the run's shape (one coarse rod, eps 0.35 um)
    turned rigidly needs the same thrust and pumps the same flux at filament spacings of
    0.1 and 0.08 um (eps/ds 3.5 and 4.4), with one flagellum "all" is the first alone, and
    a spacing where the resistance solve turns to noise (eps/ds > 4.5) is refused."""
    from flagsim.analysis.probes import rotation_resistance

    rows = rotation_resistance(coarse_run, None, [0.1, 0.08]).to_dict("records")
    coarse, coarse_alone, fine, _ = rows
    assert coarse["nodes"] < fine["nodes"] and coarse["flux_um3_s"] == coarse_alone["flux_um3_s"]
    assert abs(fine["thrust_pN"]) > 0 and abs(fine["flux_um3_s"]) > 0
    assert abs(float(coarse["flux_vs_finest_pct"])) < 1.0
    assert abs(float(coarse["thrust_vs_finest_pct"])) < 1.0
    with pytest.raises(ValueError, match="ill-conditioned"):
        rotation_resistance(coarse_run, None, [0.1, 0.07])


def test_bundle_motion_reads_a_turning_flagellum_as_mostly_a_rigid_turn(coarse_run):
    """`flagsim-probe bundle-motion` from a run's checkpoint (one coarse rod spinning up,
    CCW): seven samples over 0.5-2 ms, it turns the motor's way at under the motor's
    100 Hz, mostly rigidly (the part no rigid motion explains well under the node speed),
    and pushes the fluid away from the motor; a span no sample fits in is refused."""
    from flagsim.analysis.probes import bundle_motion

    median, low, high = bundle_motion(coarse_run, None, 2e-3, 2.5e-4, 5e-4).to_dict("records")
    assert median["samples"] == 7 and [r[""] for r in (median, low, high)] == [
        "median",
        "10 %",
        "90 %",
    ]
    assert 0 < low["turn_Hz"] <= median["turn_Hz"] <= high["turn_Hz"] < 100
    assert median["not_rigid_um_s"] < 0.2 * median["node_speed_um_s"]
    assert median["thrust_pN"] > 0 and median["flux_um3_s"] > 0
    with pytest.raises(ValueError, match="no sample"):
        bundle_motion(coarse_run, None, 1e-4, 2.5e-4, 5e-4)


def test_a_step_override_keeps_the_time_of_a_runs_checkpoint(coarse_run):
    """A checkpoint counts the run's own steps: measuring from it at another solver.dt (a
    bench override) starts at the checkpoint's time, 1 ms, not at its step count times the
    new step (the motors' angle would jump)."""
    from omegaconf import OmegaConf

    from flagsim.analysis.probes import run_state

    run_dt = OmegaConf.load(Path(coarse_run) / ".hydra" / "config.yaml").solver.dt
    rs = run_state(coarse_run, None, None, [f"solver.dt={run_dt / 4}"])
    config, t = rs.config, rs.t
    assert config.solver.dt == pytest.approx(run_dt / 4)
    assert t == pytest.approx(1e-3)
