"""A rigid cell body: its shape, the motors fixed on it, and its surface of regularized
Stokeslets.

Everything here is in the body frame: the body's centre at the origin, its axis along +z,
the rear pole at z = -length/2 (where a single motor sits) and the front pole at
+length/2.  Units: um.

The surface is a golden-angle spiral laid out at equal area on the body's profile (on a
sphere, the Fibonacci lattice): point i sits where the surface area below it is
(i + 1/2)/n of the whole, turned i golden angles about the axis.  Every point stands for
the same area, total area / n, and the local lattice is nearly hexagonal on all three
shapes.  A point of this surface carries a regularized Stokeslet of blob ``eps``.

The default resolution.  For the Fibonacci sphere of radius a with n points, spacing
h = sqrt(4 pi a^2 / n), the drag 6 pi mu a and the rotational drag 8 pi mu a^3 come out
with errors proportional to h / a whose sign turns with eps / h: the rotational error
crosses zero near eps = 0.33 h, the translational near 0.37 h (measured for n = 200 to
2000).  Near the first, at eps = 0.34 h (:data:`EPS_OVER_SPACING`), both stay below 1 %
from h = a / 3 on.  The default spacing is the body's narrowest radius over
:data:`POINTS_PER_RADIUS` = 3: a 1 um sphere gets 113 points 0.33 um apart with blobs of
0.11 um, and drags 0.96 % low in translation and 0.85 % high in rotation; a 2.5 x 0.9 um
prolate spheroid gets 259 points, its four drags (translation along and across the axis,
rotation about and across it) within 1.1 % of the exact ones (tests/test_body.py checks
both).  Halving the spacing roughly halves the errors and costs 4x the points, 64x the
one-off factorization.  The points set what a body adds to a step (its surface's sums
with the nodes and one product with its inverse mobility, :mod:`flagsim.dynamics.body`),
so the default is the coarsest spacing at which the drags stay near 1 %.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Protocol

import numpy as np

#: The body's blob over its point spacing: between the zero crossings of the sphere's
#: rotational (0.33) and translational (0.37) drag errors, nearer the first.
EPS_OVER_SPACING = 0.34
#: Default surface points per narrowest radius of the body (spacing = radius / this).
POINTS_PER_RADIUS = 3.0
#: The coarsest spacing allowed, as a fraction of the narrowest radius.
COARSEST_SPACING = 0.5
#: How far (um) a motor may sit off the surface.
SURFACE_TOLERANCE = 1e-3

_GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))
_PROFILE_SAMPLES = 20_001


class Shape(Protocol):
    """A convex body of revolution about +z, centred at the origin (lengths um)."""

    @property
    def length(self) -> float:
        """Pole-to-pole length (um)."""
        ...

    @property
    def min_radius(self) -> float:
        """The narrowest radius (um): half the width."""
        ...

    def profile(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance from the axis and height (um) of the profile, rear pole (t = 0) to
        front pole (t = 1)."""
        ...

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Distance (um) of points (n, 3) from the surface: negative inside."""
        ...

    def normal(self, points: np.ndarray) -> np.ndarray:
        """Outward unit normal (n, 3) of the surface point nearest each point."""
        ...


def _positive(key: str, value: float) -> None:
    if not (isinstance(value, numbers.Real) and math.isfinite(value) and value > 0):
        raise ValueError(f"{key} must be a positive length in um, got {value!r}")


def _rho(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(points, float).reshape(-1, 3)
    return np.hypot(p[:, 0], p[:, 1]), p[:, 2]


def _from_meridian(points: np.ndarray, n_rho: np.ndarray, n_z: np.ndarray) -> np.ndarray:
    """3-d unit vectors from their (rho, z) components in each point's meridian plane."""
    p = np.asarray(points, float).reshape(-1, 3)
    rho = np.hypot(p[:, 0], p[:, 1])
    safe = np.where(rho > 0, rho, 1.0)
    cx = np.where(rho > 0, p[:, 0] / safe, 1.0)
    cy = np.where(rho > 0, p[:, 1] / safe, 0.0)
    n_rho = np.where((n_rho == 0) & (n_z == 0), 1.0, n_rho)  # on the axis of a shaft: any
    v = np.stack([n_rho * cx, n_rho * cy, n_z], axis=1)
    return v / np.linalg.norm(v, axis=1, keepdims=True)


