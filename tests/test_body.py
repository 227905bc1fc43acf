"""A rigid cell body in Stokes flow: drag against the exact answers for a sphere and a prolate
spheroid, Faxen's laws, force and torque balance, covariance, kinematics, bad input."""

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from flagsim.dynamics.body import (
    BodyState,
    advance_body,
    body_flow,
    body_mobility,
    body_source,
    far_nodes,
    far_source_points,
    far_sources,
    from_far_sources,
    gather_load,
    induced_flow,
    induced_velocity,
    mount_frames,
    mount_motion,
    solve_free,
    surface_forces,
    surface_points,
)
from flagsim.kernels.rigid import (
    advance_quaternion,
    quaternion_matrix,
    quaternion_product,
    rotation_quaternion,
)
from flagsim.model.body import (
    Body,
    Mount,
    Sphere,
    Spherocylinder,
    Spheroid,
    check_blob,
    check_outside,
    rear_mount,
    side_mounts,
    surface,
)
from flagsim.model.motor import rotation_matrix

MU = 1.0e-6  # water, g/(um s)
PN = 1.0e-3  # one piconewton in g um/s^2


@pytest.fixture(scope="module")
def sphere():
    return body_mobility(Body(Sphere(1.0)), MU)


def tilted(angle=0.7, axis=(1.0, 2.0, -0.5), center=(0.3, -1.2, 2.0)) -> BodyState:
    return BodyState(
        center=np.array(center),
        quaternion=rotation_quaternion(angle * np.asarray(axis) / np.linalg.norm(axis)),
    )


def spheroid_resistance(length, width, mu):
    """Exact drags of a prolate spheroid (Oberbeck; Perrin; Kim & Karrila, Table 3.4): force
    per velocity across and along the axis, torque per angular velocity across and about
    it, in that order."""
    c, b = 0.5 * length, 0.5 * width
    e = math.sqrt(1.0 - (b / c) ** 2)
    L = math.log((1.0 + e) / (1.0 - e))
    XA = 8.0 / 3.0 * e**3 / (-2.0 * e + (1.0 + e * e) * L)
    YA = 16.0 / 3.0 * e**3 / (2.0 * e + (3.0 * e * e - 1.0) * L)
    XC = 4.0 / 3.0 * e**3 * (1.0 - e * e) / (2.0 * e - (1.0 - e * e) * L)
    YC = 4.0 / 3.0 * e**3 * (2.0 - e * e) / (-2.0 * e + (1.0 + e * e) * L)
    t, r = 6.0 * math.pi * mu * c, 8.0 * math.pi * mu * c**3
    return np.array([t * YA, t * XA, r * YC, r * XC])


def drags(mob):
    """The same four drags of a body along z: load over the motion it causes."""
    out = []
    for k in (0, 2, 3, 5):  # force along x and z, torque about x and z
        load = PN * np.eye(6)[k]
        U, W, _ = solve_free(mob, BodyState(), None, load[:3], load[3:])
        out.append(PN / np.concatenate([U, W])[k])
    return np.array(out)


def test_sphere_sediments_at_stokes_velocity(sphere):
    F = PN * np.array([0.3, -0.2, -1.0])
    U, W, g = solve_free(sphere, tilted(), None, F, np.zeros(3))
    exact = F / (6 * math.pi * MU * 1.0)
    assert np.linalg.norm(U - exact) < 0.02 * np.linalg.norm(exact)
    assert np.linalg.norm(W) * 1.0 < 5e-3 * np.linalg.norm(exact)  # times a: um/s
    assert np.allclose(g.sum(axis=0), F, rtol=1e-10, atol=0)


