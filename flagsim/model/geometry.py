"""Reference shape of a flagellum, Eqs. (1)-(2), as an exact discrete equilibrium.

The centreline of Eq. (1) is the curve z -> (r(z) cos(alpha u), r(z) sin(alpha u), z) with
u = z - L_h, alpha = 2 pi H / P and r = R (1 - exp(-c u^2)) on the filament (r = 0 on the
straight hook).  The paper writes s for the curve parameter; we keep the curve and measure
true arc length along it, so L_h + L_f is the rod's length and the pitch is exactly P.

Construction (motor at the origin, motor axis +z):
1. node arc lengths s_k = k ds, with ds = L / round(L / ds) so the rod ends on a node; or,
   with a hook spacing of its own, the hook at L_h / round(L_h / ds_h) and the filament at
   L_f / round(L_f / ds), so that the junction is a node;
2. node triads: identity on the hook, the Frenet frame (D^1 normal, D^2 binormal, D^3
   tangent) of the curve on the filament, so the strain is (0, kappa, tau) where it is
   helical; the two agree at the hook-filament junction (normal = +x there).  Past an
   inflection of the ramp (a nearly straight helix) the normal and binormal are reversed,
   so the triads stay continuous (:func:`_continue_normals`).  A straight filament
   (radius 0) keeps the hook's frame, turned about the axis by its intrinsic twist;
3. positions by X_{k+1} = X_k + ds_k D^3_{k+1/2}: zero shear and stretch by construction;
4. intrinsic strain = the discrete strain of these triads.

Hence elastic force and moment vanish to round-off: the rod is at rest until the motor
turns.  Positions differ from the continuous curve by O(ds^2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import cumulative_simpson

from flagsim.kernels.rod import half_frames, strains
from flagsim.model.polymorph import Form


@dataclass(frozen=True)
class ReferenceRod:
    """Arrays of one flagellum in its reference configuration (motor frame = identity).

    X (n, 3) um, D (n, 3, 3) node triads (rows D^1, D^2, D^3), s (n,) arc length um,
    omega0 (n-1, 3) intrinsic strain 1/um, ds (n-1,) segment lengths um, n_hook segments
    lying on the hook.
    """

    X: np.ndarray
    D: np.ndarray
    s: np.ndarray
    omega0: np.ndarray
    ds: float
    n_hook: int


def _curve(z: np.ndarray, form: Form, hook_length: float, ramp: float):
    """X'(z) and X''(z) of Eq. (1) on the filament (u = z - L_h >= 0)."""
    u = z - hook_length
    al = form.wavenumber
    e = np.exp(-ramp * u**2)
    r = form.radius * (1.0 - e)
    r1 = 2.0 * form.radius * ramp * u * e
    r2 = 2.0 * form.radius * ramp * e * (1.0 - 2.0 * ramp * u**2)
    c, s = np.cos(al * u), np.sin(al * u)
    d1 = np.stack([r1 * c - r * al * s, r1 * s + r * al * c, np.ones_like(z)], axis=-1)
    d2 = np.stack(
        [
            r2 * c - 2 * r1 * al * s - r * al**2 * c,
            r2 * s + 2 * r1 * al * c - r * al**2 * s,
            np.zeros_like(z),
        ],
        axis=-1,
    )
    return d1, d2


def node_arc_lengths(
    hook_length: float, filament_length: float, ds: float, hook_ds: float | None = None
) -> np.ndarray:
    """Arc lengths (um) of a flagellum's nodes: spacing ds over the whole rod, or, with
    ``hook_ds``, hook_ds on the hook and ds on the filament (each rounded to fit)."""
    if hook_ds is None or hook_length == 0:
        length = hook_length + filament_length
        n = max(1, round(length / ds))
        return np.arange(n + 1) * (length / n)
    nh = max(1, round(hook_length / hook_ds))
    nf = max(1, round(filament_length / ds))
    hook = np.arange(nh + 1) * (hook_length / nh)
    return np.concatenate([hook, hook_length + np.arange(1, nf + 1) * (filament_length / nf)])


