"""State -> velocities: elastic loads, regularized Stokes flow, slip and motor constraints.

Eqs. (14), (16)-(18): every node applies its elastic load (g, m) to the fluid as a
regularized Stokeslet and rotlet; the centreline moves with the fluid plus the slip
-(1/alpha) f = g / (alpha ds), the triads rotate with the fluid's angular velocity
w = 1/2 curl u.  Motor nodes are held at the tether and turned with the motor.
"""

from __future__ import annotations

import numpy as np

from flagsim.kernels.rod import energies, hold_motors, loads
from flagsim.kernels.stokes import rs_uw_soa
from flagsim.model.scene import Scene


class Model:
    """The right-hand side of the rod-fluid system for one scene, with its work buffers."""

    def __init__(self, scene: Scene):
        self.scene = scene
        n, nseg = scene.n_nodes, scene.seg.size
        self.g = np.zeros((n, 3))
        self.m = np.zeros((n, 3))
        self.omega = np.zeros((nseg, 3))
        self.sigma = np.zeros((nseg, 3))
        self._uw = np.empty((6, n))
        self._slip = 1.0 / (scene.fluid.drag * scene.ds_node)[:, None]
        tethered = [f for f, k in enumerate(scene.motor_node) if k >= 0]
        self._motors = [
            (scene.motor_node[f], scene.flagella[f].motor, scene.motor_base[f]) for f in tethered
        ]
        self._silent = np.array(
            [k for k, mot, _ in self._motors if not mot.tether_reaction_on_fluid], dtype=np.int64
        )
        self._held = np.array([k for k, _, _ in self._motors], dtype=np.int64)
        self._held_at = np.array([mot.position for _, mot, _ in self._motors]).reshape(-1, 3)
        self._base = np.array([base for _, _, base in self._motors]).reshape(-1, 3, 3)

    def loads(self, X: np.ndarray, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Force and torque (N, 3) each node applies to the fluid [g um/s^2, g um^2/s^2]."""
        sc = self.scene
        loads(X, D, sc.seg, sc.ds, sc.a, sc.b, sc.omega0, self.g, self.m, self.omega, self.sigma)
        if self._silent.size:
            self.g[self._silent] = 0.0
            self.m[self._silent] = 0.0
        return self.g, self.m

    def rates(self, X: np.ndarray, D: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Node velocity V (N, 3) [um/s] and triad angular velocity W (N, 3) [rad/s]."""
        g, m = self.loads(X, D)
        x = np.ascontiguousarray(X.T)
        rs_uw_soa(
            x,
            x,
            np.ascontiguousarray(g.T),
            np.ascontiguousarray(m.T),
            self.scene.eps,
            self.scene.fluid.viscosity,
            self._uw,
        )
        V = self._uw[:3].T + g * self._slip
        W = np.ascontiguousarray(self._uw[3:].T)
        if self._held.size:
            V[self._held] = 0.0
            W[self._held] = 0.0
        return V, W

    def constrain(self, X: np.ndarray, D: np.ndarray, t: float) -> None:
        """Hold motor nodes at their tether and set their triads to the motor's at time t."""
        angles = np.array([mot.angle(t) for _, mot, _ in self._motors])
        hold_motors(X, D, self._held, self._held_at, self._base, angles)

    def energy(self, X: np.ndarray, D: np.ndarray) -> np.ndarray:
        """Elastic energy per segment (S, 4): bend, twist, shear, stretch [g um^2/s^2]."""
        self.loads(X, D)
        sc = self.scene
        return energies(self.omega, self.sigma, sc.a, sc.b, sc.omega0, sc.ds)
