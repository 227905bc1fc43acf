"""State -> velocities: elastic loads, contact, regularized Stokes flow, slip, motors.

Eqs. (14), (16)-(18): every node applies its elastic and repulsive load (g, m) to the fluid
as a regularized Stokeslet and rotlet; the centreline moves with the fluid plus the slip
-(1/alpha)(f + f^r) = g / (alpha ds); the triads turn with the fluid's angular velocity
w = 1/2 curl u.  Motor nodes are held at the tether and turned with the motor; passive
tracers move with u.  A motor node's load is the tether's reaction: into the fluid at the
node (the point motor), at a cell body behind the motors (``Motor.body_radius``), or
nowhere (the anchored motor, ``Motor.tether_reaction_on_fluid`` false).

With a rigid cell body (``Scene.body``) the motor nodes are held at the body's mounts,
their triads turned by the motors' angles relative to the body, and their loads (the
motors' reactions) are the body's external load, beside ``Scene.body_force`` and
``Scene.body_torque``.  The body's surface of regularized Stokeslets then takes the flow of
the nodes at its points and moves rigidly: free, at the velocity and angular velocity of
zero total force and torque (:func:`flagsim.dynamics.body.solve_surface`), or held fixed.
Its surface forces enter the flow of the nodes as one more source; :meth:`Model.rates`
returns the body's (U, W) as a fourth rate, which the steppers integrate with the nodes
(:meth:`Model.advance_body`).  The swimmer's fluid then receives no net force or torque but
the external ones.

A scene pays only for what it models: no contact search with one flagellum (or while no
two flagella's bounding boxes are within reach), no polymorph work without a schedule or
between kinks, no tracer work without tracers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flagsim.dynamics.body import (
    BodyState,
    advance_body,
    body_mobility,
    far_nodes,
    far_source_points,
    far_sources,
    from_far_sources,
    gather_load,
    solve_surface,
)
from flagsim.kernels.contact import (
    add_repulsion,
    boxes_within,
    close_pairs,
)
from flagsim.kernels.rigid import add_rigid_motion, moment_sum, place
from flagsim.kernels.rod import energies, hold_motors, load_jacobian, loads
from flagsim.kernels.stokes import rs_sums, rs_u_soa, rs_uw_soa
from flagsim.model.motor import cell_body, drive_acceleration, line_drag
from flagsim.model.polymorph import PolymorphSchedule
from flagsim.model.scene import Scene


@dataclass
class State:
    """Positions X (N, 3) um, triads D (N, 3, 3), tracer positions P (T, 3) um; the cell
    body's pose (None: a scene without one); the constant-torque motors' angles and rates."""

    X: np.ndarray
    D: np.ndarray
    P: np.ndarray
    body: BodyState | None = None
    # constant-torque motors (Motor.torque), in the order of the scene's motors: angle (rad)
    # relative to what holds them and rate (Hz), (M, 2); None without one
    drive: np.ndarray | None = None


@dataclass(frozen=True)
class Rates:
    """f(y) of a state (:meth:`Model.rates`): node velocity V (N, 3) um/s, triad angular
    velocity W (N, 3) rad/s, tracer velocity U (T, 3) um/s, and the rates of what the state
    carries beside its nodes, flat (None: nothing): the body's (U um/s, W rad/s) (6,), then
    the constant-torque motors' d(angle)/dt (rad/s) and d(rate)/dt (Hz/s), (M,) each."""

    V: np.ndarray
    W: np.ndarray
    U: np.ndarray
    carried: np.ndarray | None = None

    def mean(self, other: Rates) -> Rates:
        """The mean of two stages' rates (Heun's)."""
        carried = None if self.carried is None else 0.5 * (self.carried + other.carried)
        return Rates(
            0.5 * (self.V + other.V), 0.5 * (self.W + other.W), 0.5 * (self.U + other.U), carried
        )


def _soa(a: np.ndarray, dtype) -> np.ndarray:
    """(n, 3) -> contiguous (3, n) of ``dtype``, for the Stokes kernels."""
    return np.ascontiguousarray(a.T, dtype)


