"""A free-swimming cell against helix theory: a swimmer result's second-half means beside a
sphere + rigid helix on one axis, force- and torque-free, with the run's motor rate,
viscosity, body radius, filament length and normal form (:mod:`flagsim.analysis.helix_theory`):

- SBT: Lighthill's non-local slender-body theory;
- SBT + body flow: the same with the flow of body and helix at each other (Faxen's laws
  and the sphere's Stokeslet and rotlet; the hook's length between them);
- RFT (Lighthill): resistive-force theory with Lighthill's drag coefficients;
- RFT (Gray-Hancock): with Gray & Hancock's.

A flagellum tethered in space with the reaction taken by the tether
(``motor.tether_reaction_on_fluid=false``) gives its motor torque against the helix's
rotational resistance D times the motor rate (:func:`tethered`): the part of the cell's
torque that does not depend on the body, and the filament radius at which the two agree.

The filament radius is the blob's equivalent, r = eps / sqrt(e), and the filament's spin
about its centreline has the regularized rotlet's drag 2 pi mu eps^2 per length.
Units: um, s, Hz, pN nm.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr
from omegaconf import OmegaConf

from flagsim.analysis import helix_theory as ht
from flagsim.analysis.metrics import all_pairs_near, body_axis, swimming, window
from flagsim.model.polymorph import TABLE_I

PN_NM = 1e-6  # g um^2/s^2 in pN nm


def measured(ds: xr.Dataset) -> dict:
    """Second-half means: forward speed (um/s along the body axis), body roll and filament
    rate in the lab (Hz, about the body axis), motor torque (pN nm)."""
    t = ds.time.values
    late = t >= 0.5 * t[-1]
    axis = body_axis(ds)[late]
    speed = np.sum(ds.body_velocity.values[late] * axis, axis=-1).mean()
    roll = np.sum(ds.body_angular_velocity.values[late] * axis, axis=-1).mean() / (2 * math.pi)
    motor = float(np.nanmean(ds.motor_rate.values[late]))
    # the motor points out of the rear (along -axis): about the body axis the filament
    # turns at -(motor rate) relative to the body
    return {
        "speed": float(speed),
        "roll": float(roll),
        "filament": float(roll - motor),
        "torque": float(np.nanmean(ds.motor_torque.values[late])) / PN_NM,
        "motor": motor,
    }


def _fluid(cfg: dict) -> tuple[float, float, float]:
    """Viscosity (g/(um s)), blob eps and its equivalent filament radius (um) of a run."""
    disc = cfg["discretization"]
    eps = disc["eps"] or disc["eps_over_ds"] * disc["ds"]
    return cfg["fluid"]["viscosity"], eps, ht.equivalent_radius(eps)


def theory(cfg: dict, motor: float) -> dict[str, dict]:
    """The three estimates, same keys and signs as :func:`measured`."""
    fil = cfg["flagellum"]["filament"]
    form = TABLE_I[fil["form"]]
    mu, eps, r = _fluid(cfg)
    a = cfg["body"]["radius"]
    spin = ht.spin_drag(eps, mu)
    geo = (form.radius, form.pitch, fil["length"])
    chi = int(form.handedness)
    mats = {
        "SBT (Lighthill)": ht.slender_body_matrix(r, *geo, mu, chi, spin),
        "RFT (Lighthill)": ht.propulsion_matrix(
            *ht.lighthill(r, form.pitch, form.radius, mu), *geo, chi, spin
        ),
        "RFT (Gray-Hancock)": ht.propulsion_matrix(
            *ht.gray_hancock(r, form.pitch, mu), *geo, chi, spin
        ),
    }
    cells = {name: ht.swimmer(m, a, mu, 2 * math.pi * motor) for name, m in mats.items()}
    gap = cfg["flagellum"]["hook"]["length"]
    cells["SBT + body flow"] = ht.coupled_swimmer(
        r, *geo, mu, a, gap, 2 * math.pi * motor, chi, spin
    )
    order = ["SBT (Lighthill)", "SBT + body flow", "RFT (Lighthill)", "RFT (Gray-Hancock)"]
    out = {}
    for name in order:
        s = cells[name]
        # the theory's axis points from the motor into the filament, against the body's
        out[name] = {
            "speed": -s.speed,
            "roll": -s.body_rate / (2 * math.pi),
            "filament": -s.filament_rate / (2 * math.pi),
            "torque": s.motor_torque / PN_NM,
        }
    out["radius"] = {"r": r, "eps": eps}
    return out


def table(ds: xr.Dataset) -> str:
    """The Markdown comparison of a swimmer result with the three estimates."""
    cfg = OmegaConf.to_container(OmegaConf.create(str(ds.attrs["config"])), resolve=True)
    got = measured(ds)
    est = theory(cfg, got["motor"])
    rad = est.pop("radius")
    rows = [
        ("forward speed (um/s)", "speed"),
        ("speed per motor turn (um)", "per_turn"),
        ("body roll (Hz, about the body axis)", "roll"),
        ("filament in the lab (Hz)", "filament"),
        ("motor torque (pN nm)", "torque"),
    ]
    for d in (got, *est.values()):
        d["per_turn"] = d["speed"] / got["motor"]
    names = list(est)
    lines = [
        f"Filament radius r = eps/sqrt(e) = {rad['r']:.4f} um (eps = {rad['eps']} um).",
        "",
        "| | flagsim | "
        + " | ".join(names)
        + " | "
        + " | ".join(f"flagsim / {n}" for n in ("SBT", "SBT + body", "RFT (L)", "RFT (GH)"))
        + " |",
        "|---|---|" + "---|" * (2 * len(names)),
    ]
    for label, key in rows:
        vals = [est[n][key] for n in names]
        ratio = [got[key] / v for v in vals]
        lines.append(
            f"| {label} | {got[key]:.4g} | "
            + " | ".join(f"{v:.4g}" for v in vals)
            + " | "
            + " | ".join(f"{x:.2f}" for x in ratio)
            + " |"
        )
    return "\n".join(lines)


def tethered(ds: xr.Dataset, body_radius: float) -> str:
    """A tethered flagellum's second-half motor torque against SBT's D times its rate, the
    SBT radius at which they agree and the forward speed (um/s) of SBT's cell with a sphere
    of ``body_radius`` (um) at that radius."""
    cfg = OmegaConf.to_container(OmegaConf.create(str(ds.attrs["config"])), resolve=True)
    t = ds.time.values
    late = t >= 0.5 * t[-1]
    torque = float(np.nanmean(ds.motor_torque.values[late])) / PN_NM
    motor = float(np.nanmean(ds.motor_rate.values[late]))
    mu, eps, r = _fluid(cfg)
    form = TABLE_I[cfg["flagellum"]["filament"]["form"]]
    geo = (form.radius, form.pitch, cfg["flagellum"]["filament"]["length"])

    def sbt_torque(radius: float) -> float:
        m = ht.slender_body_matrix(radius, *geo, mu, int(form.handedness), ht.spin_drag(eps, mu))
        return m[1, 1] * 2 * math.pi * motor / PN_NM

    sbt = sbt_torque(r)
    # the SBT filament radius that turns against the measured torque (D grows with r)
    lo, hi = 0.1 * r, 2.0 * r
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if sbt_torque(mid) < torque else (lo, mid)
    fit = 0.5 * (lo + hi)
    m = ht.slender_body_matrix(fit, *geo, mu, int(form.handedness), ht.spin_drag(eps, mu))
    speed = -ht.swimmer(m, body_radius, mu, 2 * math.pi * motor).speed
    ds_ = cfg["discretization"]["ds"]
    return (
        f"Tethered flagellum (ds = {ds_} um, {motor:.4g} Hz): motor torque {torque:.4g} pN nm, "
        f"SBT {sbt:.4g} pN nm, ratio {torque / sbt:.2f}; the SBT radius turning against it: "
        f"{fit:.3f} um, at which SBT's cell swims at {speed:.4g} um/s."
    )


def run_window(ds: xr.Dataset, start: float, end: float) -> dict:
    """A swimming cell's run over the output times from ``start`` to ``end`` (s): the
    measures of :func:`flagsim.analysis.metrics.swimming` there (net speed, body roll,
    bundle rate), the speed per motor turn (um), the unit direction of the net
    displacement of the body's centre and the body's mean axis (unit)."""
    when = window(ds.time.values, start, end)
    out = swimming(ds, when)
    center = ds.body_center.values[when]
    step = center[-1] - center[0]
    out["direction"] = step / np.linalg.norm(step)
    axis = body_axis(ds)[when].mean(axis=0)
    out["axis"] = axis / np.linalg.norm(axis)
    out["speed_per_turn_um"] = out["mean_swim_speed_um_s"] / float(
        np.nanmean(ds.motor_rate.values[when])
    )
    out["complete_bundle_fraction"] = float(np.mean(all_pairs_near(ds)[when]))
    return out


def tumble_angle(before: dict, after: dict, key: str = "direction") -> float:
    """The change (degrees) between two :func:`run_window`s of the swimming ``direction``,
    or of the body's mean ``axis``."""
    c = float(np.clip(before[key] @ after[key], -1.0, 1.0))
    return math.degrees(math.acos(c))
