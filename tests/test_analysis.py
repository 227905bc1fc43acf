"""Post-processing: metrics against hand-made series, figures and movies from real runs."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from omegaconf import OmegaConf

import flagsim
from flagsim.analysis import metrics
from flagsim.analysis.metrics import axis_tilt_deg, summary, suspect_frames
from flagsim.analysis.movie import body_frames, body_mesh, write_movie
from flagsim.config.build import to_config
from flagsim.dynamics.body import quaternion_matrix
from flagsim.model.body import Sphere, Spherocylinder, Spheroid

FIGURES = Path(__file__).resolve().parents[1] / "experiments" / "figures.py"

RUNS = Path(__file__).resolve().parents[1] / "experiments" / "runs"


def two_tips(times, gap):
    """A fake two-flagellum result whose tips (and only points) are ``gap(t)`` apart."""
    t = np.asarray(times)
    tip = np.zeros((t.size, 2, 3))
    tip[:, 1, 0] = gap(t)
    X = tip[:, :, None, :]
    return xr.Dataset(
        {
            "tip": (("time", "flagellum", "xyz"), tip),
            "X": (("time", "flagellum", "point", "xyz"), X),
            "flux": (("time",), np.where(t >= 0.5, 2.0, -7.0)),
            "energy": (("time", "kind"), np.ones((t.size, 4))),
        },
        coords={"time": t, "kind": ["bend", "twist", "shear", "stretch"]},
    )


def test_bundle_onset_and_completion_from_the_tip_distances():
    ds = two_tips(np.linspace(0, 1, 101), lambda t: 1.0 - t)  # closing at 1 um/s
    row = summary(ds, meet=0.7, bundle=0.4)
    assert row["bundle_onset_s"] == pytest.approx(0.3)
    assert row["bundle_complete_s"] == pytest.approx(0.6)
    assert row["bundle_duration_s"] == pytest.approx(0.3)
    assert row["mean_flux_um3_s"] == pytest.approx(2.0)  # the second half only
    assert row["steady_tip_distance_um"] == pytest.approx(0.1, abs=1e-9)
    never = summary(two_tips(np.linspace(0, 1, 11), lambda t: 2 + 0 * t))
    assert np.isnan(never["bundle_onset_s"]) and np.isnan(never["bundle_complete_s"])


def test_a_frame_whose_contact_force_jumps_is_suspect_and_a_first_touch_is_not():
    """Contact force (g um s^-2 = 1e3 pN) on two flagella: none, a first touch of 2 pN,
    a bundle's 300 pN with one frame of 3000 pN (an overshoot), a bundle growing steadily
    to 600 pN: only the overshoot is flagged."""
    total = np.r_[np.zeros(5), 0.002, np.zeros(3), np.full(8, 0.3), 3.0, np.full(8, 0.3)]
    total = np.r_[total, np.linspace(0.3, 0.6, 10)]
    ds = xr.Dataset({"contact_force": (("time", "flagellum"), np.c_[total, total] / 2)})
    assert np.flatnonzero(suspect_frames(ds)).tolist() == [17]
    assert not suspect_frames(ds.drop_vars("contact_force").assign_coords(time=total)).any()


def test_axis_tilt_measures_a_flagellum_leaning_over():
    t = np.linspace(0, 1, 5)
    s = np.linspace(0, 2, 21)
    lean = np.radians(30 * t)  # leans steadily to 30 degrees in the xz plane
    X = np.zeros((t.size, 1, s.size, 3))
    X[:, 0, :, 0] = np.sin(lean)[:, None] * s
    X[:, 0, :, 2] = np.cos(lean)[:, None] * s
    ds = xr.Dataset({"X": (("time", "flagellum", "point", "xyz"), X)}, coords={"time": t})
    np.testing.assert_allclose(axis_tilt_deg(ds)[:, 0], 30 * t, atol=1e-9)


@pytest.fixture(scope="module")
def cycle_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cycle") / "result.h5"
    flagsim.simulate(
        {
            "t_end": 0.004,
            "discretization": {"ds": 0.1},
            "solver": {"integrator": "euler", "dt": 1e-6},
            "flagellum": {"filament": {"length": 2.94}},
            "tracers": {"count": 5},
            "polymorph": {"start": 0.001, "interval": 0.001},
            "output": {"every": 2e-4},
        },
        output=out,
    )
    return out


@pytest.mark.parametrize("figure", ["fig5", "fig6", "fig8", "fig9", "fig9b"])
def test_time_series_figures_are_drawn(cycle_run, tmp_path, figure):
    png = tmp_path / f"{figure}.png"
    subprocess.run(
        [sys.executable, str(FIGURES), figure, str(cycle_run), "-o", str(png)],
        check=True,
        capture_output=True,
    )
    assert png.stat().st_size > 10_000


def test_movie_of_a_run(cycle_run, tmp_path):
    mp4 = write_movie(cycle_run, tmp_path / "run.mp4", fps=10)
    head = mp4.read_bytes()[:12]
    assert head[4:8] == b"ftyp" and mp4.stat().st_size > 5_000


@pytest.mark.parametrize(
    "shape", [Sphere(1.0), Spherocylinder(2.5, 0.9), Spheroid(2.5, 0.9)], ids=type
)
def test_the_movies_body_mesh_lies_on_the_body(shape):
    segments = body_mesh(shape)
    assert np.abs(shape.signed_distance(segments.reshape(-1, 3))).max() < 1e-3
    assert np.ptp(segments[..., 2]) == pytest.approx(2 * np.abs(shape.profile(0.0)[1]))


def test_movie_of_a_swimming_cell_draws_its_body_where_it_is(tmp_path):
    """The archived swimmer: each frame's mesh is the body at that frame's pose."""
    with xr.open_dataset(RUNS / "swimmer_quick" / "result.h5", engine="h5netcdf") as ds:
        mesh, centres, rotations = body_frames(ds)
        c, q = ds.body_center.values[-1], ds.body_quaternion.values[-1]
        shape = to_config(OmegaConf.create(str(ds.attrs["config"]))).body.shape_model()
    lab = centres[-1] + mesh @ rotations[-1].T  # what the last frame draws
    assert np.linalg.norm(c) > 0.1  # um: the body has swum
    back = (lab.reshape(-1, 3) - c) @ quaternion_matrix(q)
    assert np.abs(shape.signed_distance(back)).max() < 1e-3
    short = tmp_path / "short.h5"
    with xr.open_dataset(RUNS / "swimmer_quick" / "result.h5", engine="h5netcdf") as ds:
        ds.isel(time=slice(0, 4)).load().to_netcdf(short, engine="h5netcdf")
    mp4 = write_movie(short, tmp_path / "swim.mp4", fps=4)
    assert mp4.read_bytes()[4:8] == b"ftyp"


def test_hook_angle_measures_the_bend_at_the_hook():
    """A two-segment hook along z, then a filament turned by 40 degrees about y at the hook's
    end: the hook angle is 40 degrees whatever the filament does further on."""
    t = np.array([0.0, 1.0])
    X = np.zeros((2, 1, 6, 3))
    X[:, 0, :3, 2] = [0.0, 0.1, 0.2]
    for k, theta in enumerate((0.0, np.radians(40))):
        d = np.array([np.sin(theta), 0.0, np.cos(theta)])
        X[k, 0, 3:] = X[k, 0, 2] + np.outer([0.1, 0.2, 0.3], d)
    X[1, 0, 5] += [0.0, 0.05, 0.0]  # the filament's far end wiggles: not the hook
    ds = xr.Dataset(
        {"X": (("time", "flagellum", "point", "xyz"), X)},
        coords={"time": t},
        attrs={"n_hook_segments": [2]},
    )
    from flagsim.analysis.metrics import hook_angle_deg

    np.testing.assert_allclose(hook_angle_deg(ds)[:, 0], [0.0, 40.0], atol=1e-9)


def test_the_bundling_table_gives_fig14s_tip_distances_to_the_central_flagellum(tmp_path):
    """`experiments/bundling.py --to -1` on Fig. 12's layout (three flagella around a
    central one, leaning away from it), at t = 0: every outer tip is the layout's
    ``tip_distance`` (2.45 um, the paper's start) from the central tip."""
    cfg = {"scene": {"layout": "central"}, "t_end": 0.0, "discretization": {"ds": 0.1}}
    ds = flagsim.simulate({**cfg, "solver": {"integrator": "euler", "dt": 1e-6}})
    out = tmp_path / "central.h5"
    ds.to_netcdf(out, engine="h5netcdf")
    header, _, first = _bundling(out, "--to", "-1", "--zipped").splitlines()[:3]
    assert header.endswith("tips to flagellum -1 (um) | arc within 0.2 um of another (um) |")
    to_centre, zipped = (np.array(c.split(), float) for c in first.strip(" |").split("|")[-2:])
    assert to_centre.shape == (3,)
    np.testing.assert_allclose(to_centre, 2.45, atol=0.006)  # printed to 0.01 um
    assert zipped.tolist() == [0.0] * 4  # the layout starts with no two flagella touching


def test_the_bundling_footer_reads_first_meeting_and_completion_off_the_tips():
    """Three frames of Fig. 12's layout made up: apart, then two flagella 0.1 um apart (met),
    then every tip within 0.1 um (complete): the footer gives those times, and the flux (the
    frames' interval means) and each motor's torque from completion on."""

    import xarray as xr

    import flagsim

    cfg = {"scene": {"layout": "central"}, "t_end": 0.0, "discretization": {"ds": 0.1}}
    one = flagsim.simulate({**cfg, "solver": {"integrator": "euler", "dt": 1e-6}})
    ds = xr.concat([one, one, one], dim="time").assign_coords(time=[0.0, 0.1, 0.2])
    X, tip = ds.X.values.copy(), ds.tip.values.copy()
    X[1, 1] = X[1, 0] + [0.1, 0.0, 0.0]
    X[2, 1:] = X[2, :1] + [0.1, 0.0, 0.0]
    tip[1, 1] = tip[1, 0] + [0.1, 0.0, 0.0]
    tip[2, 1:] = tip[2, :1] + [0.1, 0.0, 0.0]
    torque = np.array([[9.0] * 4, [9.0] * 4, [1e-3, 2e-3, 3e-3, 4e-3]])  # g um^2/s^2
    ds = ds.assign(
        X=(ds.X.dims, X),
        tip=(ds.tip.dims, tip),
        flux=("time", [0.0, 50.0, 70.0]),  # instants: the footer takes the interval means
        flux_mean=("time", [0.0, 5.0, 7.0]),
        motor_torque=(ds.motor_torque.dims, torque),
    )
    bundling = _experiment("bundling")
    text = bundling.footer(ds)
    assert "0.2 um): 0.100 s" in text and "0.5 um): 0.200 s" in text
    assert "before the first meeting (t = 0 left out) -" in text
    assert "from completion on 7.00 um^3/s (1 frames)" in text
    assert "per flagellum: 1000, 2000, 3000, 4000 pN nm (together 10000)" in text


def test_the_bundling_table_of_one_flagellum_has_no_pairs_and_no_traceback(tmp_path):
    """`experiments/bundling.py` on a one-flagellum result (Fig. 9's n = 1 job): dashes
    where pairs would be, its mean flux in the footer."""
    cfg = {"t_end": 2e-5, "output": {"every": 1e-5}, "discretization": {"ds": 0.1}}
    ds = flagsim.simulate({**cfg, "solver": {"integrator": "euler", "dt": 1e-6}})
    out = tmp_path / "one.h5"
    ds.to_netcdf(out, engine="h5netcdf")
    printed = _bundling(out, "--every", "1e-5")
    rows = [line for line in printed.splitlines() if line.startswith("| 0")]
    assert len(rows) == 3 and all("| - | - | - | - |" in r for r in rows)
    assert "one flagellum: mean flux" in printed


def _experiment(name: str):
    """The script experiments/NAME.py as a module."""
    script = Path(__file__).parents[1] / "experiments" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _bundling(result, *args) -> str:
    """What `experiments/bundling.py RESULT ARGS` prints."""
    script = Path(__file__).parents[1] / "experiments" / "bundling.py"
    cmd = [sys.executable, str(script), str(result), *args]
    return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout


def test_hook_strain_reads_the_motor_segments_strain_and_turn_off_the_triads():
    """`experiments/hook_strain.py` on made-up frames: the rest state with every node past
    the motor shifted by 1e-4 um along the motor axis (the hook's) stretches the motor's
    segment alone, by that shift's share along the segment over its length (it leans 1 deg
    off the axis), no other segment strained, all of the elastic energy in stretch; the
    rest state with the first free node's triad turned 90 deg about the motor's D^3 from
    the motor's triad reads a motor segment turned by 90 deg."""
    cfg = {"t_end": 0.0, "discretization": {"ds": 0.1}, "output": {"triads": True}}
    rest = flagsim.simulate({**cfg, "solver": {"integrator": "euler", "dt": 1e-6}})
    moved = rest.copy(deep=True)
    moved["X"][0, 0, 1:, 2] += 1e-3 * 0.1  # the motor axis is +z
    turned = rest.copy(deep=True)
    d1, d2, d3 = rest.D.values[0, 0, 0]
    turned["D"][0, 0, 1] = np.stack([d2, -d1, d3])
    frames = [
        rest,
        *(f.assign_coords(time=[t]) for f, t in [(rest, 5e-4), (moved, 1e-3), (turned, 2e-3)]),
    ]
    hook_strain = _experiment("hook_strain")
    at_rest, stretched, wound = hook_strain.rows(xr.concat(frames, dim="time"), 0)
    t, motor, other, turn, other_turn, share, torque = stretched
    assert t == 1e-3 and torque == 0.0
    d = rest.X.values[0, 0, 1] - rest.X.values[0, 0, 0]  # the segment, along its D3 at rest
    assert motor == pytest.approx(1e-4 * d[2] / (d @ d), rel=1e-6)
    assert other < 1e-9 and share == pytest.approx(1.0, abs=1e-6)
    assert (turn, other_turn) == at_rest[3:5]  # moving the nodes leaves the triads
    assert wound[3] == pytest.approx(90.0, abs=1e-9) and at_rest[3] != pytest.approx(90.0)


def test_excursions_count_a_tip_leaving_past_the_far_threshold_and_back_within_the_near():
    """Fig. 14's departure and return, read off a made-up distance: approaching from afar
    is no departure, hovering between the thresholds none either; a trip past 1 um and
    back within 0.5 um is one, with its farthest point; one not back by the end says NaN."""
    from flagsim.analysis.metrics import excursions

    t = np.arange(12) / 10
    d = np.array([3.0, 2.0, 0.4, 0.6, 0.9, 0.45, 1.2, 4.0, 0.8, 0.5, 0.3, 1.5])
    trips = excursions(t, d)
    assert [(a, far) for a, far, _ in trips] == [(0.6, 4.0), (1.1, 1.5)]
    assert trips[0][2] == pytest.approx(0.9) and np.isnan(trips[1][2])
    assert excursions(t, np.full(12, 0.7)) == []  # never within: never left


def test_approach_rate_reads_a_swinging_tips_drift_not_its_phase():
    """A tip closing at 4 um/s while it swings +-0.5 um with its flagellum's turn (the
    return of Fig. 14 through curly 1): the line through the span reads 4 um/s where the
    span's two ends differ by a swing; a tip that holds reads 0; one output time refused."""
    from flagsim.analysis.metrics import approach_rate

    t = np.linspace(0.0, 1.0, 201)
    swing = 0.5 * np.sin(2 * np.pi * 12.5 * t + 1.0)
    d = np.stack([3.0 - 4.0 * t + swing, np.full_like(t, 0.3)], axis=1)
    rate = approach_rate(t, d, 0.2, 0.64)
    assert rate[0] == pytest.approx(4.0, abs=0.25) and rate[1] == pytest.approx(0.0, abs=1e-9)
    ends = (d[t.searchsorted(0.2), 0] - d[t.searchsorted(0.64), 0]) / 0.44
    assert abs(ends - 4.0) > 1.0  # what the ends alone would say
    with pytest.raises(ValueError, match="fewer than two"):
        approach_rate(t, d, 0.201, 0.204)


def test_bundling_and_fig14_read_a_tips_departure_and_return(tmp_path):
    """Fig. 12's layout with tip 1 made up to join the central tip (0.3 um), leave (2 um)
    and come back (0.2 um): `bundling.py --to -1` says when it left and came back, the
    others (2.45 um away throughout) never joined, so never left; fig14 draws it."""
    cfg = {"scene": {"layout": "central"}, "t_end": 0.0, "discretization": {"ds": 0.1}}
    one = flagsim.simulate({**cfg, "solver": {"integrator": "euler", "dt": 1e-6}})
    ds = xr.concat([one] * 4, dim="time").assign_coords(time=[0.0, 0.1, 0.2, 0.3])
    tip = ds.tip.values.copy()
    for k, away in [(1, 0.3), (2, 2.0), (3, 0.2)]:
        tip[k, 0] = tip[k, 3] + [away, 0.0, 0.0]
    out = tmp_path / "made_up.h5"
    ds.assign(tip=(ds.tip.dims, tip)).to_netcdf(out, engine="h5netcdf")
    lines = _bundling(out, "--to", "-1").splitlines()
    assert "tip 1 to tip 4: left at 0.200 s, 2.00 um at most, back at 0.300 s" in lines
    assert "tip 2 to tip 4: never left" in lines and "tip 3 to tip 4: never left" in lines
    png = tmp_path / "fig14.png"
    subprocess.run([sys.executable, str(FIGURES), "fig14", str(out), "-o", str(png)], check=True)
    assert png.stat().st_size > 10_000


def test_contact_length_is_the_arc_within_reach_of_another_flagellum():
    """Two rods along z, 0.1 um apart up to z = 1.5 um, the second then far off: the first's
    points within 0.2 um of the second reach z = 1.5 + sqrt(0.2^2 - 0.1^2) = 1.67 um, the
    second's all of its near stretch (each point half of its segments' 0.1 um)."""
    from flagsim.analysis.metrics import contact_length

    s = np.linspace(0.0, 3.0, 31)
    X = np.zeros((2, 31, 3))
    X[:, :, 2] = s
    X[1, :, 0] = np.where(s <= 1.5 + 1e-12, 0.1, 5.0)
    np.testing.assert_allclose(contact_length(X, s, 0.2), [0.05 + 16 * 0.1, 0.05 + 15 * 0.1])
    X[1, 20:] = np.nan  # a shorter second flagellum: its missing points reach nothing
    np.testing.assert_allclose(contact_length(X, s, 0.2), [1.65, 1.55])
    assert contact_length(X[:1], s).tolist() == [0.0]  # one flagellum touches none


def test_rigid_rotation_loads_reproduce_the_motion_and_flip_their_thrust_with_handedness():
    """The loads a turning helix needs give back, through the Stokes sums, its own rigid
    motion (u = Omega x X, w = Omega at every blob); its mirror image turned the same way
    pushes the other way along the axis (a reflection reverses the turn, not the thrust)."""
    from flagsim.analysis.flow import rigid_rotation_loads
    from flagsim.hydro import rs_velocities

    theta = np.linspace(0.0, 4 * np.pi, 61)
    X = np.c_[0.2 * np.cos(theta), -0.2 * np.sin(theta), 0.35 * theta]  # left-handed
    omega = 2 * np.pi * 100.0 * np.array([0.0, 0.0, 1.0])
    g, m = rigid_rotation_loads(X, 0.1, 1e-3, np.zeros(3), [0.0, 0.0, 2.0], 100.0)
    u, w = rs_velocities(X, X, g, m, 0.1, 1e-3)
    np.testing.assert_allclose(u, np.cross(omega, X), atol=1e-8 * 2 * np.pi * 100 * 0.2)
    np.testing.assert_allclose(w, np.broadcast_to(omega, w.shape), atol=1e-8 * 628.3)
    mirror = X * [1.0, -1.0, 1.0]
    g_mirror, _ = rigid_rotation_loads(mirror, 0.1, 1e-3, np.zeros(3), [0, 0, 1], 100.0)
    assert abs(g.sum(0)[2]) > 1e-3 * np.abs(g).sum()
    assert g_mirror.sum(0)[2] == pytest.approx(-g.sum(0)[2], rel=1e-9)


def test_resampling_a_rod_keeps_its_hook_nodes_and_spaces_the_rest_evenly():
    """A rod along z with two hook nodes (0, 0.03 um) then 0.1 um spacing, resampled at
    0.045 um from s = 0.06 um: the hook nodes stay, the rest lie on the rod 0.045 um apart."""
    from flagsim.analysis.flow import resampled

    s = np.concatenate([[0.0, 0.03], np.linspace(0.06, 2.76, 28)])
    X = np.c_[np.zeros_like(s), np.zeros_like(s), s]
    Y = resampled(s, X, 0.06, 0.045)
    np.testing.assert_allclose(Y[:2, 2], [0.0, 0.03])
    np.testing.assert_allclose(np.diff(Y[2:, 2]), 0.045)
    assert Y[2, 2] == pytest.approx(0.06) and Y[-1, 2] == pytest.approx(2.76)
    np.testing.assert_allclose(Y[:, :2], 0.0)


def test_rigid_motion_recovers_a_turn_and_a_drift_and_leaves_what_is_not_rigid():
    """Points turning at 100 Hz about a tilted axis while drifting: the fit gives the drift
    and the turn back and leaves nothing; a bending added on top is what it leaves."""
    from flagsim.analysis.metrics import rigid_motion

    rng = np.random.default_rng(1)
    X = rng.normal(size=(50, 3))
    omega = 2 * np.pi * 100 * np.array([0.1, 0.0, 1.0])
    v = np.array([3.0, -1.0, 2.0])
    V = v + np.cross(omega, X - X.mean(0))
    fit_v, fit_omega, rest = rigid_motion(X, V)
    np.testing.assert_allclose(fit_v, v, atol=1e-9)
    np.testing.assert_allclose(fit_omega, omega, atol=1e-9)
    np.testing.assert_allclose(rest, 0.0, atol=1e-9)
    bend = np.c_[np.zeros(50), np.zeros(50), 5.0 * (X[:, 0] ** 2 - (X[:, 0] ** 2).mean())]
    _, _, rest = rigid_motion(X, V + bend)
    assert np.linalg.norm(rest) > 0.5 * np.linalg.norm(bend - bend.mean(0))


def test_frame_flux_takes_the_interval_means_where_recorded_and_the_instants_before():
    """A run resumed from a file without flux_mean has NaN there for its early frames: the
    means over frames take those frames' instants and the later frames' interval means."""
    from flagsim.analysis.metrics import frame_flux

    t = np.arange(4) * 5e-3
    ds = xr.Dataset({"flux": ("time", [1.0, 2.0, 3.0, 4.0])}, coords={"time": t})
    np.testing.assert_array_equal(frame_flux(ds), [1.0, 2.0, 3.0, 4.0])
    ds["flux_mean"] = ("time", [np.nan, np.nan, 2.5, 3.5])
    np.testing.assert_array_equal(frame_flux(ds), [1.0, 2.0, 2.5, 3.5])


def three_around_a_centre(t, far):
    """A fake Fig. 12 result: tips 1 and 2 at (0.4, 0, 0) and (-0.4, 0, 0) from the central
    tip at the origin (0.8 um from each other), tip 0 ``far(t)`` out along y."""
    tip = np.zeros((t.size, 4, 3))
    tip[:, 0, 1] = far(t)
    tip[:, 1, 0], tip[:, 2, 0] = 0.4, -0.4
    return xr.Dataset({"tip": (("time", "flagellum", "xyz"), tip)}, coords={"time": t})


def test_the_central_tip_measure_sees_a_bundle_the_all_pairs_measure_does_not():
    t = np.linspace(0, 1, 11)
    ds = three_around_a_centre(t, lambda t: np.where(t < 0.5, 0.3, 2.0))
    assert metrics.tips_near(ds).tolist() == (t < 0.5).tolist()  # every tip near tip 4's
    assert not metrics.all_pairs_near(ds).any()  # tips 1 and 2 are 0.8 um apart
    assert metrics.all_pairs_near(ds, within=0.9).tolist() == (t < 0.5).tolist()


def test_held_from_is_where_a_state_lasts_to_the_end_not_its_first_crossing():
    t = np.linspace(0, 1, 11)
    inside = np.array([0, 0, 1, 0, 0, 1, 1, 0, 1, 1, 1], dtype=bool)
    assert metrics.first_time(t, inside) == pytest.approx(0.2)
    assert metrics.held_from(t, inside) == pytest.approx(0.8)
    assert np.isnan(metrics.held_from(t, ~inside))  # not inside at the last frame
    assert metrics.held_from(t, np.ones(11, bool)) == 0.0
    assert metrics.first_after(t, inside, 0.3) == pytest.approx(0.5)


def test_window_and_at_time_pick_output_times_and_refuse_a_time_not_output():
    t = np.round(np.arange(0, 1.0001, 0.005), 6)
    x = np.arange(t.size, dtype=float)
    assert metrics.window(t, 0.8, 1.0).sum() == 41  # both ends included
    assert metrics.at_time(t, x, 0.7) == 140
    with pytest.raises(ValueError, match="no output"):
        metrics.at_time(t, x, 0.7025)