def test_sphere_turns_at_stokes_rate(sphere):
    T = PN * np.array([0.5, 0.1, 1.0])  # g um^2/s^2
    U, W, _ = solve_free(sphere, tilted(), None, np.zeros(3), T)
    exact = T / (8 * math.pi * MU * 1.0**3)
    assert np.linalg.norm(W - exact) < 0.02 * np.linalg.norm(exact)
    # the lattice's translation-rotation coupling, zero on the exact sphere: below the drag
    # error (about 1 % at the default spacing)
    assert np.linalg.norm(U) < 5e-3 * np.linalg.norm(exact) * 1.0  # rad/s times a


def test_sphere_drag_error_shrinks_with_the_spacing():
    exact = np.array([6, 6, 8, 8]) * math.pi * MU
    coarse = np.abs(drags(body_mobility(Body(Sphere(1.0)), MU)) / exact - 1)
    fine = np.abs(drags(body_mobility(Body(Sphere(1.0), spacing=0.125), MU)) / exact - 1)
    assert np.all(fine < 0.65 * coarse)


@pytest.mark.parametrize("length, width", [(2.5, 0.9), (4.0, 1.0)])
def test_spheroid_drags_match_the_exact_ones(length, width):
    got = drags(body_mobility(Body(Spheroid(length, width)), MU))
    exact = spheroid_resistance(length, width, MU)
    assert np.all(np.abs(got / exact - 1) < 0.02), got / exact - 1


def test_spheroid_formulas_reduce_to_the_sphere():
    assert np.allclose(
        spheroid_resistance(2.0, 2.0 * (1 - 1e-7), MU),
        np.array([6, 6, 8, 8]) * math.pi * MU,
        rtol=1e-4,
    )


def test_spherocylinder_drags_lie_between_its_inner_and_outer_spheroids():
    """Stokes drag grows with the body (Hill & Power's comparison theorem): the spheroid of
    the same length and width fits inside a spherocylinder, and the one scaled up until it
    holds the spherocylinder encloses it."""
    shape = Spherocylinder(2.5, 0.9)
    rho, z = shape.profile(np.linspace(0, 1, 10001))
    scale = math.sqrt(np.max((rho / 0.45) ** 2 + (z / 1.25) ** 2))
    got = drags(body_mobility(Body(shape), MU))
    inner = spheroid_resistance(2.5, 0.9, MU)
    outer = spheroid_resistance(2.5 * scale, 0.9 * scale, MU)
    assert np.all(inner < got) and np.all(got < outer)


def test_spherocylinder_as_long_as_wide_is_a_sphere():
    got = drags(body_mobility(Body(Spherocylinder(2.0, 2.0)), MU))
    assert np.all(np.abs(got / (np.array([6, 6, 8, 8]) * math.pi * MU) - 1) < 0.02)


@pytest.mark.parametrize("shape", [Sphere(1.0), Spherocylinder(2.5, 0.9), Spheroid(2.5, 0.9)])
def test_surface_points_lie_on_the_body_evenly_and_weigh_its_area(shape):
    body = Body(shape)
    s = surface(body)
    b, c, L, w = 0.45, 1.25, 2.5, 0.9
    e = math.sqrt(1 - (b / c) ** 2)
    area = {
        Sphere: 4 * math.pi,
        Spherocylinder: math.pi * w * L,
        Spheroid: 2 * math.pi * b * b * (1 + c / (b * e) * math.asin(e)),
    }[type(shape)]
    assert s.area == pytest.approx(area, rel=1e-6)
    assert np.abs(shape.signed_distance(s.points)).max() < 1e-9
    assert np.allclose(np.linalg.norm(s.normals, axis=1), 1.0)
    nearest = cKDTree(s.points).query(s.points, 2)[0][:, 1] / body.point_spacing
    assert nearest.min() > 0.8 and nearest.max() < 1.1