def _rows(which: np.ndarray) -> np.ndarray | slice:
    """The rows a mask picks: all of them as a slice (a view, no copy: without far sources,
    every step's case)."""
    return slice(None) if which.all() else which


def _soas(at: np.ndarray, g: np.ndarray, m: np.ndarray | None, dtype=np.float64) -> tuple:
    """A source's positions, forces and torques (n, 3) each (None: none) for the Stokes
    kernels."""
    return _soa(at, dtype), _soa(g, dtype), None if m is None else _soa(m, dtype)


class _Polymorph:
    """Intrinsic strain of one scheduled flagellum's segments as its kinks run (Fig. 3)."""

    def __init__(self, scene: Scene, f: int, schedule: PolymorphSchedule):
        first = scene.offsets[f] - f  # segments of flagellum f are contiguous in scene.seg
        self.segments = slice(first, first + scene.offsets[f + 1] - scene.offsets[f] - 1)
        self.s_mid = scene.s[scene.seg[self.segments]] + 0.5 * scene.ds[self.segments]
        self.base = scene.omega0[self.segments].copy()
        rest = scene.flagella[f].form
        forms = [rest] + [form for _, form in schedule.transitions]
        self.scale = np.array(
            [(f.kappa0 / rest.kappa0, f.kappa0 / rest.kappa0, f.tau0 / rest.tau0) for f in forms]
        )
        # While no kink is on the filament the state is constant: between these windows.
        length = self.s_mid[-1] + 0.5 * scene.ds[self.segments][-1]
        self.windows = [(t0, t0 + length / schedule.kink_speed) for t0 in schedule.times]
        self._times = np.asarray(schedule.times)
        self._delay = self.s_mid / schedule.kink_speed  # when each kink reaches each segment
        self.state = np.zeros(self.s_mid.size, dtype=np.int64)
        self._steady = (np.inf, -np.inf)  # interval of t over which self.state holds

    def update(self, t: float, omega0: np.ndarray) -> None:
        lo, hi = self._steady
        if lo <= t < hi:
            return
        state = np.searchsorted(self._times, t - self._delay)  # PolymorphSchedule.state
        if not np.array_equal(state, self.state) or hi < lo:
            self.state = state
            omega0[self.segments] = self.base * self.scale[state]
        if any(a <= t <= b for a, b in self.windows):
            self._steady = (t, t)  # a kink is running: recheck at the next call
        else:
            before = [b for _, b in self.windows if b < t]
            after = [a for a, _ in self.windows if a > t]
            self._steady = (max(before, default=-np.inf), min(after, default=np.inf))


def resolve_backend(backend: str) -> str:
    """ "auto" -> "cuda" where numba sees a real GPU, else "cpu"; "cpu" and "cuda" as given.

    Numba's CUDA simulator (NUMBA_ENABLE_CUDASIM=1) counts as no GPU here: it runs the
    kernels as Python, for testing, and is chosen only by asking for "cuda"."""
    if backend != "auto":
        return backend
    return "cuda" if cuda_available() and not simulated_cuda() else "cpu"


def cuda_available() -> bool:
    """Whether numba.cuda imports and sees a GPU (or its simulator)."""
    try:
        from numba import cuda
    except ImportError:  # a numba without its CUDA target and no numba-cuda installed
        return False
    return bool(cuda.is_available())


def simulated_cuda() -> bool:
    """Whether numba.cuda is numba's CPU simulator of a GPU."""
    from numba import config

    return bool(config.ENABLE_CUDASIM)