def reference_rod(
    form: Form,
    hook_length: float,
    filament_length: float,
    ds: float,
    ramp: float = 2.0,
    hook_ds: float | None = None,
) -> ReferenceRod:
    """Build the reference flagellum of Eqs. (1)-(2) (see the module docstring); ``hook_ds``
    (um) spaces the hook's nodes apart from the filament's."""
    s = node_arc_lengths(hook_length, filament_length, ds, hook_ds)
    nseg = s.size - 1
    ds = np.diff(s)
    D = np.tile(np.eye(3), (nseg + 1, 1, 1))

    on_filament = s > hook_length
    if on_filament.any() and form.radius == 0:
        # straight: the hook's (the motor's) frame, turning about the axis at the intrinsic
        # twist (no Frenet frame on a straight line)
        turn = form.tau0 * (s[on_filament] - hook_length)
        c, sn = np.cos(turn), np.sin(turn)
        D[on_filament, 0, :2] = np.stack([c, sn], axis=1)
        D[on_filament, 1, :2] = np.stack([-sn, c], axis=1)
    elif on_filament.any():
        # Arc length along the filament as a function of z, inverted by interpolation.
        zf = hook_length + np.linspace(0.0, filament_length, 40 * nseg + 1)
        d1, _ = _curve(zf, form, hook_length, ramp)
        arc = hook_length + cumulative_simpson(np.linalg.norm(d1, axis=1), x=zf, initial=0.0)
        z = np.interp(s[on_filament], arc, zf)
        d1, d2 = _curve(z, form, hook_length, ramp)
        T = d1 / np.linalg.norm(d1, axis=1, keepdims=True)
        B = np.cross(d1, d2)
        B /= np.linalg.norm(B, axis=1, keepdims=True)
        D[on_filament] = np.stack([np.cross(B, T), B, T], axis=1)
        _continue_normals(D, on_filament.argmax())

    seg = np.arange(nseg)
    Dh = half_frames(D, seg)
    X = np.zeros((nseg + 1, 3))
    X[1:] = np.cumsum(ds[:, None] * Dh[:, 2, :], axis=0)

    omega0 = np.empty((nseg, 3))
    sigma = np.empty((nseg, 3))
    strains(X, D, seg, ds, omega0, sigma)
    n_hook = int(np.count_nonzero(0.5 * (s[:-1] + s[1:]) < hook_length))
    return ReferenceRod(X=X, D=D, s=s, omega0=omega0, ds=ds, n_hook=n_hook)


def _continue_normals(D: np.ndarray, first: int) -> None:
    """Flip the normal and binormal (D^1, D^2) of the Frenet triads D[first:] wherever the
    normal turns by more than 90 deg from one node to the next, in place.

    Where the curvature passes through zero, at an inflection, the Frenet normal reverses.
    A helix whose ramp bends it more than its own helical turn does (a nearly straight one:
    pitch 1000 um, say) has one inside the ramp, and there its triads would turn by nearly
    180 deg within one segment, where the discrete strain changes branch.  Reversing both
    keeps the triads right-handed, D^3 the tangent and the curve's curvature and torsion;
    only the sign of the bending strain follows the side the normal is on.  The Table I
    forms have no inflection: their triads are the Frenet frames untouched."""
    if first < 1:
        return
    normals = D[first - 1 :, 0]  # from the hook's last node on (its D^1 is +x)
    reversed_ = np.cumsum(np.einsum("ki,ki->k", normals[1:], normals[:-1]) < 0) % 2 == 1
    D[first:][reversed_, :2] *= -1.0


def segment_turns(D: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Angle (deg) between the two triads of each segment (first nodes ``seg``) of triads D
    (N, 3, 3): a few degrees at the paper's spacing; near 180 the discrete strains change
    branch."""
    cos = (np.einsum("kij,kij->k", D[seg], D[seg + 1]) - 1.0) / 2.0
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