@pytest.mark.parametrize(
    "shape", [Sphere(0.8), Spherocylinder(2.5, 0.9), Spheroid(2.5, 0.9), Spheroid(1.0, 1.0)]
)
def test_signed_distance_is_the_distance_to_the_profile(shape):
    rng = np.random.default_rng(3)
    P = rng.uniform(-2.0, 2.0, (600, 3))
    P[:40, :2] = 0.0  # on the axis
    P[40:80, 2] = 0.0  # on the equatorial plane
    rho, z = shape.profile(np.linspace(0, 1, 40001))
    brute = np.hypot(np.hypot(P[:, 0], P[:, 1])[:, None] - rho, P[:, 2][:, None] - z).min(axis=1)
    d = shape.signed_distance(P)
    assert np.allclose(np.abs(d), brute, atol=2e-4)
    foot = P - d[:, None] * shape.normal(P)
    assert np.abs(shape.signed_distance(foot)).max() < 1e-9


def stokeslet_faxen(a, center, at, g, mu):
    """Faxen's laws for a free sphere in the flow of a point force g at ``at``: velocity
    (1 + a^2/6 lap) u and angular velocity 1/2 curl u at the centre (singular Stokeslet)."""
    x = center - at
    r = np.linalg.norm(x)
    u = (g / r + (g @ x) * x / r**3 + a * a / 6 * (2 * g / r**3 - 6 * (g @ x) * x / r**5)) / (
        8 * math.pi * mu
    )
    return u, np.cross(g, x) / r**3 / (8 * math.pi * mu)


def test_free_sphere_in_a_point_force_flow_obeys_faxen(sphere):
    at, g = np.array([1.0, 3.5, 2.0]), PN * np.array([0.4, -1.0, 0.7])
    state = tilted(center=(0.2, 0.1, -0.3))
    flagellum = [(at[None], g[None], None, 0.01)]
    u_ext = induced_velocity(surface_points(sphere, state), flagellum, MU)
    U, W, _ = solve_free(sphere, state, u_ext, np.zeros(3), np.zeros(3))
    u, w = stokeslet_faxen(1.0, state.center, at, g, MU)
    assert np.linalg.norm(U - u) < 0.02 * np.linalg.norm(u)
    assert np.linalg.norm(W - w) < 0.03 * np.linalg.norm(w)


def propellers(state):
    """Two point loads beside a body (positions um, forces, torques on the fluid) and their
    reaction on the body (force and torque about its centre): an internal couple."""
    at = state.center + np.array([[0.3, -0.2, -2.6], [1.1, 0.4, 0.9]])
    g = PN * np.array([[0.1, 0.2, 1.0], [-0.3, 0.1, 0.2]])
    m = PN * np.array([[0.0, 0.1, -0.8], [0.2, 0.0, 0.1]])
    F, T = gather_load(state.center, at, -g, -m)
    return [(at, g, m, 0.1)], F, T


def test_force_free_swimmer_gives_the_fluid_no_net_force_or_torque():
    mob = body_mobility(Body(Spherocylinder(2.5, 0.9)), MU)
    state = tilted()
    sources, F, T = propellers(state)
    x = surface_points(mob, state)
    U, W, f = solve_free(mob, state, induced_velocity(x, sources, MU), F, T)
    (at, g, m, _), scale = sources[0], np.abs(f).sum()
    assert np.abs(f.sum(axis=0) + g.sum(axis=0)).max() < 1e-12 * scale
    torque = np.cross(x, f).sum(axis=0) + (m + np.cross(at, g)).sum(axis=0)
    assert np.abs(torque).max() < 1e-12 * scale * np.abs(x).max()
    # The surface moves rigidly in the total flow, evaluated afresh by the kernel.
    u, _ = induced_flow(x, [*sources, body_source(mob, state, f)], MU)
    rigid = U + np.cross(W, x - state.center)
    assert np.abs(u - rigid).max() < 1e-8 * np.abs(rigid).max()
    assert np.linalg.norm(U) > 0.1 and np.linalg.norm(W) > 0.01  # it does swim


