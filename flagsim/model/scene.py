"""The scene: every flagellum's nodes packed into one contiguous state.

One array of nodes for all flagella lets a single kernel call cover every source-target
pair; ``offsets`` slices it per flagellum.  Segments (half-nodes) are listed by their
first node, leaving out those that would join two flagella.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from flagsim.model.body import Body
from flagsim.model.flagellum import Flagellum
from flagsim.model.geometry import reference_rod
from flagsim.model.motor import Motor, align_z


@dataclass(frozen=True)
class Fluid:
    """Viscosity mu [g/(um s)] and the slip drag alpha of Eq. (17) [g/(um s)]."""

    viscosity: float = 1.0e-6
    drag: float = 1.0 / 120.0


@dataclass(frozen=True)
class Contact:
    """Repulsion between flagella: stiffness C_s [g/s^2] within distance D_m [um] (Table II)."""

    stiffness: float = 100.0
    distance: float = 0.08


@dataclass(frozen=True)
class Scene:
    """Packed reference state and per-segment parameters (see module docstring).

    Nodes: X0 (N, 3) um, D0 (N, 3, 3), s (N,) arc length um, ds_node (N,) um.
    Segments: seg (S,) first node, ds (S,), a (S, 3), b (S, 3), omega0 (S, 3).
    Flagella: offsets (F+1,), owner (N,) flagellum of each node, motor_node (F,) node index
    or -1, motor_base (F, 3, 3).  Passive tracers: tracers0 (T, 3) um.

    A cell body (None: none): ``body`` (its shape and mounts, body frame), its centre
    ``body_center`` (3,) um and orientation ``body_quaternion`` (w, x, y, z), body frame to
    lab frame, at t = 0, ``body_free`` (False: held fixed), and the external ``body_force``
    (3,) g um/s^2 and ``body_torque`` (3,) g um^2/s^2 about its centre on it.  Every motor
    sits on it: flagellum f's motor at mount f, its position and ``motor_base`` those of the
    mount at that pose.
    """

    flagella: tuple[Flagellum, ...]
    X0: np.ndarray
    D0: np.ndarray
    s: np.ndarray
    ds_node: np.ndarray
    seg: np.ndarray
    ds: np.ndarray
    a: np.ndarray
    b: np.ndarray
    omega0: np.ndarray
    offsets: np.ndarray
    owner: np.ndarray
    motor_node: np.ndarray
    motor_base: np.ndarray
    eps: float
    fluid: Fluid
    contact: Contact
    tracers0: np.ndarray
    body: Body | None = None
    body_center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    body_quaternion: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    body_free: bool = True
    body_force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    body_torque: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def n_nodes(self) -> int:
        return self.X0.shape[0]

    @property
    def n_flagella(self) -> int:
        return self.offsets.size - 1

    def view(self, array: np.ndarray, f: int) -> np.ndarray:
        """Flagellum f's slice of a per-node array."""
        return array[self.offsets[f] : self.offsets[f + 1]]


