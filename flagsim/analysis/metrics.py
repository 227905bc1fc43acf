"""Scalar summaries of one result (a dataset written by flagsim), for sweep tables.

Thresholds (um) are parameters; the defaults are documented in docs/reference/metrics.md:
``meet`` = 0.2 um — two flagella *meet* when some points of theirs come this close (the
bundle's onset, Fig. 10); ``bundle`` = 0.5 um — a bundle is *complete* when every pair of
free ends is this close (about a helix diameter plus D_m), or, by the paper's Fig. 14
measure, when every tip is this close to the central flagellum's (:func:`tips_near`).
Times are output times: a time a quantity first crosses a threshold is the first frame
past it, so it is known to the output interval.
"""

from __future__ import annotations

import itertools

import numpy as np
import xarray as xr
from scipy.spatial import cKDTree

from flagsim.kernels.rod import strains
from flagsim.model.scene import Scene
from flagsim.simulation.stops import BUNDLE_UM, pair_distances, tips_within

MEET_UM = 0.2


def frame_strains(ds: xr.Dataset, scene: Scene, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Bend/twist strain omega (S, 3) and shear/stretch strain sigma (S, 3) of frame ``k`` of
    a result recorded with triads (``output.triads``), ``scene`` the run's."""
    X = np.ascontiguousarray(ds.X.values[k].reshape(-1, 3), dtype=np.float64)
    D = np.ascontiguousarray(ds.D.values[k].reshape(-1, 3, 3), dtype=np.float64)
    omega, sigma = np.empty((scene.seg.size, 3)), np.empty((scene.seg.size, 3))
    strains(X, D, scene.seg, scene.ds, omega, sigma)
    return omega, sigma


def tip_distances(ds: xr.Dataset) -> np.ndarray:
    """(time, pair) distances between the free ends of every pair of flagella (um)."""
    return pair_distances(ds.tip.values)


def tips_to(ds: xr.Dataset, f: int) -> tuple[int, np.ndarray]:
    """Flagellum ``f`` (negative: from the end) as an index, and every other flagellum's
    tip distance to its tip, (time, flagella - 1) in index order (um): Fig. 14's curves."""
    tip = ds.tip.values
    f %= tip.shape[1]
    return f, np.linalg.norm(np.delete(tip, f, axis=1) - tip[:, f : f + 1], axis=-1)


def all_pairs_near(ds: xr.Dataset, within: float = BUNDLE_UM) -> np.ndarray:
    """(time,) whether every pair of tips is within ``within`` um: a complete bundle by the
    all-pairs definition (Figs. 8-10, 13)."""
    return tips_within(ds.tip.values, within)


def tips_near(ds: xr.Dataset, f: int = -1, within: float = BUNDLE_UM) -> np.ndarray:
    """(time,) whether every other tip is within ``within`` um of flagellum ``f``'s: a
    complete bundle measured as the paper's Fig. 14 measures it, by the distances to the
    central flagellum's tip (Figs. 12-14; the central flagellum is the last)."""
    return np.all(tips_to(ds, f)[1] <= within, axis=1)


def closest_approach(ds: xr.Dataset) -> np.ndarray:
    """(time,) smallest distance between points of different flagella (um); inf for one."""
    X = ds.X.values
    out = np.full(X.shape[0], np.inf)
    for k, frame in enumerate(X):
        points = [_finite(p) for p in frame]
        trees = [cKDTree(p) if p.size else None for p in points]
        for a, b in itertools.combinations(range(len(points)), 2):
            if trees[b] is not None and points[a].size:
                out[k] = min(out[k], float(trees[b].query(points[a])[0].min()))
    return out


def _finite(points: np.ndarray) -> np.ndarray:
    """The rows of ``points`` (N, 3) that are finite (NaN pads a shorter flagellum)."""
    return points[np.isfinite(points).all(axis=1)]


def contact_length(X: np.ndarray, s: np.ndarray, within: float = MEET_UM) -> np.ndarray:
    """(flagellum,) arc length (um) of each flagellum within ``within`` (um) of another at one
    time, X (flagellum, point, 3) um (NaN past a shorter flagellum's end), s (point,) each
    point's arc length from its motor, a point standing for half of each of its segments.
    A bundle zips: a returning flagellum's stretch in contact grows from its hook up while
    its tip still swings ~1 um out (Fig. 12), which the tips' distances alone do not see."""
    half = np.diff(s) / 2
    weight = np.concatenate([half, [0.0]]) + np.concatenate([[0.0], half])
    out = np.zeros(X.shape[0])
    for f in range(X.shape[0]):
        others = _finite(np.delete(X, f, axis=0).reshape(-1, 3))
        mine = np.isfinite(X[f]).all(axis=1)
        if not others.size or not mine.any():
            continue
        d = np.full(X.shape[1], np.inf)
        d[mine] = cKDTree(others).query(X[f][mine], distance_upper_bound=within)[0]
        out[f] = weight[d < within].sum()
    return out


def contact_lengths(ds: xr.Dataset, frames: np.ndarray | None = None) -> np.ndarray:
    """(frame, flagellum) :func:`contact_length` of each frame of ``ds`` (um), or of the
    frames picked by ``frames`` (a boolean or index array over time)."""
    X = ds.X.values if frames is None else ds.X.values[frames]
    s = ds.s.values
    return np.array([contact_length(x, s) for x in X]).reshape(len(X), ds.sizes["flagellum"])


def rigid_motion(X: np.ndarray, V: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rigid motion v + omega x (X - c), c the centroid of X (N, 3, um), closest to the
    node velocities V (N, 3, um/s) in least squares: (v um/s, omega rad/s, the part of V
    it leaves, (N, 3))."""
    r = X - X.mean(0)
    A = np.zeros((X.shape[0], 3, 6))
    A[:, :, :3] = np.eye(3)
    A[:, 0, 4], A[:, 0, 5] = r[:, 2], -r[:, 1]  # omega x r = -[r]_x omega
    A[:, 1, 3], A[:, 1, 5] = -r[:, 2], r[:, 0]
    A[:, 2, 3], A[:, 2, 4] = r[:, 1], -r[:, 0]
    sol = np.linalg.lstsq(A.reshape(-1, 6), V.ravel(), rcond=None)[0]
    v, omega = sol[:3], sol[3:]
    return v, omega, V - v - np.cross(omega, r)


def suspect_frames(
    ds: xr.Dataset, factor: float = 4.0, floor_pN: float = 500.0, around: int = 3
) -> np.ndarray:
    """(time,) True where a frame's total contact force is over ``factor`` times the median
    of its ``around`` neighbours on each side and over ``floor_pN``: a substep that pushed
    many points into contact just before the frame, gone a frame later.  Such a frame's
    flux is that overshoot's (-230 to -4718 um^3/s in the four such frames of the Fig. 8
    and 12 runs, docs/results.md; docs/stability.md, "Step control"), so
    means over frames leave it out.  The floor keeps out first touches (a few pN among
    zeros).  All False without contact."""
    if "contact_force" not in ds:
        return np.zeros(ds.sizes["time"], dtype=bool)
    force = ds.contact_force.values.sum(axis=1)  # g um s^-2 = 1e3 pN
    out = np.zeros(force.size, dtype=bool)
    for i in range(force.size):
        near = np.r_[force[max(i - around, 0) : i], force[i + 1 : i + 1 + around]]
        out[i] = near.size > 0 and force[i] > max(factor * np.median(near), 1e-3 * floor_pN)
    return out


def axis_tilt_deg(ds: xr.Dataset) -> np.ndarray:
    """(time, flagellum) angle (deg) between each flagellum's axis now and at t = 0.

    The axis is the direction from the motor node to the flagellum's mean point, so it
    shows a flagellum leaning over on its hook (whirling, buckling) but not its rotation.
    """
    X = ds.X.values
    axis = np.nanmean(X, axis=2) - X[:, :, 0]
    with np.errstate(invalid="ignore"):  # a flagellum with no extent has no axis: NaN
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    cos = np.clip(np.einsum("tfk,fk->tf", axis, axis[0]), -1.0, 1.0)
    return np.degrees(np.arccos(cos))


def hook_angle_deg(ds: xr.Dataset) -> np.ndarray:
    """(time, flagellum) angle (deg) between the first filament segment and the motor axis.

    The motor axis is the hook's direction at t = 0; the hook's end is found from the
    ``n_hook_segments`` attribute.  A hook bent far over (buckled, Fig. 10) shows here even
    when the flagellum as a whole does not lean.
    """
    X = ds.X.values
    n_hook = np.atleast_1d(ds.attrs["n_hook_segments"]).astype(int)
    out = np.empty(X.shape[:2])
    for f, k in enumerate(n_hook):
        axis = X[0, f, 1] - X[0, f, 0]
        seg = X[:, f, k + 1] - X[:, f, k]
        cos = seg @ axis / (np.linalg.norm(seg, axis=-1) * np.linalg.norm(axis))
        out[:, f] = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return out


def _max(a: np.ndarray) -> float:
    return float(np.nanmax(a)) if np.isfinite(a).any() else float("nan")


def first_time(t: np.ndarray, flag: np.ndarray) -> float:
    """First time ``flag`` holds, NaN if never."""
    hits = np.flatnonzero(flag)
    return float(t[hits[0]]) if hits.size else float("nan")


def first_after(t: np.ndarray, flag: np.ndarray, start: float) -> float:
    """First output time at or after ``start`` (s) where ``flag`` holds, NaN if none."""
    return first_time(t, flag & (t >= start - 1e-9))


def held_from(t: np.ndarray, flag: np.ndarray) -> float:
    """The time from which ``flag`` holds at every output time to the last (s), NaN if it
    does not hold at the last: where a first crossing is not yet a state that lasts."""
    if not flag.size or not flag[-1]:
        return float("nan")
    off = np.flatnonzero(~flag)
    return float(t[off[-1] + 1] if off.size else t[0])


def window(t: np.ndarray, start: float, end: float) -> np.ndarray:
    """(time,) the output times from ``start`` to ``end`` (s), both included."""
    return (t >= start - 1e-9) & (t <= end + 1e-9)


def at_time(t: np.ndarray, values: np.ndarray, time: float) -> np.ndarray:
    """``values`` (time, ...) at the output time ``time`` (s): an instant, not a mean."""
    k = int(np.abs(t - time).argmin())
    if abs(t[k] - time) > 1e-9 + 1e-6 * abs(time):
        raise ValueError(f"no output at t = {time} s (nearest {t[k]} s)")
    return values[k]


def excursions(
    t: np.ndarray, d: np.ndarray, within: float = BUNDLE_UM, away: float = 2 * BUNDLE_UM
) -> list[tuple[float, float, float]]:
    """When a distance ``d`` (um) over times ``t`` (s) that had come within ``within`` went
    past ``away`` and when it came back within ``within``: (left s, farthest um, back s;
    NaN: not back by the last time) per excursion.  The gap between the two thresholds
    keeps a tip that hovers near one from counting as leaving (Fig. 14's departure and
    return of a reversing flagellum: a tip to the central one's)."""
    out, joined, left, far = [], False, None, 0.0
    for tk, dk in zip(t, d, strict=True):
        if left is None and joined and dk >= away:
            left, far = float(tk), float(dk)
        elif left is not None:
            far = max(far, float(dk))
            if dk <= within:
                out.append((left, far, float(tk)))
                left = None
        joined = joined or dk <= within
    if left is not None:
        out.append((left, far, float("nan")))
    return out


def approach_rate(t: np.ndarray, d: np.ndarray, start: float, end: float) -> np.ndarray:
    """How fast distances ``d`` (time, ...) in um close over times ``t`` (s) from ``start`` to
    ``end``: minus the slope of a least-squares line through them (um/s; positive:
    approaching).  A line, not the ends' difference, because a tip swinging with its
    flagellum's turn (Fig. 14's curves through curly 1: +-0.5 um) makes any two times'
    difference a matter of phase."""
    inside = (t >= start - 1e-9) & (t <= end + 1e-9)
    if inside.sum() < 2:
        raise ValueError(f"fewer than two output times within {start} to {end} s")
    tt = t[inside] - t[inside].mean()
    dd = d[inside] - d[inside].mean(axis=0)
    return -np.tensordot(tt, dd, axes=(0, 0)) / (tt @ tt)


def frame_flux(ds: xr.Dataset) -> np.ndarray:
    """Each frame's flux (um^3/s) for means over frames: its interval's mean (flux_mean)
    where the run recorded one, else the frame's instant (runs from before flux_mean, and
    their frames before a resume).  Instants half a motor turn apart see two phases of a
    bundle's turn only: docs/accuracy.md, "A bundle's flux and the step"."""
    flux = ds.flux.values
    if "flux_mean" not in ds:
        return flux
    mean = ds.flux_mean.values
    return np.where(np.isfinite(mean), mean, flux)


def body_axis(ds: xr.Dataset) -> np.ndarray:
    """(time, 3) the cell body's axis in the lab frame: its body frame's +z, from its rear
    pole to its front, by ``body_quaternion``."""
    w, x, y, z = np.moveaxis(ds.body_quaternion.values, -1, 0)
    return np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=-1)


def swimming(ds: xr.Dataset, when: np.ndarray) -> dict:
    """A swimming cell's measures over the frames ``when`` (bool, time): its mean speed, the
    net displacement of its centre over their span (um/s: the wobble of a turn averaged
    out); the body's mean roll rate about its axis (Hz; < 0 against the axis); the bundle's
    rate in the lab frame about the rear-pointing axis, the motors' mean rate relative to
    the body less the body's roll (Hz: what a camera sees the flagella turn at; for motors
    pointing off the rear, as on a peritrichous cell's side, an estimate)."""
    t, center = ds.time.values[when], ds.body_center.values[when]
    span = t[-1] - t[0] if t.size > 1 else np.nan
    speed = float(np.linalg.norm(center[-1] - center[0]) / span) if t.size > 1 else np.nan
    axis, spin = body_axis(ds)[when], ds.body_angular_velocity.values[when]
    roll = float(np.mean(np.sum(spin * axis, axis=-1)) / (2 * np.pi))
    motor_rate = float(np.nanmean(ds.motor_rate.values[when]))
    # the motors point out of the body's rear (along -axis): about them it rolls at -roll
    return {
        "mean_swim_speed_um_s": speed,
        "body_roll_rate_hz": roll,
        "bundle_rate_hz": motor_rate - roll,
    }


def summary(ds: xr.Dataset, meet: float = MEET_UM, bundle: float = BUNDLE_UM) -> dict:
    """Metrics of one run: steady flux and energies, axis tilt, bundle onset and completion,
    tips.  A result without frames (a job killed before its first) says so, and nothing
    else."""
    t = ds.time.values
    if not t.size:
        return {"t_end_s": float("nan"), "complete": 0, "stop_reason": "no frames written"}
    late = t >= 0.5 * t[-1]  # "steady": the second half of the run
    tail = t >= 0.8 * t[-1]
    tips = tip_distances(ds)
    row = {
        "t_end_s": float(t[-1]),
        "complete": int(ds.attrs.get("complete", 1)),
        # why an incomplete run stopped: "hook folded" (Fig. 10's buckling) or "blew up"
        "stop_reason": str(ds.attrs.get("stop_reason", "")),
        "mean_flux_um3_s": float(frame_flux(ds)[late].mean()),
        "mean_bend_energy": float(ds.energy.sel(kind="bend").values[late].mean()),
        "mean_twist_energy": float(ds.energy.sel(kind="twist").values[late].mean()),
        "max_tilt_deg": _max(axis_tilt_deg(ds)),
    }
    if "motor_torque" in ds and np.isfinite(ds.motor_torque.values[late]).any():
        # mean over the second half and the motors (NaN: a flagellum without one)
        torque = np.nanmean(ds.motor_torque.values[late])
        row["mean_motor_torque_pN_nm"] = 1e6 * float(torque)  # 1 g um2/s2 = 1e6 pN nm
    if "n_hook_segments" in ds.attrs:
        row["max_hook_angle_deg"] = _max(hook_angle_deg(ds))
    if "body_center" in ds:
        row.update(swimming(ds, late))
    if tips.shape[1]:
        onset = first_time(t, closest_approach(ds) <= meet)
        done = first_time(t, all_pairs_near(ds, bundle))
        row.update(
            bundle_onset_s=onset,
            bundle_complete_s=done,
            bundle_duration_s=done - onset,
            final_tip_distance_um=float(tips[-1].mean()),
            steady_tip_distance_um=float(tips[tail].mean()),
        )
    return row