def test_translating_and_rotating_the_scene_moves_the_answer_with_it():
    mob = body_mobility(Body(Spheroid(2.5, 0.9)), MU)
    here = tilted()
    sources, F, T = propellers(here)
    U, W, f = solve_free(mob, here, induced_velocity(surface_points(mob, here), sources, MU), F, T)
    Q = rotation_matrix(np.array([-0.3, 0.8, 0.5]), 2.1)
    shift = np.array([5.0, -3.0, 1.0])
    there = BodyState(
        center=Q @ here.center + shift,
        quaternion=quaternion_product(
            rotation_quaternion(
                2.1 * np.array([-0.3, 0.8, 0.5]) / np.linalg.norm([-0.3, 0.8, 0.5])
            ),
            here.quaternion,
        ),
    )
    (at, g, m, blob) = sources[0]
    moved = [(at @ Q.T + shift, g @ Q.T, m @ Q.T, blob)]
    x = surface_points(mob, there)
    assert np.allclose(x, surface_points(mob, here) @ Q.T + shift, atol=1e-12)
    U2, W2, f2 = solve_free(mob, there, induced_velocity(x, moved, MU), Q @ F, Q @ T)
    assert np.allclose(U2, Q @ U, rtol=0, atol=1e-9 * np.linalg.norm(U))
    assert np.allclose(W2, Q @ W, rtol=0, atol=1e-9 * np.linalg.norm(W))
    assert np.allclose(f2, f @ Q.T, rtol=0, atol=1e-9 * np.abs(f).max())


def test_far_sources_stand_for_the_surface_far_from_it_both_ways():
    """body.far_sources: at points more than three narrowest radii from the ecoli body (314
    surface points), the flow of its 100 equivalent sources is the surface's own, velocity
    and angular velocity, within 1e-3 of the largest, for random surface forces on a tilted
    body; and E^T of the velocity that forces and torques at those points make at the sources
    is the velocity they make at the surface points.  A surface with fewer than twice as
    many points as sources (the 1 um sphere's 113), or none asked for, has none."""
    mob = body_mobility(Body(Spherocylinder(2.5, 0.9), far_sources=100), MU)
    assert mob.n_points == 314 and mob.far.points.shape == (100, 3)
    state = tilted()
    rng = np.random.default_rng(3)
    X = state.center + rng.uniform(-6.0, 6.0, size=(4000, 3))
    far = far_nodes(mob, state, X)
    inside = (X - state.center) @ state.rotation
    distance = mob.body.shape.signed_distance(inside)
    assert np.array_equal(far, distance > 3 * 0.45) and 300 < far.sum() < far.size
    X = X[far][:300]
    g = PN * rng.normal(size=(mob.n_points, 3))
    u, w = induced_flow(X, [body_source(mob, state, g)], MU)
    u_far, w_far = induced_flow(X, [far_sources(mob, state, g)], MU)
    assert np.abs(u_far - u).max() < 1e-3 * np.abs(u).max()
    assert np.abs(w_far - w).max() < 1e-3 * np.abs(w).max()
    nodes = [(X, PN * rng.normal(size=X.shape), PN * rng.normal(size=X.shape), 0.105)]
    direct = induced_velocity(surface_points(mob, state), nodes, MU)
    via = from_far_sources(mob, state, induced_velocity(far_source_points(mob, state), nodes, MU))
    assert np.abs(via - direct).max() < 1e-3 * np.abs(direct).max()
    assert body_mobility(Body(Sphere(1.0), far_sources=100), MU).far is None
    assert body_mobility(Body(Spherocylinder(2.5, 0.9)), MU).far is None  # none by default