def build_scene(
    flagella: list[Flagellum] | tuple[Flagellum, ...],
    ds: float,
    eps: float,
    fluid: Fluid | None = None,
    contact: Contact | None = None,
    tracers: np.ndarray | None = None,
    hook_ds: float | None = None,
    body: Body | None = None,
    body_center: tuple[float, float, float] = (0.0, 0.0, 0.0),
    body_free: bool = True,
) -> Scene:
    """Pack ``flagella`` at point spacing ``ds`` (um) with blob size ``eps`` (um).

    ``tracers`` (T, 3): initial positions (um) of passive fluid markers.  ``hook_ds`` (um):
    the hooks' own spacing (None: ds).  ``body``: a rigid cell body centred at
    ``body_center`` (um), free or held fixed (``body_free``), every motor on it, flagellum
    f's at mount f (:class:`Scene`).
    """
    parts = []
    for fl in flagella:
        ref = reference_rod(fl.form, fl.hook_length, fl.filament_length, ds, fl.ramp, hook_ds)
        m = fl.motor
        Q = align_z(m.axis) if m is not None else np.eye(3)
        origin = np.asarray(m.position, float) if m is not None else np.zeros(3)
        nseg = ref.omega0.shape[0]
        a = np.empty((nseg, 3))
        a[:] = (fl.bend, fl.bend, fl.twist)
        a[: ref.n_hook] = (fl.hook_bend, fl.hook_bend, fl.hook_twist)
        b = np.empty((nseg, 3))
        b[:] = (fl.shear, fl.shear, fl.stretch)
        parts.append((ref, origin + ref.X @ Q.T, ref.D @ Q.T, a, b, Q.T))

    sizes = [p[0].X.shape[0] for p in parts]
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    seg = np.concatenate([o + np.arange(n - 1) for o, n in zip(offsets, sizes, strict=False)])
    motor_node = np.array(
        [o if fl.motor is not None else -1 for o, fl in zip(offsets, flagella, strict=False)],
        dtype=np.int64,
    )
    return Scene(
        flagella=tuple(flagella),
        X0=np.concatenate([p[1] for p in parts]),
        D0=np.concatenate([p[2] for p in parts]),
        s=np.concatenate([p[0].s for p in parts]),
        ds_node=np.concatenate([node_lengths(p[0].ds) for p in parts]),
        seg=seg.astype(np.int64),
        ds=np.concatenate([p[0].ds for p in parts]),
        a=np.concatenate([p[3] for p in parts]),
        b=np.concatenate([p[4] for p in parts]),
        omega0=np.concatenate([p[0].omega0 for p in parts]),
        offsets=offsets,
        owner=np.repeat(np.arange(len(sizes)), sizes).astype(np.int64),
        motor_node=motor_node,
        motor_base=np.stack([p[5] for p in parts]),
        eps=float(eps),
        fluid=fluid or Fluid(),
        contact=contact or Contact(),
        tracers0=np.zeros((0, 3)) if tracers is None else np.asarray(tracers, float).reshape(-1, 3),
        body=body,
        body_center=tuple(float(x) for x in body_center),
        body_free=bool(body_free),
    )


def moved(
    scene: Scene,
    rotation: np.ndarray,
    quaternion: np.ndarray,
    shift: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> Scene:
    """The cell of ``scene`` (its body, motors and flagella) turned by ``rotation`` (3, 3)
    about the body's centre, then shifted by ``shift`` (um).  The scene's body is at the
    identity orientation, so the body's quaternion becomes ``quaternion``, that of
    ``rotation`` (w, x, y, z)."""
    R = np.asarray(rotation, float)
    c = np.asarray(scene.body_center, float)

    def move(x: np.ndarray) -> np.ndarray:
        return np.asarray(shift, float) + c + (np.asarray(x, float) - c) @ R.T

    def motor(m: Motor | None) -> Motor | None:
        if m is None:
            return None
        axis = tuple((R @ m.axis).tolist())
        return dataclasses.replace(m, position=tuple(move(m.position).tolist()), axis=axis)

    return dataclasses.replace(
        scene,
        flagella=tuple(dataclasses.replace(fl, motor=motor(fl.motor)) for fl in scene.flagella),
        X0=move(scene.X0),
        D0=scene.D0 @ R.T,
        motor_base=scene.motor_base @ R.T,
        body_center=tuple(move(c).tolist()),
        body_quaternion=tuple(float(x) for x in quaternion),
    )


def node_lengths(ds: np.ndarray) -> np.ndarray:
    """The length (um) each node of a rod stands for, from its segment lengths: the mean of
    its two segments, the end segment's at an end (as with uniform spacing, where it is ds)."""
    return np.concatenate([ds[:1], 0.5 * (ds[:-1] + ds[1:]), ds[-1:]])


def hook_segments(scene: Scene, f: int) -> int:
    """Segments of flagellum ``f`` whose midpoint lies on its hook."""
    s = scene.s[scene.offsets[f] : scene.offsets[f + 1]]
    return int(np.count_nonzero(0.5 * (s[:-1] + s[1:]) < scene.flagella[f].hook_length))
