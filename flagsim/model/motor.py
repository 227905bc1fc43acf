"""The rotary motor tethered at the base of each flagellum, Eqs. (3)-(5).

Convention (paper text, not its Eqs. 3-4 read literally): rate > 0 is counterclockwise
(CCW) seen from the filament looking at the motor, i.e. a right-handed turn about the
motor axis D^3, which points from the motor into the filament.  Eqs. (3)-(4) as printed,
D^1 = (cos 2 pi w t, -sin 2 pi w t, 0), turn the triad the other way; we use
D^1 = (cos 2 pi w t, +sin 2 pi w t, 0), D^2 = (-sin 2 pi w t, cos 2 pi w t, 0) for the
default axis +z.  With it a left-handed (normal) filament turned CCW pumps fluid away
from the motor, as E. coli's bundle does (see docs/modelling.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Motor:
    """A motor tethered at ``position`` (um) turning at ``rate`` (Hz) about ``axis``.

    ``schedule``: (time s, rate Hz) steps, in time order: from each time on the motor turns
    at that rate (a reversal is a step to the opposite sign).  Before the first step it
    turns at ``rate``.

    ``tether_reaction_on_fluid``: if True the motor node's elastic load (the reaction the
    tether takes up) is spread into the fluid like any other node's, so the flagellum
    exerts no net force or torque on the fluid; if False the tether absorbs it and the
    fluid feels the motor's net thrust and torque.

    ``body_radius`` (um): if > 0, the reaction goes into the fluid not at the motor node's
    own blob but at a cell body of this radius behind the motors, shared by every motor that
    has one (:func:`cell_body`; its flow: :meth:`flagsim.dynamics.rhs.Model.sources`); needs
    ``tether_reaction_on_fluid``.

    ``torque`` (g um^2/s^2; None: a constant-rate motor): a constant-torque motor.  Its rate
    is then a state that starts at ``rate`` and follows the load so that the torque the
    hook takes from the motor (the first segment's twist moment) is ``torque``, within
    ``response_time`` (s) (:func:`drive_acceleration`); ``schedule``'s steps are then
    torques (g um^2/s^2), and :meth:`torque_at` reads them.
    """

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    rate: float = 100.0
    tether_reaction_on_fluid: bool = True
    body_radius: float = 0.0
    schedule: tuple[tuple[float, float], ...] = ()
    torque: float | None = None
    response_time: float = 5.0e-3

    def rate_at(self, t: float) -> float:
        """Rotation rate (Hz) at time t (s) of a constant-rate motor."""
        return _step_value(self.rate, self.schedule, t)

    def torque_at(self, t: float) -> float:
        """The set torque (g um^2/s^2) at time t (s) of a constant-torque motor."""
        return _step_value(self.torque, self.schedule, t)

    def angle(self, t: float) -> float:
        """Motor angle (rad) turned since t = 0: 2 pi times the integral of the rate."""
        turns, t_prev, r = 0.0, 0.0, self.rate
        for start, rate in self.schedule:
            if start >= t:
                break
            turns += r * (max(start, 0.0) - t_prev)
            t_prev, r = max(start, 0.0), rate
        return 2.0 * math.pi * (turns + r * (t - t_prev))


def _step_value(first: float, schedule: tuple[tuple[float, float], ...], t: float) -> float:
    """``first``, then each schedule step's value from its time on."""
    value = first
    for start, v in schedule:
        if t >= start:
            value = v
    return value


def line_drag(mu: float, eps: float, length: float) -> float:
    """Axial rotational drag (g um^2/s per rad/s) of a straight line of blobs ``eps`` (um)
    and ``length`` (um) in a fluid of viscosity ``mu``: 2 pi mu eps^2 per length (NUMERICS.md).
    No flagellum of that length and blob turns more easily (a helix drags its whole
    radius through the fluid besides), so a gain over it never overshoots."""
    return 2.0 * math.pi * mu * eps**2 * length


def drive_acceleration(
    torque: np.ndarray, hook_torque: np.ndarray, drag: np.ndarray, response_time: np.ndarray
) -> np.ndarray:
    """d(rate)/dt (Hz/s) of constant-torque motors: the rate moves toward the one at which
    the hook takes the set ``torque`` (g um^2/s^2) from the motor, at (torque - hook_torque)
    / (2 pi drag response_time), ``drag`` (g um^2/s) a lower bound of the flagellum's axial
    rotational drag (:func:`line_drag`).

    Why a controller, not the torque itself on the motor node: the node's own rotational
    mobility, 5 / (16 pi mu eps^3), against the hook's twist stiffness would turn a free
    rotor explicitly only below ~1e-7 s, a stiffness the implicit stepper holds only for
    nodes whose motion is not prescribed.  The rate instead changes on ``response_time``;
    with the hook torque ~ D w (D the flagellum's true drag >= ``drag``) the rate relaxes to
    torque / D on a time ``response_time`` drag / D <= ``response_time``, and a step h is
    stable while h D / (drag response_time) < 2: h < 2 ms at the defaults.  In the steady
    state the hook's mean torque is the set torque exactly."""
    return (torque - hook_torque) / (2.0 * math.pi * drag * response_time)


def cell_body(motors: list[Motor]) -> tuple[float, np.ndarray]:
    """Radius (um) and centre (3,) of the cell body the ``motors`` share, (0, origin) for
    none: a ball behind the motors along their mean axis with the motors on its surface, as
    on a cell pole (one motor: centred a radius behind it; motors farther than a radius from
    their centroid: centred on the centroid).  ValueError if their axes cancel."""
    if not motors:
        return 0.0, np.zeros(3)
    axis = np.mean([np.asarray(m.axis) / np.linalg.norm(m.axis) for m in motors], axis=0)
    if np.linalg.norm(axis) < 1e-6:
        raise ValueError("the motors' axes cancel: no side of them is behind")
    radius = float(motors[0].body_radius)
    at = np.array([m.position for m in motors], dtype=float)
    spread = float(np.mean(np.linalg.norm(at - at.mean(axis=0), axis=1)))
    behind = math.sqrt(max(radius**2 - spread**2, 0.0))
    return radius, at.mean(axis=0) - behind * axis / np.linalg.norm(axis)


def rotation_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """Right-handed rotation by ``angle`` (rad) about unit ``axis``."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def align_z(axis: np.ndarray) -> np.ndarray:
    """The smallest rotation taking +z onto ``axis`` (lab frame matrix)."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    c = a[2]
    v = np.cross([0.0, 0.0, 1.0], a)
    s = np.linalg.norm(v)
    if s < 1e-14:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    return rotation_matrix(v / s, math.atan2(s, c))


def align_z_quaternion(axis: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of :func:`align_z`'s rotation."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    v = np.cross([0.0, 0.0, 1.0], a)
    s = float(np.linalg.norm(v))
    if s < 1e-14:
        return np.array([1.0, 0.0, 0.0, 0.0]) if a[2] > 0 else np.array([0.0, 1.0, 0.0, 0.0])
    half = 0.5 * math.atan2(s, a[2])
    return np.concatenate([[math.cos(half)], math.sin(half) * v / s])
