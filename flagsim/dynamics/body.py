"""A rigid cell body in regularized Stokes flow: its state, its mobility problem, its flow.

The body's surface points x_i = c + R p_i (centre c, rotation R of the body's quaternion,
body-frame points p_i of :func:`flagsim.model.body.surface`) carry regularized Stokeslets
g_i, the forces the body applies to the fluid (g um/s^2), blob ``Body.blob``.  Given the
flow u_ext that every other source (the flagella's nodes) makes at the points, and the
external force F and torque T on the body about its centre (the motors' reactions, gravity,
an applied couple), the body's velocity U (um/s), angular velocity W (rad/s) and the g_i
solve

    sum_k M(x_i - x_k) g_k + u_ext(x_i) = U + W x (x_i - c)     on every point (no slip),
    sum_i g_i = F,   sum_i (x_i - c) x g_i = T                  (the body's balance),

M the Stokeslet block of :func:`flagsim.kernels.stokes.pair_mobility`.  Writing K for the
map (U, W) -> U + W x r_i, the solution is (U, W) = (K^T M^-1 K)^-1 ((F, T) + K^T y) and
g = M^-1 K (U, W) - y, y = M^-1 u_ext.  M and K are constant in the body frame, where
M(R p) = R M(p) R^T: :func:`body_mobility` factors M (Cholesky) and forms M^-1 K, the 6 x 6
resistance, its inverse and M^-1 itself once, so a step rotates u_ext, F and T into the
body frame and costs one product with M^-1 (in the flow sums' precision, over its lower
triangle: half a pass over the matrix, where two triangular solves took two).  The balance
sum g_i = F, sum r_i x g_i = T holds to round-off whatever the error of y, since K^T g =
(K^T M^-1 K) (U, W) - K^T y by construction.

A free swimmer: the motors' reactions on their nodes, moved onto the body with their
moments (:func:`gather_load`), are F and T.  Then the fluid receives sum g_i plus the
flagella's other nodes' loads, which is the flagella's total elastic load: zero, the
swimmer is force- and torque-free.  One explicit step of body and flagella:

1. hold the motor nodes at :func:`mount_frames` of the body's pose, their triads turned by
   the motors' angles relative to the body (:func:`flagsim.kernels.rod.hold_motors`);
2. the rods' loads; the motor nodes' loads become F, T (:func:`gather_load`) and leave the
   nodes (as :meth:`flagsim.dynamics.rhs.Model.loads` does for its tethered body);
3. u_ext = :func:`induced_velocity` at :func:`surface_points` from the nodes' loads;
4. :func:`solve_surface` gives U, W and the surface forces;
5. the nodes move with their own flow plus :func:`body_flow`, the motor nodes with
   :func:`mount_motion`, the body by :func:`advance_body`.

Every source keeps its own blob: the flow of the surface uses the body's, that of the nodes
(at the surface too) the flagella's eps.  The coupling is then symmetric only up to
O(|eps^2 - blob^2| / d^2) at distance d, as for the tethered body's single blob.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import cho_factor, cho_solve, get_blas_funcs

from flagsim.hydro import rs_velocities, rs_velocity
from flagsim.kernels.rigid import (
    add_rigid_motion,
    advance_quaternion,
    moment_sum,
    quaternion_matrix,
    rigid_solution,
    to_body_frame,
)
from flagsim.kernels.stokes import cross_mobility, dense_mobility
from flagsim.model.body import Body, inflated, lattice, surface
from flagsim.model.motor import align_z

Source = tuple[np.ndarray, np.ndarray, np.ndarray | None, float]


@dataclass
class BodyState:
    """The body's pose and kinematics (lab frame): ``center`` (3,) um, ``quaternion`` (4,)
    unit, (w, x, y, z), turning the body frame into the lab frame, ``velocity`` (3,) um/s
    and ``angular_velocity`` (3,) rad/s (those of the last solve)."""

    center: np.ndarray = field(default_factory=lambda: np.zeros(3))
    quaternion: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def rotation(self) -> np.ndarray:
        """The (3, 3) matrix of :attr:`quaternion`: lab vector = R @ body vector, kept once
        computed (a pose is not changed in place: a step makes a new one; kept by hand, as
        functools.cached_property's lock costs more than the matrix)."""
        R = self.__dict__.get("_rotation")
        if R is None:
            R = self.__dict__["_rotation"] = quaternion_matrix(np.asarray(self.quaternion, float))
        return R


def advance_body(state: BodyState, dt: float) -> BodyState:
    """The pose after ``dt`` (s) at the state's velocity and angular velocity (shared with
    the new pose: poses are not changed in place)."""
    w = np.asarray(state.angular_velocity, float)
    return BodyState(
        center=state.center + dt * state.velocity,
        quaternion=advance_quaternion(np.asarray(state.quaternion, float), w, dt),
        velocity=state.velocity,
        angular_velocity=w,
    )


@dataclass(frozen=True, eq=False)
class BodyMobility:
    """The body's surface and its factored self-mobility, in the body frame.

    ``points`` (n, 3) um and ``weights`` (n,) um^2 of :func:`flagsim.model.body.surface`;
    ``eps`` the blob (um), ``mu`` the viscosity (g/(um s)); ``mk`` = M^-1 K (3n, 6), K of
    :func:`rigid_map`; ``resistance`` = K^T M^-1 K (6, 6): (force, torque about the centre)
    of the rigid motion (U, W) in a fluid at rest; ``mobility`` its inverse, (U, W) of a
    (force, torque); ``inverse`` M^-1 (3n, 3n) in ``precision``'s dtype, Fortran order (the
    step reads its lower triangle).
    """

    body: Body
    mu: float
    points: np.ndarray
    weights: np.ndarray
    eps: float
    mk: np.ndarray
    resistance: np.ndarray
    mobility: np.ndarray
    inverse: np.ndarray
    far: FarField | None = None

    @property
    def n_points(self) -> int:
        return self.points.shape[0]


@dataclass(frozen=True, eq=False)
class FarField:
    """Equivalent sources for a body's surface where it is far: ``points`` (p, 3) um in the
    body frame, on the body grown by a third of its narrowest radius; ``forces`` = E (3p,
    3n), which takes the surface's forces (body frame, node-major) to theirs; ``distance``
    (um): beyond it from the surface, at the flagella's nodes, their flow stands for the
    surface's (:func:`far_field`)."""

    points: np.ndarray
    forces: np.ndarray
    distance: float


#: Nodes this many narrowest radii from a body's surface are far (:func:`far_field`).
FAR = 3.0


def far_field(body: Body, points: np.ndarray, mu: float, precision: str) -> FarField | None:
    """``body.far_sources`` equivalent sources for its surface ``points`` (n, 3) um, body
    frame (None where the surface has fewer than twice as many points).

    The p sources sit on the body grown by r/3 (r its narrowest radius), and E is fitted,
    by least squares, so that their Stokeslets (the body's blob) give the surface's flow on
    3p check points on the body grown by 3 r: beyond that the flow of the surface is
    smooth, and theirs stands for it (an exterior Stokes flow is set by its values on the
    check surface).  For 100 sources on the ecoli body (314 points) their flow, velocity
    and angular velocity, is within 1e-3 of the largest there for any surface forces,
    where the surface's own drags are good to 1 %.  By the mobility's symmetry the same E carries
    the reverse sum: the velocity the far nodes make at the surface points is E^T of theirs
    at the sources, exact for Stokeslets of one blob and within O(eps^2 / d^2) for the
    nodes' own at distance d, as for the surface's own sums with the nodes (the module
    docstring).  tests/test_body.py checks both for any forces."""
    p, n = body.far_sources, points.shape[0]
    if p == 0 or n < 2 * p:
        return None
    r = body.shape.min_radius
    sources = lattice(inflated(body.shape, r / 3.0), p).points
    check = lattice(inflated(body.shape, FAR * r), 3 * p).points
    of_sources = cross_mobility(check, sources, body.blob, mu, 3)
    of_surface = cross_mobility(check, np.ascontiguousarray(points), body.blob, mu, 3)
    E = np.linalg.lstsq(of_sources, of_surface, rcond=1e-10)[0]
    return FarField(sources, np.ascontiguousarray(E, precision), FAR * r)


def far_nodes(mob: BodyMobility, state: BodyState, X: np.ndarray) -> np.ndarray:
    """Which of the points X (n, 3) um are far enough from the body that its equivalent
    sources stand for its surface there (all False without them)."""
    if mob.far is None:
        return np.zeros(X.shape[0], dtype=bool)
    inside = (X - state.center) @ state.rotation
    return mob.body.shape.signed_distance(inside) > mob.far.distance


def far_sources(mob: BodyMobility, state: BodyState, forces: np.ndarray) -> Source:
    """The equivalent sources (positions, forces, None, blob) that stand for the surface
    ``forces`` (n, 3) far from the body, lab frame."""
    far, R = mob.far, state.rotation
    g = far.forces @ (forces @ R).ravel().astype(far.forces.dtype)
    return far_source_points(mob, state), g.reshape(-1, 3).astype(np.float64) @ R.T, None, mob.eps


def far_source_points(mob: BodyMobility, state: BodyState) -> np.ndarray:
    """The equivalent sources' positions (p, 3) um, lab frame."""
    return state.center + mob.far.points @ state.rotation.T


def from_far_sources(mob: BodyMobility, state: BodyState, u: np.ndarray) -> np.ndarray:
    """The velocity (n, 3) um/s at the surface points of what makes the velocity ``u`` (p,
    3) at the equivalent sources, from far (E^T, the reverse of :func:`far_sources`)."""
    far, R = mob.far, state.rotation
    ub = (np.asarray(u) @ R).ravel().astype(far.forces.dtype) @ far.forces
    return ub.reshape(-1, 3).astype(np.float64) @ R.T


def rigid_map(points: np.ndarray) -> np.ndarray:
    """K (3n, 6): the velocities U + W x r_i of points r_i (n, 3) from (U, W)."""
    n = points.shape[0]
    K = np.zeros((n, 3, 6))
    K[:, :, :3] = np.eye(3)
    x, y, z = points.T
    # W x r = -[r]_x W
    K[:, 0, 4], K[:, 0, 5] = z, -y
    K[:, 1, 3], K[:, 1, 5] = -z, x
    K[:, 2, 3], K[:, 2, 4] = y, -x
    return K.reshape(3 * n, 6)


def body_mobility(body: Body, mu: float, precision: str = "float64") -> BodyMobility:
    """Discretize ``body`` (:func:`flagsim.model.body.surface`) and factor its mobility in a
    fluid of viscosity ``mu`` (g/(um s)): once per body, O(n^3); M^-1 kept in ``precision``
    ("float64" or "float32", as the flow sums)."""
    if not (math.isfinite(mu) and mu > 0):
        raise ValueError(f"fluid.viscosity must be positive, got {mu!r}")
    s = surface(body)
    M = dense_mobility(np.ascontiguousarray(s.points), body.blob, mu, 3)
    factor = cho_factor(M, lower=True, overwrite_a=True)
    K = rigid_map(s.points)
    mk = cho_solve(factor, K)
    inverse = np.asfortranarray(cho_solve(factor, np.eye(K.shape[0])), precision)
    resistance = K.T @ mk
    resistance = 0.5 * (resistance + resistance.T)
    return BodyMobility(
        body=body,
        mu=float(mu),
        points=s.points,
        weights=s.weights,
        eps=body.blob,
        mk=mk,
        resistance=resistance,
        mobility=np.linalg.inv(resistance),
        inverse=inverse,
        far=far_field(body, s.points, mu, precision),
    )


def surface_points(mob: BodyMobility, state: BodyState) -> np.ndarray:
    """The surface points (n, 3) in the lab frame (um)."""
    return state.center + mob.points @ state.rotation.T


@dataclass(frozen=True)
class SurfaceSolve:
    """The body's rigid motion and surface forces of one solve (lab frame): ``velocity`` (3,)
    um/s, ``angular_velocity`` (3,) rad/s, ``forces`` (n, 3) g um/s^2 on the fluid at its
    points, and ``soa`` the same forces (3, n) in the flow sums' precision."""

    velocity: np.ndarray
    angular_velocity: np.ndarray
    forces: np.ndarray
    soa: np.ndarray


def solve_surface(
    mob: BodyMobility,
    state: BodyState,
    u: np.ndarray | None,
    load: np.ndarray | None = None,
    motion: np.ndarray | None = None,
) -> SurfaceSolve:
    """The body's surface forces in the flow ``u`` (3, n) um/s, lab frame, that every other
    source makes at its points (None: at rest), and its motion: free under the external
    ``load`` (6,), force g um/s^2 and torque g um^2/s^2 about its centre, lab frame; or, with
    ``load`` None, moved at the prescribed ``motion`` (6,), (U um/s, W rad/s) (None: held
    fixed).  One product with M^-1 (:func:`flagsim.kernels.rigid.rigid_solution`, the
    module docstring)."""
    R, n, dtype = state.rotation, mob.n_points, mob.inverse.dtype
    ub = np.zeros(3 * n, dtype)
    if u is not None:
        to_body_frame(u, R, ub)
    y = get_blas_funcs("symv", (mob.inverse,))(1.0, mob.inverse, ub, lower=1)
    forces, soa = np.empty((n, 3)), np.empty((3, n), dtype)
    free = load is not None
    load = np.zeros(6) if load is None else np.asarray(load, float)
    motion = np.zeros(6) if motion is None else np.asarray(motion, float)
    kin = rigid_solution(mob.points, y, mob.mk, mob.mobility, R, load, motion, free, forces, soa)
    return SurfaceSolve(kin[:3], kin[3:], forces, soa)


def _lab_flow(u_ext: np.ndarray | None, n: int) -> np.ndarray | None:
    """u_ext (n, 3) as solve_surface takes it, (3, n)."""
    if u_ext is None:
        return None
    u = np.asarray(u_ext, float)
    if u.shape != (n, 3):
        raise ValueError(f"u_ext must have shape ({n}, 3), one velocity a surface point")
    return np.ascontiguousarray(u.T)


def surface_forces(
    mob: BodyMobility,
    state: BodyState,
    u_ext: np.ndarray | None,
    velocity: np.ndarray,
    angular_velocity: np.ndarray,
) -> np.ndarray:
    """The surface forces (n, 3) on the fluid (g um/s^2) that move the surface rigidly at the
    prescribed ``velocity`` (um/s) and ``angular_velocity`` (rad/s) against the flow
    ``u_ext`` (n, 3) um/s of the other sources at the surface points (None: at rest): a
    body held fixed (both zero), or one moved as prescribed.  What holds it takes up the
    difference between their sum and the external load."""
    motion = np.concatenate([np.asarray(velocity, float), np.asarray(angular_velocity, float)])
    return solve_surface(mob, state, _lab_flow(u_ext, mob.n_points), motion=motion).forces


def solve_free(
    mob: BodyMobility,
    state: BodyState,
    u_ext: np.ndarray | None,
    force: np.ndarray,
    torque: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The free body's velocity U (3,) um/s, angular velocity W (3,) rad/s and surface forces
    on the fluid (n, 3) g um/s^2, under the external ``force`` (g um/s^2) and ``torque``
    about its centre (g um^2/s^2) on it, in the flow ``u_ext`` (n, 3) um/s of the other
    sources at its surface points (None: at rest).  One solve; see the module docstring."""
    load = np.concatenate([np.asarray(force, float), np.asarray(torque, float)])
    s = solve_surface(mob, state, _lab_flow(u_ext, mob.n_points), load=load)
    return s.velocity, s.angular_velocity, s.forces


def body_source(mob: BodyMobility, state: BodyState, forces: np.ndarray) -> Source:
    """The body's surface as a regularized source, (positions, forces, torques, blob) as in
    :meth:`flagsim.dynamics.rhs.Model.sources`."""
    return surface_points(mob, state), np.asarray(forces, float), None, mob.eps


def body_flow(
    mob: BodyMobility, state: BodyState, forces: np.ndarray, targets: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Velocity u (n, 3) um/s and angular velocity w (n, 3) rad/s at ``targets`` (n, 3) um
    from the body's surface ``forces`` (what the flagella's nodes feel of the body)."""
    return induced_flow(targets, [body_source(mob, state, forces)], mob.mu)


def induced_flow(
    targets: np.ndarray, sources: list[Source], mu: float
) -> tuple[np.ndarray, np.ndarray]:
    """Velocity u (n, 3) um/s and angular velocity w = 1/2 curl u (n, 3) rad/s at ``targets``
    (n, 3) um from ``sources``: (positions, forces, torques or None, blob) each, every one
    with its own blob (:meth:`flagsim.dynamics.rhs.Model.sources`, :func:`body_source`)."""
    u, w = np.zeros((len(targets), 3)), np.zeros((len(targets), 3))
    for at, g, m, blob in sources:
        du, dw = rs_velocities(targets, at, g, m, blob, mu)
        u += du
        w += dw
    return u, w


def induced_velocity(targets: np.ndarray, sources: list[Source], mu: float) -> np.ndarray:
    """Velocity only (n, 3) um/s of :func:`induced_flow`: u_ext at the body's surface points."""
    u = np.zeros((len(targets), 3))
    for at, g, m, blob in sources:
        u += rs_velocity(targets, at, g, m, blob, mu)
    return u


def gather_load(
    center: np.ndarray, at: np.ndarray, forces: np.ndarray, torques: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Total force (3,) and torque (3,) about ``center`` of loads (n, 3) at points ``at``
    (n, 3): the motors' reactions moved onto the body with their moments."""
    load = moment_sum(np.asarray(center, float), np.asarray(at, float), forces, torques)
    return load[:3], load[3:]


def mount_frames(body: Body, state: BodyState) -> tuple[np.ndarray, np.ndarray]:
    """Where the motor nodes are held (M, 3) um and their motors' base triads (M, 3, 3),
    rows D^1, D^2, D^3 = the mount's axis, in the lab frame: the motor's angle turns its
    node's triad from this base about D^3 relative to the body
    (:func:`flagsim.kernels.rod.hold_motors`)."""
    R = state.rotation
    if not body.mounts:
        return np.zeros((0, 3)), np.zeros((0, 3, 3))
    p = np.array([m.position for m in body.mounts], float)
    base = np.array([align_z(m.axis).T for m in body.mounts])  # rows: images of x, y, z
    return state.center + p @ R.T, base @ R.T


def mount_motion(body: Body, state: BodyState, rates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity (M, 3) um/s and triad angular velocity (M, 3) rad/s of the motor nodes when
    the motors turn at ``rates`` (M,) Hz relative to the body: the body's rigid motion plus
    2 pi rate about each mount's axis."""
    at, base = mount_frames(body, state)
    rigid = np.zeros((at.shape[0], 6))
    add_rigid_motion(state.velocity, state.angular_velocity, state.center, at, 1.0, rigid)
    spin = 2.0 * math.pi * np.asarray(rates, float)[:, None] * base[:, 2]
    return rigid[:, :3], rigid[:, 3:] + spin