class Model:
    """The right-hand side of the rod-fluid system for one scene, with its work buffers.

    ``precision`` is that of the regularized Stokes sums ("float64" or "float32": about twice
    the pairs/s, relative velocity error ~1e-6), and of the implicit stepper's factorization;
    the state and the rod mechanics are float64.  ``backend`` is where those sums run:
    "cpu" (threaded Numba) or "cuda" (an NVIDIA GPU, :mod:`flagsim.kernels.stokes_cuda`);
    :func:`resolve_backend` turns "auto" into one of them.
    """

    def __init__(self, scene: Scene, precision: str = "float64", backend: str = "cpu"):
        self.scene = scene
        self.precision = np.dtype(precision)
        self.backend = backend
        self._sums = rs_sums
        if backend == "cuda":
            from flagsim.kernels.stokes_cuda import CudaSums  # imports numba.cuda

            self._sums = CudaSums()
        elif backend != "cpu":
            raise ValueError(f"backend must be cpu or cuda, got {backend!r}")
        self._dtype = self.precision
        n, nseg = scene.n_nodes, scene.seg.size
        self.g = np.zeros((n, 3))
        self.m = np.zeros((n, 3))
        self.omega = np.zeros((nseg, 3))
        self.sigma = np.zeros((nseg, 3))
        self.omega0 = scene.omega0.copy()
        self.pairs = np.zeros((0, 2), dtype=np.int64)  # point pairs within D_m (last loads)
        self.g_contact = np.zeros((n, 3))  # the repulsion's part of g
        self.last_contact_t = None  # s: the last time two flagella were within D_m
        self._uw = np.empty((6, n), self._dtype)
        self._u_tracers = np.empty((3, scene.tracers0.shape[0]), self._dtype)
        self._slip = 1.0 / (scene.fluid.drag * scene.ds_node)[:, None]
        self._contact = scene.n_flagella > 1
        self._polymorphs = [
            _Polymorph(scene, f, fl.polymorph)
            for f, fl in enumerate(scene.flagella)
            if fl.polymorph is not None and fl.polymorph.transitions
        ]
        self._motors = [
            (scene.motor_node[f], scene.flagella[f].motor, scene.motor_base[f])
            for f in range(scene.n_flagella)
            if scene.motor_node[f] >= 0
        ]
        self._silent = np.array(
            [k for k, mot, _ in self._motors if not mot.tether_reaction_on_fluid], dtype=np.int64
        )
        self._held = np.array([k for k, _, _ in self._motors], dtype=np.int64)
        self._held_at = np.array([mot.position for _, mot, _ in self._motors]).reshape(-1, 3)
        self._base = np.array([base for _, _, base in self._motors]).reshape(-1, 3, 3)
        bodied = [(k, mot) for k, mot, _ in self._motors if mot.body_radius > 0]
        self._bodied = np.array([k for k, _ in bodied], dtype=np.int64)
        self.body_radius, self.body_center = cell_body([mot for _, mot in bodied])
        self.body_g = np.zeros((1, 3))  # the body's load on the fluid (last loads)
        self.body_m = np.zeros((1, 3))
        # constant-torque motors: their places among the motors, first segments, set torques
        # over a lower bound of their flagella's drag (flagsim.model.motor.drive_acceleration)
        self._driven = np.array(
            [i for i, (_, mot, _) in enumerate(self._motors) if mot.torque is not None], np.int64
        )
        firsts = scene.offsets[:-1] - np.arange(scene.n_flagella)
        self._driven_segment = np.array(
            [firsts[scene.owner[self._motors[i][0]]] for i in self._driven], np.int64
        )
        self._driven_drag = np.array(
            [
                line_drag(scene.fluid.viscosity, scene.eps, float(scene.view(scene.s, f)[-1]))
                for f in scene.owner[[self._motors[i][0] for i in self._driven]]
            ]
        )
        self.mobility = None  # a rigid cell body's factored surface (Scene.body)
        if scene.body is not None:
            self.mobility = body_mobility(scene.body, scene.fluid.viscosity, precision)
            self._silent = self._held  # their loads are the body's
            # the mounts and the motors' base triads in the body frame, from the pose at t = 0
            R0 = self.initial_body().rotation
            self._mount_at = (self._held_at - np.asarray(scene.body_center, float)) @ R0
            self._base = self._base @ R0
            n = self.mobility.n_points
            self.body_forces = np.zeros((n, 3))  # on the fluid at the surface (last solve)
            self.body_points = np.zeros((n, 3))  # where they act, um
            self.body_kinematics = np.zeros(6)  # U um/s, W rad/s of the last solve
            self.far = np.zeros(scene.n_nodes, dtype=bool)  # nodes its far field serves
            self._surface = (np.zeros((3, n), self._dtype), np.zeros((3, n), self._dtype))
            self.reaction = (np.zeros((self._held.size, 3)), np.zeros((self._held.size, 3)))

    def polymorph_state(self) -> np.ndarray:
        """Form index per segment (S,): 0 the rest form, i after the i-th transition."""
        state = np.zeros(self.scene.seg.size, dtype=np.int64)
        for p in self._polymorphs:
            state[p.segments] = p.state
        return state

    def loads(self, X: np.ndarray, D: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Force and torque (N, 3) each node applies to the fluid [g um/s^2, g um^2/s^2]."""
        sc = self.scene
        for p in self._polymorphs:
            p.update(t, self.omega0)
        loads(X, D, sc.seg, sc.ds, sc.a, sc.b, self.omega0, self.g, self.m, self.omega, self.sigma)
        had_contact = self.pairs.shape[0] > 0
        if self._contact and boxes_within(X, sc.offsets, sc.contact.distance):
            self.pairs = close_pairs(X, sc.owner, sc.contact.distance)
        else:
            self.pairs = self.pairs[:0]
        if self.pairs.shape[0]:
            self.g_contact[:] = 0.0
            add_repulsion(
                X, self.pairs, sc.ds_node, sc.contact.distance, sc.contact.stiffness, self.g_contact
            )
            self.g += self.g_contact
            self.last_contact_t = t
        elif had_contact:
            self.g_contact[:] = 0.0
        if self._bodied.size:
            k = self._bodied
            self.body_g[0] = self.g[k].sum(axis=0)
            self.body_m[0] = moment_sum(self.body_center, X[k], self.g[k], self.m[k])[3:]
            self.g[k] = 0.0
            self.m[k] = 0.0
        if self.mobility is not None:
            k = self._held
            self.reaction = (self.g[k].copy(), self.m[k].copy())
        if self._silent.size:
            self.g[self._silent] = 0.0
            self.m[self._silent] = 0.0
        return self.g, self.m

    def body_arms(self, X: np.ndarray) -> np.ndarray:
        """From the cell body's centre to each of its motor nodes (B, 3), um: a reaction moved
        from its node to the centre carries this arm's moment with it, so the flagella with
        their body stay force- and torque-free, as with the point motor."""
        return X[self._bodied] - self.body_center

    @property
    def bodied_nodes(self) -> np.ndarray:
        """Motor nodes whose reaction the cell body carries (empty without a body)."""
        return self._bodied

    def source_table(self, X: np.ndarray) -> np.ndarray:
        """Where each node's load enters the fluid, for the implicit stepper's mobility
        (N, 7): position (um), blob (um), arm (um) of
        :func:`flagsim.kernels.implicit.source_mobility`."""
        table = np.zeros((X.shape[0], 7))
        table[:, :3] = X
        table[:, 3] = self.scene.eps
        if self._bodied.size:
            table[self._bodied, :3] = self.body_center
            table[self._bodied, 3] = self.body_radius
            table[self._bodied, 4:] = self.body_arms(X)
        return table

    def sources(
        self, X: np.ndarray
    ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray | None, float]]:
        """Every regularized source of the last :meth:`loads`, as (positions (n, 3) um, forces,
        torques, blob um): the nodes' (blob eps) and, with a cell body, the body's (blob
        body_radius).  The flow anywhere is the sum of theirs."""
        out = [(X, self.g, self.m, self.scene.eps)]
        if self._bodied.size:
            out.append((self.body_center[None], self.body_g, self.body_m, self.body_radius))
        if self.mobility is not None:
            out.append((self.body_points, self.body_forces, None, self.mobility.eps))
        return out

    def state_loads(self, state: State, t: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`loads` of ``state`` and, with a cell body, its solve at the state's pose:
        what :meth:`sources` then gives is the whole flow of the state."""
        g, m = self.loads(state.X, state.D, t)
        if self.mobility is not None:
            self._solve_body(state, _soas(state.X, g, m, self._dtype))
        return g, m

    def _solve_body(self, state: State, nodes: tuple) -> None:
        """The body's surface forces and (U, W) in the flow of the nodes' last loads (``nodes``:
        their positions, forces and torques, (3, N) each in the sums' precision), under the
        motors' reactions and the external load (``body_forces``, ``body_kinematics``)."""
        sc, mob, pose, dtype = self.scene, self.mobility, state.body, self._dtype
        at, at_soa = np.empty((mob.n_points, 3)), np.empty((3, mob.n_points), dtype)
        place(mob.points, pose.center, pose.rotation, at, at_soa)
        if mob.far is not None:
            self.far = far_nodes(mob, pose, state.X)
        u = self._velocity_of_nodes(at_soa, nodes, self._near())
        if self.far.any():
            at_far = _soa(far_source_points(mob, pose), dtype)
            u += from_far_sources(mob, pose, self._velocity_of_nodes(at_far, nodes, self.far).T).T
        force, torque = gather_load(pose.center, state.X[self._held], *self.reaction)
        load = np.concatenate([force + sc.body_force, torque + sc.body_torque])
        solve = solve_surface(mob, pose, u, load=load if sc.body_free else None)
        self.body_points, self.body_forces, self._surface = at, solve.forces, (at_soa, solve.soa)
        self.body_kinematics = np.concatenate([solve.velocity, solve.angular_velocity])

    def _near(self) -> np.ndarray | slice:
        """The nodes the body's own surface serves (all but its far sources')."""
        return slice(None) if self.mobility.far is None else _rows(~self.far)

    def _velocity_of_nodes(self, at: np.ndarray, nodes: tuple, k: np.ndarray | slice) -> np.ndarray:
        """Velocity (3, n) um/s at the points ``at`` (3, n) of the nodes ``k`` (a mask or a
        slice) of ``nodes`` (as :meth:`_solve_body`'s), in the sums' precision."""
        sc = self.scene
        u = np.zeros(at.shape, self._dtype)
        rs_u_soa(at, *(a[:, k] for a in nodes), sc.eps, sc.fluid.viscosity, u)
        return u

    def _add_surface_flow(self, state: State, x: np.ndarray, uw: np.ndarray) -> None:
        """uw (6, N) += (u, w) at the nodes x (3, N) of the body's surface forces of the last
        solve: the surface's own sums at the nodes near it, its equivalent sources' at the
        far ones (:func:`flagsim.dynamics.body.far_field`), in the sums' precision."""
        dtype, mob = self._dtype, self.mobility
        groups = [(self._near(), *self._surface, mob.eps)]
        if self.far.any():
            at, g, _, blob = far_sources(mob, state.body, self.body_forces)
            groups.append((self.far, _soa(at, dtype), _soa(g, dtype), blob))
        for k, at, g, blob in groups:
            targets = x[:, k]
            part = np.empty((6, targets.shape[1]), dtype)
            rs_uw_soa(targets, at, g, None, blob, mob.mu, part)
            uw[:, k] += part

    def load_parts(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """The last :meth:`loads` (g, m) split by what applies them: "motor" (the motor
        nodes: with the point motor, the tether's reaction; with a cell body nothing, the
        body carries it, :meth:`sources`), "hook" (the hooks' other
        nodes), "filament" (their elastic loads) and "contact" (the repulsion).  They sum to
        (g, m), so the flow, linear in the loads, splits the same way."""
        sc = self.scene
        hook = np.concatenate(
            [sc.view(sc.s, f) <= fl.hook_length + 1e-9 for f, fl in enumerate(sc.flagella)]
        )
        motor = np.zeros(sc.n_nodes, dtype=bool)
        motor[self._held] = True
        elastic = self.g - self.g_contact
        parts = {}
        for name, where in (
            ("motor", motor),
            ("hook", hook & ~motor),
            ("filament", ~hook & ~motor),
        ):
            keep = where[:, None]
            parts[name] = (np.where(keep, elastic, 0.0), np.where(keep, self.m, 0.0))
        parts["contact"] = (self.g_contact.copy(), np.zeros_like(self.m))
        return parts

    @property
    def contact_pairs(self) -> int:
        """Number of point pairs of different flagella within D_m at the last loads."""
        return int(self.pairs.shape[0])

    def load_jacobian(self, state: State) -> np.ndarray:
        """Jacobian of the rods' elastic loads (g, m) on the fluid by node, (N, 3, 6, 6).

        J[k, c] = d(g, m)_k / d(X, theta)_{k + c - 1}, theta the rotation vector turning a
        node's triad (lab frame), block-tridiagonal, by central differences.  The contacts'
        stiffness is the implicit stepper's own (``LinearlyImplicit._contact_terms``).
        Rows of motor nodes whose tether absorbs the load are zero, as their loads are.
        """
        sc = self.scene
        h = 1e-5 * float(sc.ds.min())
        J = load_jacobian(state.X, state.D, sc.seg, sc.ds, sc.a, sc.b, self.omega0, h, 1e-5)
        J[self._silent] = 0.0
        return J

    def rates(self, state: State, t: float) -> Rates:
        """f(y) at ``state`` and ``t`` (:class:`Rates`).  V and W of motor nodes are left as
        the fluid's: :meth:`constrain`, which every stepper calls after each update,
        overrides them."""
        g, m = self.loads(state.X, state.D, t)
        sc = self.scene
        dtype = self._dtype
        x, gt, mt = _soas(state.X, g, m, dtype)
        if self.mobility is not None:
            self._solve_body(state, (x, gt, mt))
        p = _soa(state.P, dtype)
        self._sums(x, gt, mt, p, sc.eps, sc.fluid.viscosity, self._uw, self._u_tracers)
        if self.mobility is not None:  # a free body's surface, in the sums' precision
            self._add_surface_flow(state, x, self._uw)
        V = self._uw[:3].T + g * self._slip
        W = np.ascontiguousarray(self._uw[3:].T, np.float64)
        U = self._u_tracers.T.astype(np.float64) if state.P.shape[0] else state.P
        mu, extra = sc.fluid.viscosity, self.sources(state.X)[1:]
        if self._bodied.size:  # the tethered body's one blob: float64, N pairs
            at, gs, ms, blob = extra[0]
            uw = np.empty((6, sc.n_nodes))
            rs_uw_soa(_soa(state.X, np.float64), *_soas(at, gs, ms), blob, mu, uw)
            V = V + uw[:3].T
            W += uw[3:].T
        for k, (at, gs, ms, blob) in enumerate(extra if state.P.shape[0] else []):
            kind = np.float64 if k == 0 and self._bodied.size else dtype
            u = np.empty((3, state.P.shape[0]), kind)
            rs_u_soa(_soa(state.P, kind), *_soas(at, gs, ms, kind), blob, mu, u)
            U = U + u.T
        if self.mobility is not None or self._driven.size:
            return Rates(V, W, U, self._carried_rates(state, t))
        return Rates(V, W, U)

    def _carried_rates(self, state: State, t: float) -> np.ndarray:
        """:attr:`Rates.carried` of ``state`` at ``t``."""
        parts = [self.body_kinematics] if self.mobility is not None else []
        if self._driven.size:
            motors = [self._motors[i][1] for i in self._driven]
            set_torque = np.array([mot.torque_at(t) for mot in motors])
            j, sc = self._driven_segment, self.scene
            hook = sc.a[j, 2] * (self.omega0[j, 2] - self.omega[j, 2])
            tau = np.array([mot.response_time for mot in motors])
            parts.append(2.0 * math.pi * state.drive[:, 1])
            parts.append(drive_acceleration(set_torque, hook, self._driven_drag, tau))
        return np.concatenate(parts)

    def advanced(self, state: State, carried: np.ndarray | None, dt: float) -> dict:
        """What ``state`` carries beside its nodes after ``dt`` (s) at the rates ``carried``
        of :meth:`rates` (None: none), as State's fields ``body`` and ``drive``: the body's
        pose turned and moved (a body held fixed stays), the motors' angles and rates
        stepped by forward Euler."""
        body, drive = state.body, state.drive
        if carried is None:
            return {"body": body, "drive": drive}
        if body is not None and self.scene.body_free:
            U, W = carried[:3], carried[3:6]
            body = advance_body(BodyState(body.center, body.quaternion, U, W), dt)
        if drive is not None:
            n = self._driven.size
            rates = carried[carried.size - 2 * n :].reshape(2, n).T
            drive = drive + dt * rates
        return {"body": body, "drive": drive}

    def motor_rates(self, state: State, t: float) -> np.ndarray:
        """Each flagellum's motor rate (F,) Hz at t relative to what holds it (0: none):
        the schedule's, a constant-torque motor's from the state."""
        out = np.zeros(self.scene.n_flagella)
        for k, mot, _ in self._motors:
            out[self.scene.owner[k]] = mot.rate_at(t) if mot.torque is None else np.nan
        if self._driven.size:
            out[self.scene.owner[self._held[self._driven]]] = state.drive[:, 1]
        return out

    def constrain(self, state: State, t: float) -> None:
        """Hold motor nodes at their tether and set their triads to the motor's at time t."""
        angles = np.array([mot.angle(t) for _, mot, _ in self._motors])
        if self._driven.size:
            angles[self._driven] = state.drive[:, 0]
        held_at, base = self.mount_frames(state.body)
        hold_motors(state.X, state.D, self._held, held_at, base, angles)

    def mount_frames(self, body: BodyState | None) -> tuple[np.ndarray, np.ndarray]:
        """Where the motor nodes are held (H, 3) um and their motors' base triads (H, 3, 3)
        (rows D^1, D^2, D^3): the tethers', or the body's mounts at its pose ``body``."""
        if self.mobility is None or body is None:
            return self._held_at, self._base  # a body's are in its frame: not without a pose
        R = body.rotation
        return body.center + self._mount_at @ R.T, self._base @ R.T

    def motor_increments(
        self,
        t0: float,
        t1: float,
        state: State | None = None,
        carried: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Motor nodes (H,) and their prescribed (dX, dtheta) from t0 to t1 (H, 6) [um, rad]:
        the motors' turns (a constant-torque motor's at ``state``'s rate), and on a cell body
        (``state``'s pose, moving at the (U, W) of ``carried``, :meth:`rates`' fourth) the
        body's rigid motion over t1 - t0."""
        turn = np.array([mot.angle(t1) - mot.angle(t0) for _, mot, _ in self._motors])
        if self._driven.size and state is not None:
            turn[self._driven] = 2.0 * math.pi * state.drive[:, 1] * (t1 - t0)
        dq = np.zeros((self._held.size, 6))
        body = None if state is None else state.body
        _, base = self.mount_frames(body)
        dq[:, 3:] = turn[:, None] * base[:, 2]
        if body is not None and carried is not None and self.scene.body_free:
            U, W, at = carried[:3], carried[3:6], state.X[self._held]
            add_rigid_motion(U, W, body.center, at, t1 - t0, dq)
        return self._held, dq

    def initial_state(self) -> State:
        """The scene's reference configuration with the motors at t = 0."""
        sc = self.scene
        body = self.initial_body()
        drive = None
        if self._driven.size:
            drive = np.zeros((self._driven.size, 2))
            drive[:, 1] = [self._motors[i][1].rate for i in self._driven]
        state = State(sc.X0.copy(), sc.D0.copy(), sc.tracers0.copy(), body, drive)
        self.constrain(state, 0.0)
        return state

    def initial_body(self) -> BodyState | None:
        """The body's pose at t = 0, at rest (None: no body)."""
        sc = self.scene
        if sc.body is None:
            return None
        return BodyState(np.array(sc.body_center, float), np.array(sc.body_quaternion, float))

    def energy(self, state: State, t: float) -> np.ndarray:
        """Elastic energy per segment (S, 4): bend, twist, shear, stretch [g um^2/s^2]."""
        self.state_loads(state, t)
        sc = self.scene
        return energies(self.omega, self.sigma, sc.a, sc.b, self.omega0, sc.ds)