@dataclass(frozen=True)
class Sphere:
    """A sphere of ``radius`` a (um)."""

    radius: float = 1.0

    def __post_init__(self):
        _positive("body.radius", self.radius)

    @property
    def length(self) -> float:
        return 2.0 * self.radius

    @property
    def min_radius(self) -> float:
        return self.radius

    def profile(self, t):
        theta = np.pi * np.asarray(t, float)
        return self.radius * np.sin(theta), -self.radius * np.cos(theta)

    def signed_distance(self, points):
        return np.linalg.norm(np.asarray(points, float).reshape(-1, 3), axis=1) - self.radius

    def normal(self, points):
        rho, z = _rho(points)
        return _from_meridian(points, rho, z)


@dataclass(frozen=True)
class _Elongated:
    """A body of revolution of ``length`` (pole to pole) and ``width`` (um), no wider than
    long."""

    length: float = 2.5
    width: float = 0.9

    def __post_init__(self):
        _positive("body.length", self.length)
        _positive("body.width", self.width)
        if self.width > self.length:
            raise ValueError(
                f"body.width ({self.width} um) must not exceed body.length ({self.length} um)"
            )

    @property
    def min_radius(self) -> float:
        return 0.5 * self.width


@dataclass(frozen=True)
class Spherocylinder(_Elongated):
    """A cylinder of ``width`` w capped by two hemispheres, ``length`` L pole to pole (um)."""

    @property
    def _half_shaft(self) -> float:
        return 0.5 * (self.length - self.width)

    def profile(self, t):
        r, h = self.min_radius, self._half_shaft
        cap = 0.5 * math.pi * r
        s = np.asarray(t, float) * (2.0 * cap + 2.0 * h)  # arc length from the rear pole
        rear = np.minimum(s, cap) / r
        front = np.clip(s - cap - 2.0 * h, 0.0, cap) / r
        rho = np.where(s < cap, r * np.sin(rear), np.where(s > cap + 2 * h, r * np.cos(front), r))
        z = np.where(
            s < cap,
            -h - r * np.cos(rear),
            np.where(s > cap + 2 * h, h + r * np.sin(front), s - cap - h),
        )
        return rho, z

    def _axis_offset(self, points):
        rho, z = _rho(points)
        return rho, z - np.clip(z, -self._half_shaft, self._half_shaft)

    def signed_distance(self, points):
        rho, dz = self._axis_offset(points)
        return np.hypot(rho, dz) - self.min_radius

    def normal(self, points):
        rho, dz = self._axis_offset(points)
        return _from_meridian(points, rho, dz)


