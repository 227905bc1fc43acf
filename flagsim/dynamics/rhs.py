"""State -> velocities: elastic loads, contact, regularized Stokes flow, slip, motors.

Eqs. (14), (16)-(18): every node applies its elastic and repulsive load (g, m) to the fluid
as a regularized Stokeslet and rotlet; the centreline moves with the fluid plus the slip
-(1/alpha)(f + f^r) = g / (alpha ds); the triads turn with the fluid's angular velocity
w = 1/2 curl u.  Motor nodes are held at the tether and turned with the motor; passive
tracers move with u.  A motor node's load is the tether's reaction: into the fluid at the
node (the point motor), at a cell body behind the motors (``Motor.body_radius``), or
nowhere (the anchored motor, ``Motor.tether_reaction_on_fluid`` false).

A scene pays only for what it models: no contact search with one flagellum (or while no
two flagella's bounding boxes are within reach), no polymorph work without a schedule or
between kinks, no tracer work without tracers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagsim.kernels.contact import (
    add_repulsion,
    boxes_within,
    close_pairs,
)
from flagsim.kernels.rod import energies, hold_motors, load_jacobian, loads
from flagsim.kernels.stokes import rs_sums, rs_u_soa, rs_uw_soa, soa
from flagsim.model.motor import cell_body
from flagsim.model.polymorph import PolymorphSchedule
from flagsim.model.scene import Scene


@dataclass
class State:
    """Positions X (N, 3) um, triads D (N, 3, 3), tracer positions P (T, 3) um."""

    X: np.ndarray
    D: np.ndarray
    P: np.ndarray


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
            self.body_m[0] = (self.m[k] + np.cross(self.body_arms(X), self.g[k])).sum(axis=0)
            self.g[k] = 0.0
            self.m[k] = 0.0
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

    def sources(self, X: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, float]]:
        """Every regularized source of the last :meth:`loads`, as (positions (n, 3) um, forces,
        torques, blob um): the nodes' (blob eps) and, with a cell body, the body's (blob
        body_radius).  The flow anywhere is the sum of theirs."""
        out = [(X, self.g, self.m, self.scene.eps)]
        if self._bodied.size:
            out.append((self.body_center[None], self.body_g, self.body_m, self.body_radius))
        return out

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

    def rates(self, state: State, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Node velocity V (N, 3) um/s, triad angular velocity W (N, 3) rad/s, tracer
        velocity U (T, 3) um/s.  V and W of motor nodes are left as the fluid's:
        :meth:`constrain`, which every stepper calls after each update, overrides them."""
        g, m = self.loads(state.X, state.D, t)
        sc = self.scene
        dtype = self._dtype
        x = np.ascontiguousarray(state.X.T, dtype)
        gt, mt = np.ascontiguousarray(g.T, dtype), np.ascontiguousarray(m.T, dtype)
        p = np.ascontiguousarray(state.P.T, dtype)
        self._sums(x, gt, mt, p, sc.eps, sc.fluid.viscosity, self._uw, self._u_tracers)
        V = self._uw[:3].T + g * self._slip
        W = np.ascontiguousarray(self._uw[3:].T, np.float64)
        U = self._u_tracers.T.astype(np.float64) if state.P.shape[0] else state.P
        for at, gs, ms, blob in self.sources(state.X)[1:]:  # a cell body: float64, N pairs
            body, mu = (soa(at), soa(gs), soa(ms)), sc.fluid.viscosity
            uw = np.empty((6, sc.n_nodes))
            rs_uw_soa(soa(state.X), *body, blob, mu, uw)
            V = V + uw[:3].T
            W += uw[3:].T
            if state.P.shape[0]:
                u = np.empty((3, state.P.shape[0]))
                rs_u_soa(soa(state.P), *body, blob, mu, u)
                U = U + u.T
        return V, W, U

    def constrain(self, state: State, t: float) -> None:
        """Hold motor nodes at their tether and set their triads to the motor's at time t."""
        angles = np.array([mot.angle(t) for _, mot, _ in self._motors])
        hold_motors(state.X, state.D, self._held, self._held_at, self._base, angles)

    def motor_increments(self, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray]:
        """Motor nodes (H,) and their prescribed (dX, dtheta) from t0 to t1 (H, 6) [um, rad]."""
        turn = np.array([mot.angle(t1) - mot.angle(t0) for _, mot, _ in self._motors])
        dq = np.zeros((self._held.size, 6))
        dq[:, 3:] = turn[:, None] * self._base[:, 2]
        return self._held, dq

    def initial_state(self) -> State:
        """The scene's reference configuration with the motors at t = 0."""
        sc = self.scene
        state = State(sc.X0.copy(), sc.D0.copy(), sc.tracers0.copy())
        self.constrain(state, 0.0)
        return state

    def energy(self, state: State, t: float) -> np.ndarray:
        """Elastic energy per segment (S, 4): bend, twist, shear, stretch [g um^2/s^2]."""
        self.loads(state.X, state.D, t)
        sc = self.scene
        return energies(self.omega, self.sigma, sc.a, sc.b, self.omega0, sc.ds)