def test_flow_around_a_moving_sphere_is_stokes(sphere):
    """Outside a translating sphere the flow is (1 + a^2/6 lap) of the Stokeslet of its
    force, outside a rotating one the rotlet of its torque, both exactly."""
    state = tilted()
    F, T = PN * np.array([0.2, -0.5, 1.0]), PN * np.array([-0.4, 0.3, 0.6])
    rng = np.random.default_rng(5)
    x = rng.normal(size=(50, 3))
    x *= rng.uniform(1.5, 6.0, (50, 1)) / np.linalg.norm(x, axis=1, keepdims=True)
    for load, torque in ((F, np.zeros(3)), (np.zeros(3), T)):
        _, _, f = solve_free(sphere, state, None, load, torque)
        u, _ = body_flow(sphere, state, f, state.center + x)
        for k, xi in enumerate(x):
            exact = stokeslet_faxen(1.0, xi, np.zeros(3), load, MU)[0]
            exact += np.cross(torque, xi) / np.linalg.norm(xi) ** 3 / (8 * math.pi * MU)
            assert np.linalg.norm(u[k] - exact) < 0.02 * np.linalg.norm(exact)


def test_body_held_in_a_stream_feels_stokes_drag(sphere):
    V = np.array([10.0, -5.0, 20.0])  # um/s
    x = surface_points(sphere, tilted())
    f = surface_forces(sphere, tilted(), np.tile(V, (x.shape[0], 1)), np.zeros(3), np.zeros(3))
    drag = -f.sum(axis=0)  # the fluid's force on the body
    assert np.linalg.norm(drag - 6 * math.pi * MU * V) < 0.02 * np.linalg.norm(6 * math.pi * MU * V)
    # held fixed, the surface is at rest in the total flow
    u = induced_velocity(x, [(x, f, None, sphere.eps)], MU) + V
    assert np.abs(u).max() < 1e-8 * np.linalg.norm(V)


def test_prescribed_motion_in_a_fluid_at_rest_is_the_resistance(sphere):
    state = tilted()
    U, W = np.array([1.0, 2.0, -3.0]), np.array([0.5, -0.2, 0.1])
    f = surface_forces(sphere, state, None, U, W)
    x = surface_points(sphere, state)
    F, T = gather_load(state.center, x, f, np.zeros_like(f))
    U2, W2, _ = solve_free(sphere, state, None, F, T)
    assert np.allclose(U2, U) and np.allclose(W2, W)


def test_constant_rate_quaternion_matches_the_rotation_matrix():
    omega = np.array([3.0, -1.0, 2.0])  # rad/s
    q = rotation_quaternion(np.array([0.2, 0.0, -0.4]))
    R0 = quaternion_matrix(q)
    for _ in range(100):
        q = advance_quaternion(q, omega, 0.01)
    turned = rotation_matrix(omega, np.linalg.norm(omega) * 1.0)
    assert np.allclose(quaternion_matrix(q), turned @ R0, atol=1e-12)
    assert abs(np.linalg.norm(q) - 1) < 1e-14
    p = rotation_quaternion(np.array([0.0, 1.1, 0.3]))
    assert np.allclose(
        quaternion_matrix(quaternion_product(p, q)), quaternion_matrix(p) @ quaternion_matrix(q)
    )


def test_motor_nodes_move_with_the_body_and_turn_about_their_axes():
    body = Body(Spherocylinder(2.5, 0.9), mounts=side_mounts(Spherocylinder(2.5, 0.9), 4))
    state = tilted()
    state.velocity, state.angular_velocity = (
        np.array([2.0, 0.0, 30.0]),
        np.array([0.0, 40.0, -60.0]),
    )
    at, base = mount_frames(body, state)
    R = state.rotation
    assert np.abs(body.shape.signed_distance((at - state.center) @ R)).max() < 1e-12
    assert np.allclose(base @ np.swapaxes(base, 1, 2), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(base), 1.0)
    assert np.allclose(base[:, 2], np.array([m.axis for m in body.mounts]) @ R.T)
    # The rigid motion's velocity is the pose's rate of change.
    dt = 1e-6
    later, _ = mount_frames(body, advance_body(state, dt))
    earlier, _ = mount_frames(body, advance_body(state, -dt))
    v, w = mount_motion(body, state, np.array([100.0, -100.0, 0.0, 50.0]))
    assert np.allclose((later - earlier) / (2 * dt), v, rtol=1e-6, atol=1e-6)
    spin = np.einsum("ij,ij->i", w - state.angular_velocity, base[:, 2])
    assert np.allclose(spin, 2 * math.pi * np.array([100.0, -100.0, 0.0, 50.0]))