@dataclass(frozen=True)
class Spheroid(_Elongated):
    """A prolate spheroid of ``length`` L (its axis, um) and ``width`` w (its equator, um);
    a width over the length (oblate) is refused."""

    def profile(self, t):
        theta = np.pi * np.asarray(t, float)
        return 0.5 * self.width * np.sin(theta), -0.5 * self.length * np.cos(theta)

    def nearest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rho, |z|) of the profile point nearest each point (exact: Eberly's bisection for
        the distance to an ellipse), in the quadrant rho, z >= 0."""
        rho, z = _rho(points)
        y0, y1 = np.abs(z), rho  # along the major semi-axis e0, the minor e1
        e0, e1 = 0.5 * self.length, 0.5 * self.width
        x0, x1 = np.zeros_like(y0), np.zeros_like(y1)
        # Off both axes: the root t of (e0 y0/(t + e0^2))^2 + (e1 y1/(t + e1^2))^2 = 1.
        general = (y0 > 0) & (y1 > 0)
        g0, g1 = y0[general], y1[general]
        lo = -e1 * e1 + e1 * g1
        hi = -e1 * e1 + np.hypot(e0 * g0, e1 * g1)
        for _ in range(80):
            t = 0.5 * (lo + hi)
            f = (e0 * g0 / (t + e0 * e0)) ** 2 + (e1 * g1 / (t + e1 * e1)) ** 2 - 1.0
            lo, hi = np.where(f > 0, t, lo), np.where(f > 0, hi, t)
        t = 0.5 * (lo + hi)
        x0[general] = e0 * e0 * g0 / (t + e0 * e0)
        x1[general] = e1 * e1 * g1 / (t + e1 * e1)
        # On the equatorial plane: the equator.  On the axis: inside near the centre, a ring.
        x1 = np.where(y0 == 0, e1, x1)
        on_axis = (y1 == 0) & (y0 > 0)
        focal = e0 * e0 - e1 * e1
        ring = on_axis & (e0 * y0 < focal)
        a0 = np.where(ring, e0 * e0 * y0 / np.where(focal > 0, focal, 1.0), e0)
        x0 = np.where(on_axis, a0, x0)
        x1 = np.where(on_axis, e1 * np.sqrt(np.clip(1.0 - (a0 / e0) ** 2, 0.0, 1.0)), x1)
        return x1, x0

    def signed_distance(self, points):
        rho, z = _rho(points)
        n_rho, n_z = self.nearest(points)
        inside = (rho / (0.5 * self.width)) ** 2 + (z / (0.5 * self.length)) ** 2 < 1.0
        d = np.hypot(rho - n_rho, np.abs(z) - n_z)
        return np.where(inside, -d, d)

    def normal(self, points):
        n_rho, n_z = self.nearest(points)
        _, z = _rho(points)
        b, c = 0.5 * self.width, 0.5 * self.length
        return _from_meridian(points, n_rho / b**2, np.sign(z) * n_z / c**2)


@dataclass(frozen=True)
class Mount:
    """Where a motor sits on the body: ``position`` (um) on the surface and ``axis`` (outward;
    its length does not matter), the direction from the motor into its hook, both in the
    body frame."""

    position: tuple[float, float, float]
    axis: tuple[float, float, float]


@dataclass(frozen=True)
class Body:
    """A rigid cell body: its ``shape``, the ``mounts`` of its motors, and its surface.

    ``spacing`` (um): the surface's point spacing, sqrt(area / points); None for the
    default, the narrowest radius / :data:`POINTS_PER_RADIUS`.  ``eps`` (um): the blob of
    its Stokeslets; None for :data:`EPS_OVER_SPACING` times the spacing (see the module
    docstring for why).  ``far_sources``: how many equivalent sources stand for the surface
    where it is far from the flagella's nodes (:func:`flagsim.dynamics.body.far_field`; 0:
    none, every node sums over every surface point).
    """

    shape: Sphere | Spherocylinder | Spheroid
    mounts: tuple[Mount, ...] = ()
    spacing: float | None = None
    eps: float | None = None
    far_sources: int = 0

    def __post_init__(self):
        r = self.shape.min_radius
        n = self.far_sources
        if not (isinstance(n, numbers.Integral) and not isinstance(n, bool) and n >= 0):
            raise ValueError(f"body.far_sources must be a whole number >= 0, got {n!r}")
        if self.spacing is not None:
            _positive("body.spacing", self.spacing)
            if self.spacing > COARSEST_SPACING * r:
                raise ValueError(
                    f"body.spacing ({self.spacing} um) must be at most {COARSEST_SPACING} of "
                    f"the body's narrowest radius ({r} um), or the surface does not resolve it"
                )
        if self.eps is not None:
            _positive("body.eps", self.eps)
            if self.eps > self.point_spacing:
                raise ValueError(
                    f"body.eps ({self.eps} um) must not exceed the surface spacing "
                    f"({self.point_spacing:.4g} um): the blobs would blur the body "
                    f"(default {EPS_OVER_SPACING} x spacing)"
                )
        for i, mount in enumerate(self.mounts):
            check_mount(self.shape, mount, f"body.mounts[{i}]")

    @property
    def point_spacing(self) -> float:
        """The surface's point spacing (um)."""
        if self.spacing is not None:
            return self.spacing
        return self.shape.min_radius / POINTS_PER_RADIUS

    @property
    def blob(self) -> float:
        """The blob (um) of the surface's Stokeslets."""
        return self.eps if self.eps is not None else EPS_OVER_SPACING * self.point_spacing


def check_mount(shape: Shape, mount: Mount, key: str = "body.mount") -> None:
    """ValueError naming ``key`` unless the mount sits on the surface (within
    :data:`SURFACE_TOLERANCE`) with an axis pointing out of the body."""
    p = np.asarray(mount.position, float)
    a = np.asarray(mount.axis, float)
    if p.shape != (3,) or a.shape != (3,) or not (np.isfinite(p).all() and np.isfinite(a).all()):
        raise ValueError(f"{key}: position and axis must be three finite numbers each")
    d = float(shape.signed_distance(p[None])[0])
    if abs(d) > SURFACE_TOLERANCE:
        where = "inside" if d < 0 else "outside"
        raise ValueError(
            f"{key}.position {tuple(p.tolist())} is {abs(d):.3g} um {where} the body surface "
            f"(tolerance {SURFACE_TOLERANCE} um)"
        )
    if np.linalg.norm(a) < 1e-12:
        raise ValueError(f"{key}.axis must be a nonzero vector")
    if a @ shape.normal(p[None])[0] <= 0.0:
        raise ValueError(
            f"{key}.axis {tuple(a.tolist())} points into the body: it must point outward"
        )


def check_outside(body: Body, points: np.ndarray, key: str, tolerance: float = 0.0) -> None:
    """ValueError naming ``key`` and the first point (n, 3; body frame, um) that lies inside
    the body by more than ``tolerance`` (um)."""
    d = body.shape.signed_distance(points)
    inside = np.flatnonzero(d < -tolerance)
    if inside.size:
        i = int(inside[0])
        raise ValueError(
            f"{key}[{i}] at {tuple(np.round(np.asarray(points)[i], 4).tolist())} um lies "
            f"{-d[i]:.3g} um inside the cell body ({inside.size} points inside)"
        )


