"""Results on disk: a killed job keeps its frames and resumes to the same answer."""

import hashlib
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import flagsim
from flagsim.config.build import ConfigError
from flagsim.dynamics.implicit import REMEDY_CAUSES
from flagsim.simulation.diagnostics import FrameSpec
from flagsim.simulation.progress import remedy_counts

RUN = [
    "discretization.ds=0.1",
    "solver=euler",
    "solver.dt=1e-6",
    "flagellum.filament.length=2.94",
    "output.every=5e-4",
    "output.flush_every=2",
    "t_end=0.05",
]


def job(run_dir, *extra):
    return [sys.executable, "-m", "flagsim", *RUN, *extra, f"hydra.run.dir={run_dir}"]


@pytest.mark.slow
def test_killed_job_keeps_its_frames_and_resumes_to_the_same_answer(tmp_path):
    killed, whole = tmp_path / "killed", tmp_path / "whole"
    p = subprocess.Popen(job(killed), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    result = killed / "result.h5"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:  # wait until a few batches are on disk
        time.sleep(0.5)
        try:
            with xr.open_dataset(result, engine="h5netcdf") as ds:
                if ds.sizes["time"] >= 6:
                    break
        except OSError:
            continue  # not written yet
    p.send_signal(signal.SIGKILL)
    p.wait()
    with xr.open_dataset(result, engine="h5netcdf") as ds:
        frames = ds.sizes["time"]
        assert 6 <= frames < 101 and ds.attrs["complete"] == 0
        assert np.isfinite(ds.X.values).all()
    # a second plain run refuses to overwrite it
    refused = subprocess.run(job(killed), capture_output=True, text=True)
    assert refused.returncode != 0 and "resume=true" in refused.stderr
    subprocess.run(job(killed, "resume=true"), check=True, capture_output=True)
    subprocess.run(job(whole), check=True, capture_output=True)
    with (
        xr.open_dataset(result, engine="h5netcdf") as a,
        xr.open_dataset(whole / "result.h5", engine="h5netcdf") as b,
    ):
        assert a.attrs["complete"] == 1 and a.sizes["time"] == b.sizes["time"] == 101
        np.testing.assert_array_equal(a.time.values, b.time.values)
        np.testing.assert_array_equal(a.X.values, b.X.values)
        np.testing.assert_array_equal(a.flux.values, b.flux.values)
        np.testing.assert_array_equal(a.flux_mean.values, b.flux_mean.values)


@pytest.mark.slow
def test_flux_mean_is_the_mean_of_the_flux_at_the_sample_steps(tmp_path):
    """A frame's flux_mean is the mean of the instantaneous flux at every sample step of its
    interval, its own step the last: the same run with frames at the sample interval gives
    those fluxes (frames 5e-4 s apart, samples 1e-4 s; the first frame has one sample)."""
    coarse, fine = tmp_path / "coarse", tmp_path / "fine"
    subprocess.run(job(coarse, "t_end=2e-3", "output.flux.average_every=1e-4"), check=True)
    subprocess.run(job(fine, "t_end=2e-3", "output.every=1e-4"), check=True)
    with (
        xr.open_dataset(coarse / "result.h5", engine="h5netcdf") as a,
        xr.open_dataset(fine / "result.h5", engine="h5netcdf") as b,
    ):
        assert a.attrs["flux_sample_interval_s"] == pytest.approx(1e-4)
        flux = b.flux.values
        expected = [flux[0], *(flux[1 + 5 * k : 6 + 5 * k].mean() for k in range(4))]
        np.testing.assert_allclose(a.flux_mean.values, expected, rtol=1e-12)
        np.testing.assert_allclose(a.flux.values, flux[::5], rtol=1e-12)
        assert np.abs(a.flux_mean.values[1:] - a.flux.values[1:]).max() > 0  # spinning up


# Kill the job from inside its third batch write, after HDF5 has flushed the resized file.
KILL_IN_BATCH = """
import hashlib, os, signal, sys
import h5netcdf.core
import flagsim

path, calls, resize = sys.argv[1], [], h5netcdf.core.Group.resize_dimension

def resize_then_die(self, name, size):
    calls.append(name)
    if len(calls) == 3:
        print(hashlib.sha1(open(path, "rb").read()).hexdigest(), flush=True)
    resize(self, name, size)
    if len(calls) == 3:
        self.flush()  # self is the h5netcdf.File: flagsim resizes on the root
        os.kill(os.getpid(), signal.SIGKILL)

h5netcdf.core.Group.resize_dimension = resize_then_die
flagsim.simulate({
    "t_end": 2e-3, "discretization": {"ds": 0.1}, "solver": {"integrator": "euler", "dt": 1e-6},
    "flagellum": {"filament": {"length": 2.94}}, "output": {"every": 1e-4, "flush_every": 2},
}, output=path)
"""


def test_a_kill_inside_a_batch_write_leaves_the_previous_batch_intact(tmp_path):
    result = tmp_path / "result.h5"
    p = subprocess.run(
        [sys.executable, "-c", KILL_IN_BATCH, str(result)], capture_output=True, text=True
    )
    assert p.returncode == -signal.SIGKILL, p.stderr
    before = p.stdout.split()[-1]  # the file's hash as the killed batch began
    assert hashlib.sha1(result.read_bytes()).hexdigest() == before
    with xr.open_dataset(result, engine="h5netcdf") as ds:
        assert ds.sizes["time"] == 4 and ds.attrs["complete"] == 0  # two whole batches
        assert np.isfinite(ds.X.values).all()


# 1 ms of a 3 um flagellum on a coarse grid
TINY = {
    "t_end": 1e-3,
    "discretization": {"ds": 0.1},
    "solver": {"integrator": "euler", "dt": 1e-6},
    "flagellum": {"filament": {"length": 2.94}},
}


def test_result_file_is_self_describing(tmp_path):
    out = tmp_path / "r.h5"
    cfg = {
        **TINY,
        "polymorph": {"start": 0.0},
        "tracers": {"count": 3},
        "output": {"every": 1e-4, "triads": True},
    }
    flagsim.simulate(cfg, output=out)
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        for name in ("X", "tip", "flux", "energy", "torsion", "motor_rate", "polymorph", "tracers"):
            assert name in ds, name
            if name != "polymorph":
                assert "units" in ds[name].attrs, name
            assert "long_name" in ds[name].attrs, name
        assert ds.time.attrs["units"] == "s" and ds.sizes["time"] == 11
        D = ds.D.values[-1, 0]  # recorded triads stay orthonormal
        np.testing.assert_allclose(
            np.einsum("kij,klj->kil", D, D), np.broadcast_to(np.eye(3), D.shape), atol=1e-12
        )
        assert ds.attrs["flagsim_version"] == flagsim.__version__
        assert "git_revision" in ds.attrs and "kink_speed: 90.0" in ds.attrs["config"]
    with pytest.raises(ConfigError, match="exists"):
        flagsim.simulate(cfg, output=out)
    with pytest.raises(
        ConfigError, match=r"different configuration \(motor\.rate = 100\.0 there, 50\.0 now"
    ):
        flagsim.simulate({**cfg, "resume": True, "motor": {"rate": 50.0}}, output=out)
    flagsim.simulate({**cfg, "output": {"every": 1e-4, "overwrite": True}}, output=out)
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert "D" not in ds  # triads are optional


def test_resuming_a_result_without_a_newer_variable_adds_it(tmp_path, monkeypatch):
    """A result written before flagsim recorded `contact_force` still resumes: the variable
    is added, NaN over the frames written before."""
    out = tmp_path / "r.h5"
    cfg = {
        **TINY,
        "scene": {"layout": "parallel"},
        "output": {"every": 2e-4, "flush_every": 2},
    }
    variables, frame = FrameSpec.variables, FrameSpec.frame
    with monkeypatch.context() as older:  # a flagsim that did not record it
        older.setattr(FrameSpec, "variables", lambda s: _without(variables(s)))
        older.setattr(FrameSpec, "frame", lambda s, sim: _without(frame(s, sim)))
        flagsim.simulate(cfg, output=out)
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert "contact_force" not in ds
    ds = flagsim.simulate({**cfg, "t_end": 2e-3, "resume": True}, output=out)
    assert ds.sizes["time"] == 11 and ds.attrs["complete"] == 1
    force = ds.contact_force.values
    assert np.isnan(force[:5]).all() and np.isfinite(force[6:]).all()


def _without(d: dict) -> dict:
    return {k: v for k, v in d.items() if k != "contact_force"}


def test_resuming_a_job_killed_before_its_first_batch_starts_it_afresh(tmp_path):
    """A job killed while it compiled leaves a result with no frame and no checkpoint;
    ``resume=true`` runs it from the start instead of refusing."""
    out = tmp_path / "r.h5"
    cfg = {**TINY, "output": {"every": 2e-4, "flush_every": 2}}
    flagsim.simulate(cfg, output=out)
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        empty = ds.isel(time=slice(0, 0))
        empty.encoding = {}  # the time dimension unlimited as written, nothing else
        empty.to_netcdf(tmp_path / "empty.h5", engine="h5netcdf")
    (tmp_path / "empty.h5").replace(out)
    out.with_suffix(".ckpt.npz").unlink()
    ds = flagsim.simulate({**cfg, "resume": True}, output=out)
    assert ds.sizes["time"] == 6 and ds.attrs["complete"] == 1


def test_resume_ignores_the_keys_of_other_integrators(tmp_path):
    """An Euler run resumes whatever ``solver.block`` now says (only the implicit stepper
    reads it; its default changed from 8 to 32), while an implicit run's block must match."""
    out = tmp_path / "r.h5"
    cfg = {**TINY, "output": {"every": 2e-4}}
    flagsim.simulate({**cfg, "solver": {**TINY["solver"], "block": 8}}, output=out)
    ds = flagsim.simulate({**cfg, "t_end": 2e-3, "resume": True}, output=out)
    assert ds.attrs["complete"] == 1 and ds.sizes["time"] == 11
    implicit = {**cfg, "solver": {"integrator": "implicit", "dt": 2e-5, "block": 8}}
    flagsim.simulate(implicit, output=tmp_path / "i.h5")
    with pytest.raises(ConfigError, match=r"solver\.block = 8 there, 16 now"):
        again = {**implicit, "solver": {**implicit["solver"], "block": 16}}
        flagsim.simulate({**again, "t_end": 2e-3, "resume": True}, output=tmp_path / "i.h5")


def test_a_resumed_run_may_flush_more_often_but_not_step_differently(tmp_path):
    """How often frames reach the disk is I/O, and the cap on the implicit clusters'
    growth only how a step in trouble is remedied: a long run resumes with a new
    ``output.flush_every`` and ``solver.merge``; a new output cadence is refused."""
    out = tmp_path / "r.h5"
    cfg = {**TINY, "output": {"every": 2e-4, "flush_every": 10}}
    flagsim.simulate(cfg, output=out)
    often = {**cfg, "output": {"every": 2e-4, "flush_every": 1}}
    ds = flagsim.simulate({**often, "t_end": 2e-3, "resume": True}, output=out)
    assert ds.attrs["complete"] == 1 and ds.sizes["time"] == 11
    with pytest.raises(ConfigError, match=r"output\.every"):
        denser = {**cfg, "output": {"every": 1e-4}}
        flagsim.simulate({**denser, "t_end": 3e-3, "resume": True}, output=out)
    implicit = {**cfg, "solver": {"integrator": "implicit", "dt": 2e-5, "merge": 8}}
    flagsim.simulate(implicit, output=tmp_path / "i.h5")
    raised = {**implicit, "solver": {**implicit["solver"], "merge": 16}}
    ds = flagsim.simulate({**raised, "t_end": 2e-3, "resume": True}, output=tmp_path / "i.h5")
    assert ds.attrs["complete"] == 1 and ds.sizes["time"] == 11


def test_the_stepper_counts_of_a_resumed_run_go_on_from_its_checkpoint(tmp_path):
    """Each frame records the implicit stepper's substeps, rejections, factorizations,
    substep and cluster size; they count the whole run, so a run resumed from its
    checkpoint records what the uninterrupted one does."""
    cfg = {
        **TINY,
        "solver": {"integrator": "implicit", "dt": 2e-5},
        "output": {"every": 2e-4, "flush_every": 1},
    }
    whole = flagsim.simulate({**cfg, "t_end": 2e-3}, output=tmp_path / "whole.h5")
    flagsim.simulate(cfg, output=tmp_path / "half.h5")
    resumed = flagsim.simulate({**cfg, "t_end": 2e-3, "resume": True}, output=tmp_path / "half.h5")
    steps = np.diff(whole.substeps.values)
    assert (steps >= 10).all()  # every step of 2e-5 s one substep at least, 10 a frame
    assert whole.substeps.values[-1] == whole.attrs["substeps_accepted"]
    assert whole.factorizations.values[-1] == whole.attrs["factorizations"] >= 2
    # the step control never stepped in (the substep held, none rejected), and says so
    assert [whole.attrs[f"remedies_{c}"] for c in REMEDY_CAUSES] == [0] * len(REMEDY_CAUSES)
    np.testing.assert_array_equal(resumed.substeps.values, whole.substeps.values)
    np.testing.assert_array_equal(resumed.substeps_rejected.values, 0)
    assert (whole.substep.values[1:] == 2e-5).all() and (whole.cluster_blocks.values == 4).all()
    assert whole.substep.attrs["units"] == "s"


def test_a_run_without_a_progress_bar_logs_its_pace_at_each_batch(tmp_path, caplog):
    cfg = {
        **TINY,
        "solver": {"integrator": "implicit", "dt": 2e-5},
        "output": {"every": 2e-4, "flush_every": 2, "progress": False},
    }
    with caplog.at_level("INFO", logger="flagsim"):
        flagsim.simulate(cfg, output=tmp_path / "r.h5")
    lines = [r.getMessage() for r in caplog.records if "per simulated s" in r.getMessage()]
    assert len(lines) == 3  # batches end at 0.4 and 0.8 ms, and the run at 1 ms
    assert lines[1].startswith("t = 0.0008 s of 0.001 s") and "20 substeps" in lines[1]
    assert lines[2].startswith("t = 0.001 s of 0.001 s") and "10 substeps" in lines[2]
    assert "step control" not in "".join(lines)  # it never stepped in
    counts = np.zeros(len(REMEDY_CAUSES), dtype=int)
    counts[[REMEDY_CAUSES.index("strain_jump"), REMEDY_CAUSES.index("wobble")]] = 3, 1
    assert remedy_counts(counts) == "; step control: strain_jump 3, wobble 1"


def test_the_flux_through_disks_of_several_radii_may_be_added_on_resume(tmp_path):
    """`output.flux.radii` records the flux through disks concentric with the flux disk:
    the one of the flux disk's own radius is `flux`.  A result that recorded none may
    start to on resume (NaN over the frames before); other radii than those recorded are
    refused, naming the key."""
    out = tmp_path / "r.h5"
    cfg = {**TINY, "output": {"every": 2e-4, "flush_every": 2}}
    flagsim.simulate(cfg, output=out)
    radii = {**cfg, "output": {**cfg["output"], "flux": {"radii": [0.5, 1.0, 3.0]}}}
    ds = flagsim.simulate({**radii, "t_end": 2e-3, "resume": True}, output=out)
    assert ds.radius.attrs["units"] == "um" and ds.flux_by_radius.attrs["units"] == "um3 s-1"
    by_radius = ds.flux_by_radius.values
    assert np.isnan(by_radius[:5]).all() and np.isfinite(by_radius[6:]).all()
    np.testing.assert_allclose(by_radius[6:, 1], ds.flux.values[6:], rtol=1e-12)
    assert (np.abs(by_radius[6:, 2]) > np.abs(by_radius[6:, 0])).all()
    other = {**cfg, "output": {**cfg["output"], "flux": {"radii": [2.0]}}}
    with pytest.raises(ConfigError, match=r"output\.flux\.radii = \[0\.5, 1\.0, 3\.0\] there"):
        flagsim.simulate({**other, "t_end": 3e-3, "resume": True}, output=out)
    with pytest.raises(ConfigError, match=r"output\.flux\.radii must be a positive number"):
        flagsim.simulate({**TINY, "output": {"flux": {"radii": [-1.0]}}})


def test_a_bundled_run_stops_once_its_bundle_has_held_and_a_resumed_one_where_it_would(tmp_path):
    """``stop.bundled_for``: two parallel flagella 1.2 um apart count as bundled from t = 0
    for a bundle distance of 5 um, so the run ends at the first frame 6e-4 s on (not t_end),
    saying why; resumed from a result cut at 4e-4 s, it still ends at 6e-4 s (the hold counts
    from the frames on file); with the paper's 0.5 um it runs to t_end."""
    cfg = {
        **TINY,
        "t_end": 2e-3,
        "scene": {"layout": "parallel"},
        "output": {"every": 2e-4, "flush_every": 1},
        "stop": {"bundled_for": 6e-4, "bundle_distance": 5.0},
    }
    ds = flagsim.simulate(cfg)
    assert ds.time.values[-1] == pytest.approx(6e-4)
    assert ds.attrs["stop_reason"] == "bundled" and ds.attrs["complete"] == 0
    out = tmp_path / "r.h5"
    flagsim.simulate({**cfg, "t_end": 4e-4}, output=out)
    resumed = flagsim.simulate({**cfg, "resume": True}, output=out)
    assert resumed.time.values[-1] == pytest.approx(6e-4)
    assert resumed.attrs["stop_reason"] == "bundled"
    apart = flagsim.simulate({**cfg, "stop": {"bundled_for": 6e-4}})
    assert apart.time.values[-1] == pytest.approx(2e-3) and apart.attrs["complete"] == 1


def test_a_run_archived_and_restored_on_another_machine_resumes_to_the_same_answer(tmp_path):
    """experiments/archive.py: a job directory saved (per-point variables in float32,
    compressed), restored elsewhere and resumed ends where the uninterrupted run does, its
    frames those of that run rounded to float32 (the checkpoint keeps float64)."""
    import importlib.util
    from pathlib import Path

    script = Path(__file__).parents[1] / "experiments" / "archive.py"
    spec = importlib.util.spec_from_file_location("archive", script)
    archive = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(archive)
    cfg = {**TINY, "solver": {"integrator": "implicit", "dt": 2e-5}, "output": {"every": 1e-4}}
    job = tmp_path / "machine1" / "fig_x"
    flagsim.simulate(cfg, output=job / "result.h5")
    saved = archive.save(job, tmp_path / "repo")
    assert (saved / "result.h5").stat().st_size < 0.6 * (job / "result.h5").stat().st_size
    restored = archive.restore("fig_x", tmp_path / "repo", tmp_path / "machine2")
    with pytest.raises(SystemExit, match="exists"):  # never over a copy that may be newer
        archive.restore("fig_x", tmp_path / "repo", tmp_path / "machine2")
    ds = flagsim.simulate({**cfg, "t_end": 2e-3, "resume": True}, output=restored / "result.h5")
    whole = flagsim.simulate({**cfg, "t_end": 2e-3})
    assert ds.attrs["complete"] == 1 and ds.X.dtype == np.float32
    np.testing.assert_array_equal(ds.time.values, whole.time.values)
    np.testing.assert_array_equal(ds.X.values, whole.X.values.astype(np.float32))
    np.testing.assert_array_equal(ds.flux.values, whole.flux.values)


def test_a_run_branched_from_another_ends_where_its_own_config_run_from_the_start_does(tmp_path):
    """``branch_from``: as Fig. 13 is Fig. 12 with one more flagellum reversing, a run that
    differs from another only in a schedule that begins after that run's checkpoint starts
    from it, and ends where its config run from t = 0 does; a branch whose schedules part
    before the checkpoint, or that changes anything else, is refused, saying which."""
    cfg = {
        **TINY,
        "scene": {"layout": "parallel"},
        "solver": {"integrator": "implicit", "dt": 2e-5},
        "output": {"every": 2e-4, "flush_every": 1},
        "t_end": 1.6e-3,
        "polymorph": {"start": 1.2e-3, "flagella": [0], "kink_speed": 1e3},
    }
    both = {**cfg, "polymorph": {**cfg["polymorph"], "flagella": [0, 1]}}
    source = tmp_path / "fig12" / "result.h5"
    flagsim.simulate({**cfg, "t_end": 1e-3}, output=source)  # at a refresh
    out = tmp_path / "fig13" / "result.h5"
    branched = flagsim.simulate({**both, "branch_from": str(source.parent)}, output=out)
    whole = flagsim.simulate(both)
    np.testing.assert_array_equal(branched.time.values, whole.time.values)
    np.testing.assert_array_equal(branched.X.values, whole.X.values)
    assert branched.attrs["branched_at_s"] == pytest.approx(1e-3)
    assert "flagella:\n  - 0\n  - 1" in branched.attrs["config"]
    one = flagsim.simulate(cfg)  # the branch did change the run after the checkpoint
    assert np.abs(one.X.values[-1] - whole.X.values[-1]).max() > 0.01
    resumed = flagsim.simulate({**both, "resume": True}, output=out)  # a branch resumes as itself
    np.testing.assert_array_equal(resumed.X.values, whole.X.values)
    early = {**cfg, "polymorph": {**both["polymorph"], "start": 8e-4}}
    with pytest.raises(
        ConfigError, match=r"flagellum 0's .* begins at 0\.0008 s, not after .* 0\.001 s"
    ):
        flagsim.simulate({**early, "branch_from": str(source)}, output=tmp_path / "x.h5")
    with pytest.raises(ConfigError, match=r"schedules and step \(motor\.rate = 100\.0 there"):
        flagsim.simulate(
            {**both, "motor": {"rate": 50.0}, "branch_from": str(source)}, output=tmp_path / "y.h5"
        )
    with pytest.raises(ConfigError, match=r"give simulate\(\) an output"):
        flagsim.simulate({**both, "branch_from": str(source)})
    with pytest.raises(ConfigError, match="no result with a checkpoint"):
        flagsim.simulate({**both, "branch_from": str(tmp_path)}, output=tmp_path / "z.h5")


def test_a_run_branched_at_a_shorter_step_goes_on_from_the_checkpoint_at_that_step(tmp_path):
    """``branch_from`` with another ``solver.dt``: a run that blew up goes on from its last
    checkpoint at a shorter step.  The frames up to the checkpoint are the source's, the
    rest come at the output cadence from steps of the new dt, the result says both steps,
    the branch resumes as itself, and it ends where the source continued at its own step
    does to within the first-order step's error; a step that does not divide the
    checkpoint's time is refused, naming solver.dt."""
    cfg = {
        **TINY,
        "solver": {"integrator": "implicit", "dt": 2e-5},
        "output": {"every": 2e-4, "flush_every": 1},
        "t_end": 1.6e-3,
    }
    source = tmp_path / "source" / "result.h5"
    early = flagsim.simulate({**cfg, "t_end": 1e-3}, output=source)
    finer = {**cfg, "solver": {**cfg["solver"], "dt": 1e-5}, "branch_from": str(source.parent)}
    out = tmp_path / "finer" / "result.h5"
    branched = flagsim.simulate(finer, output=out)
    np.testing.assert_allclose(branched.time.values, np.arange(9) * 2e-4, rtol=1e-12)
    np.testing.assert_array_equal(branched.X.values[:6], early.X.values)
    assert branched.attrs["dt_s"] == 1e-5 and branched.attrs["branched_dt_s"] == 2e-5
    assert branched.attrs["branched_at_s"] == pytest.approx(1e-3)
    whole = flagsim.simulate(cfg)  # the source, gone on at its own step
    gap = np.abs(branched.X.values[-1] - whole.X.values[-1]).max()
    assert 0 < gap < 1e-3  # um: another step after 1 ms, the same motion
    resumed = flagsim.simulate({**finer, "resume": True, "t_end": 1.6e-3}, output=out)
    np.testing.assert_array_equal(resumed.X.values, branched.X.values)
    odd = {**finer, "solver": {**cfg["solver"], "dt": 3e-5}}
    with pytest.raises(ConfigError, match=r"solver\.dt = 3e-05 s does not divide .* 0\.001 s"):
        flagsim.simulate(odd, output=tmp_path / "odd" / "result.h5")


def test_an_implicit_run_whose_step_fails_goes_back_to_its_checkpoint_at_half_the_step(tmp_path):
    """``solver.retries``: an implicit run whose step control finds no substep (here: none
    may move a point by 0.02 eps, nor shorten below dt) goes back to its last checkpoint
    and on at half the step, unaided.  It is the run that branching from that checkpoint
    at half the step makes, frame for frame; the result records where and at what step it
    went on; killed after that, it resumes as itself; with no retries left it stops."""
    from flagsim.simulation.guard import BlowupError

    # refreshes on every frame: a resumed implicit run factors where the uninterrupted one did
    solver = {"integrator": "implicit", "dt": 1e-4, "merge": 4, "refresh": 2}
    solver["implicit"] = {"max_halvings": 0, "max_move": 0.02}
    cfg = {**TINY, "solver": solver, "output": {"every": 2e-4, "flush_every": 1}, "t_end": 2e-3}
    out = tmp_path / "retried" / "result.h5"
    retried = flagsim.simulate(cfg, output=out)
    assert retried.attrs["complete"] == 1 and "stop_reason" not in retried.attrs
    np.testing.assert_allclose(retried.attrs["retried_at_s"], [1e-3], rtol=1e-12)
    np.testing.assert_allclose(retried.attrs["retried_dt_s"], [5e-5], rtol=1e-12)
    np.testing.assert_allclose(retried.time.values, np.arange(11) * 2e-4, rtol=1e-12)
    stopped = tmp_path / "stopped" / "result.h5"
    once = {**cfg, "solver": {**solver, "retries": 0}}
    with pytest.raises(BlowupError, match=r"failed at t = 0\.0011 s"):
        flagsim.simulate(once, output=stopped)
    half = {**cfg, "solver": {**solver, "dt": 5e-5}, "branch_from": str(stopped.parent)}
    branched = flagsim.simulate(half, output=tmp_path / "branched" / "result.h5")
    np.testing.assert_array_equal(retried.X.values, branched.X.values)
    np.testing.assert_array_equal(retried.flux_mean.values, branched.flux_mean.values)
    part = tmp_path / "part" / "result.h5"
    flagsim.simulate({**cfg, "t_end": 1.4e-3}, output=part)  # killed at 1.4 ms
    resumed = flagsim.simulate({**cfg, "resume": True}, output=part)
    np.testing.assert_array_equal(resumed.X.values, retried.X.values)
    assert resumed.attrs["retried_at_s"] == retried.attrs["retried_at_s"]  # one: a scalar
    spent = {
        **cfg,
        "solver": {**solver, "retries": 1, "implicit": {"max_halvings": 0, "max_move": 0.01}},
    }
    with pytest.raises(BlowupError, match=r"substep of 5e-05 s"):  # 0.01 eps fails at both
        flagsim.simulate(spent, output=tmp_path / "spent" / "result.h5")


ARCHIVED = sorted((Path(__file__).parents[1] / "experiments" / "runs").glob("*/result.ckpt.npz"))


@pytest.mark.parametrize("ckpt", ARCHIVED, ids=[p.parent.name for p in ARCHIVED])
def test_every_archived_checkpoint_loads_as_the_state_of_its_runs_last_frame(ckpt):
    """experiments/runs/*: each checkpoint is a Checkpoint of its run's scene at the run's
    last frame, with the implicit stepper's memory where it ran (resuming them repeats the
    run: the config is compared first, docs/how-to/resume-and-branch.md; forward Euler
    keeps none)."""
    from omegaconf import OmegaConf

    from flagsim.config.build import build_scene_from, to_config
    from flagsim.simulation.checkpoint import Checkpoint

    point = Checkpoint.load(ckpt)
    with xr.open_dataset(ckpt.with_name("result.h5"), engine="h5netcdf") as ds:
        config = to_config(OmegaConf.create(ds.attrs["config"]))
        t_last = float(ds.time[-1])
    scene = build_scene_from(config)
    assert point.X.shape == (scene.n_nodes, 3) and point.D.shape == (scene.n_nodes, 3, 3)
    assert point.P.shape == scene.tracers0.shape
    dt = point.dt or config.solver.dt  # a run that went back and on at a shorter step
    assert point.step * dt == pytest.approx(t_last, abs=1e-9)
    if config.solver.integrator == "implicit":
        assert {"h", "accepted", "factorizations"} <= set(point.stepper)
    else:
        assert not point.stepper