def test_rear_mount_points_backward_from_the_rear_pole():
    m = rear_mount(Sphere(1.0))
    assert m.position == (0.0, 0.0, -1.0) and m.axis == (0.0, 0.0, -1.0)
    Body(Sphere(1.0), mounts=(m,))


def test_side_mounts_spread_over_the_side_and_point_out_and_back():
    shape = Spherocylinder(2.5, 0.9)
    mounts = side_mounts(shape, 4, tilt=30.0)
    p = np.array([m.position for m in mounts])
    a = np.array([m.axis for m in mounts])
    assert np.allclose(np.hypot(p[:, 0], p[:, 1]), 0.45)  # on the shaft
    assert len({round(math.atan2(y, x), 6) for x, y, _ in p}) == 4
    n = shape.normal(p)
    assert np.allclose(np.einsum("ij,ij->i", a, n), math.cos(math.radians(30.0)))
    assert np.all(a[:, 2] < 0)  # leaning toward the rear


BAD = [
    ("a negative radius", lambda: Sphere(-1.0), r"body\.radius must be a positive"),
    ("a zero length", lambda: Spheroid(0.0, 0.9), r"body\.length must be a positive"),
    ("a width over the length", lambda: Spherocylinder(1.0, 2.0), r"body\.width .* must not"),
    ("an oblate spheroid", lambda: Spheroid(1.0, 2.0), r"body\.width .* must not"),
    ("a coarse surface", lambda: Body(Sphere(1.0), spacing=0.6), r"body\.spacing"),
    ("a blob over the spacing", lambda: Body(Sphere(1.0), eps=0.4), r"body\.eps"),
    (
        "a motor off the surface",
        lambda: Body(Sphere(1.0), mounts=(Mount((0, 0, -1.1), (0, 0, -1)),)),
        r"body\.mounts\[0\]\.position .* outside the body surface",
    ),
    (
        "a motor inside the body",
        lambda: Body(Sphere(1.0), mounts=(rear_mount(Sphere(1.0)), Mount((0, 0, 0.5), (0, 0, 1)))),
        r"body\.mounts\[1\]\.position .* inside",
    ),
    (
        "a motor facing into the body",
        lambda: Body(Sphere(1.0), mounts=(Mount((0, 0, -1.0), (0, 0, 1)),)),
        r"body\.mounts\[0\]\.axis .* points into the body",
    ),
    (
        "a flagellum starting inside the body",
        lambda: check_outside(Body(Sphere(1.0)), np.array([[0, 0, -1.0], [0, 0, -0.9]]), "X"),
        r"X\[1\] .* inside the cell body",
    ),
    (
        "a body smaller than the blob",
        lambda: check_blob(Body(Sphere(0.1)), 0.105),
        r"narrowest radius \(0\.1 um.*blob \(eps = 0\.105 um\)",
    ),
    ("a negative viscosity", lambda: body_mobility(Body(Sphere(1.0)), -1.0), r"viscosity"),
    (
        "a motor with no axis",
        lambda: Body(Sphere(1.0), mounts=(Mount((0, 0, -1.0), (0, 0, 0)),)),
        r"body\.mounts\[0\]\.axis must be a nonzero",
    ),
    ("no side motors", lambda: side_mounts(Sphere(1.0), 0), r"number of side motors"),
    (
        "a negative number of far sources",
        lambda: Body(Sphere(1.0), far_sources=-5),
        r"body\.far_sources must be a whole number",
    ),
]


@pytest.mark.parametrize("what, make, expected", BAD, ids=[b[0] for b in BAD])
def test_bad_body_input_names_the_key(what, make, expected):
    with pytest.raises(ValueError, match=expected):
        make()