def check_blob(body: Body, eps: float) -> None:
    """ValueError unless the body is wider than the flagella's blob ``eps`` (um)."""
    r = body.shape.min_radius
    if r <= eps:
        raise ValueError(
            f"the body's narrowest radius ({r} um, body.width / 2 or body.radius) is not larger "
            f"than the flagella's blob (eps = {eps} um)"
        )


def rear_mount(shape: Shape) -> Mount:
    """A motor at the rear pole pointing backward (-z): a single polar flagellum."""
    return Mount((0.0, 0.0, -0.5 * shape.length), (0.0, 0.0, -1.0))


def side_mounts(
    shape: Shape, n: int, tilt: float = 45.0, span: float = 0.6, phase: float = 0.0
) -> tuple[Mount, ...]:
    """``n`` motors over the body's side, as on a peritrichous cell.

    They lie on a helix: azimuths phase + 360 k / n degrees, heights spread evenly over the
    middle ``span`` of the length, rear to front.  Each axis is the outward normal tilted
    by ``tilt`` degrees toward the rear pole in its meridian plane (0: straight out; below
    90, so that it still points out).
    """
    if not (isinstance(n, int) and n >= 1):
        raise ValueError(f"the number of side motors must be a positive integer, got {n!r}")
    if not 0.0 <= tilt < 90.0:
        raise ValueError(f"the motors' tilt must lie in [0, 90) degrees, got {tilt!r}")
    if not 0.0 <= span < 1.0:
        raise ValueError(f"the motors' span must lie in [0, 1), got {span!r}")
    heights = 0.5 * shape.length * span * (np.linspace(-1.0, 1.0, n) if n > 1 else np.zeros(1))
    t = np.linspace(0.0, 1.0, _PROFILE_SAMPLES)
    rho_p, z_p = shape.profile(t)
    mounts = []
    for k, z in enumerate(heights):
        rho = float(np.interp(z, z_p, rho_p))
        az = math.radians(phase) + 2.0 * math.pi * k / n
        p = np.array([rho * math.cos(az), rho * math.sin(az), z])
        normal = shape.normal(p[None])[0]
        rear = np.cross([-math.sin(az), math.cos(az), 0.0], normal)  # in the meridian, to -z
        axis = math.cos(math.radians(tilt)) * normal + math.sin(math.radians(tilt)) * rear
        p = p - float(shape.signed_distance(p[None])[0]) * normal  # onto the surface exactly
        mounts.append(Mount(tuple(p.tolist()), tuple((axis / np.linalg.norm(axis)).tolist())))
    return tuple(mounts)


@dataclass(frozen=True)
class Surface:
    """The body's surface in its frame: ``points`` (n, 3) um, ``weights`` (n,) um^2 (the
    area each stands for, summing to the body's area), ``normals`` (n, 3) outward."""

    points: np.ndarray
    weights: np.ndarray
    normals: np.ndarray

    @property
    def area(self) -> float:
        return float(self.weights.sum())


def profile_area(shape: Shape, samples: int = _PROFILE_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Profile parameter t (samples,) and the surface area (um^2) below it, rear pole up."""
    t = np.linspace(0.0, 1.0, samples)
    rho, z = shape.profile(t)
    ds = np.hypot(np.diff(rho), np.diff(z))
    return t, np.concatenate([[0.0], np.cumsum(np.pi * (rho[1:] + rho[:-1]) * ds)])


def surface(body: Body) -> Surface:
    """The equal-area golden-angle spiral of points over ``body`` at its spacing."""
    area = profile_area(body.shape)[1][-1]
    return lattice(body.shape, max(round(float(area) / body.point_spacing**2), 4))


def lattice(shape: Shape, n: int) -> Surface:
    """``n`` points in the equal-area golden-angle spiral over ``shape``."""
    t, area = profile_area(shape)
    i = np.arange(n)
    rho, z = shape.profile(np.interp((i + 0.5) / n * area[-1], area, t))
    phi = i * _GOLDEN_ANGLE
    points = np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)
    return Surface(points, np.full(n, area[-1] / n), shape.normal(points))


def inflated(shape: Shape, d: float) -> Shape:
    """``shape`` grown by ``d`` (um) on every side: a sphere's radius, an elongated body's
    length and width by 2 d."""
    if isinstance(shape, Sphere):
        return Sphere(shape.radius + d)
    return type(shape)(shape.length + 2.0 * d, shape.width + 2.0 * d)
