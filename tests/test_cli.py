"""The flagsim command and flagsim.simulate as a new user meets them."""

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

import flagsim
from flagsim.config.build import ConfigError

QUICK = [
    "discretization.ds=0.1",
    "solver=euler",
    "solver.dt=1e-6",
    "flagellum.filament.length=2.94",
]


def flagsim_cli(tmp_path, *args):
    return subprocess.run(
        [sys.executable, "-m", "flagsim", *args, f"hydra.run.dir={tmp_path}"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )


def test_single_scene_writes_its_dataset(tmp_path):
    p = flagsim_cli(tmp_path, "scene=single", "t_end=0.002", *QUICK)
    assert p.returncode == 0, p.stderr
    out = tmp_path / "result.h5"
    assert f"wrote {out}" in p.stdout
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds.X.dims == ("time", "flagellum", "point", "xyz")
        assert ds.X.attrs["units"] == "um" and ds.s.attrs["units"] == "um"
        assert ds.sizes["point"] == 31 and ds.sizes["flagellum"] == 1
        assert list(ds.kind.values) == ["bend", "twist", "shear", "stretch"]
        assert ds.energy.dims == ("time", "kind") and ds.flux.dims == ("time",)
        assert ds.flux.attrs["units"] == "um3 s-1"
        assert float(ds.time[-1]) == pytest.approx(0.002)
        assert "rate: 100.0" in ds.attrs["config"]  # the resolved config travels with the data
        assert float(ds.s[-1]) == pytest.approx(3.0)
    assert (tmp_path / "main.log").exists() or list(tmp_path.glob("*.log"))


@pytest.mark.parametrize(
    "override, message",
    [
        ("t_ned=0.01", "Key 't_ned' not in 'Config'"),
        ("+t_ned=0.01", "Key 't_ned' not in 'Config'"),
        ("experiment=fig08", "Available options in 'experiment'"),
        ("flagellum.hook.length=5", "must be shorter than flagellum.filament.length"),
    ],
)
def test_bad_configs_fail_at_start_naming_the_key(tmp_path, override, message):
    """The command refuses them before it writes anything (every message:
    tests/test_bad_inputs.py)."""
    p = flagsim_cli(tmp_path, override, *QUICK)
    assert p.returncode != 0
    assert message in p.stderr + p.stdout
    assert not (tmp_path / "result.h5").exists()


def test_simulate_takes_a_plain_dict_and_refuses_bad_values():
    ds = flagsim.simulate(
        {
            "t_end": 1e-4,
            "discretization": {"ds": 0.1},
            "solver": {"integrator": "euler", "dt": 1e-6},
            "flagellum": {"filament": {"length": 2.94}},
        }
    )
    assert ds.sizes["time"] == 2 and ds.attrs["complete"] == 1
    with pytest.raises(ConfigError, match=r"discretization\.ds must be a positive number"):
        flagsim.simulate({"discretization": {"ds": 0.0}})
    with pytest.raises(ConfigError, match="fluid"):
        flagsim.simulate({"fluid": {"viscosity": -1.0}})


def test_a_hook_spacing_of_its_own_is_recorded_with_the_result():
    cfg = {"discretization": {"ds": 0.1, "hook_ds": 0.03}, "flagellum": {"hook": {"length": 0.09}}}
    ds = flagsim.simulate({**cfg, "t_end": 0})
    assert ds.attrs["n_hook_segments"] == [3]  # 0.09 um in three of 0.03, the filament at 0.1
    assert ds.attrs["hook_ds_um"] == pytest.approx(0.03) and ds.attrs["ds_um"] == pytest.approx(0.1)
    np.testing.assert_allclose(np.diff(ds.s.values[:5]), [0.03, 0.03, 0.03, 0.1], rtol=1e-12)


def test_a_new_form_from_the_command_line_and_from_python(tmp_path):
    """+polymorph.forms.NAME={pitch, radius, handedness} (the command line) and the same
    mapping from Python (as in a YAML experiment) make the rest form."""
    form = "{pitch:1.5,radius:0.3,handedness:-1}"
    p = flagsim_cli(
        tmp_path, f"+polymorph.forms.wide={form}", "flagellum.filament.form=wide", "t_end=0", *QUICK
    )
    assert p.returncode == 0, p.stderr
    with xr.open_dataset(tmp_path / "result.h5", engine="h5netcdf") as ds:
        radial = (ds.X.values[0, 0, :, 0] ** 2 + ds.X.values[0, 0, :, 1] ** 2) ** 0.5
    assert radial.max() == pytest.approx(0.3, rel=0.03)  # the helix of radius 0.3 um
    wide = {"polymorph": {"forms": {"wide": {"pitch": 1.5, "radius": 0.3, "handedness": -1}}}}
    ds = flagsim.simulate({**wide, "flagellum": {"filament": {"form": "wide"}}, "t_end": 0})
    radial = (ds.X.values[0, 0, :, 0] ** 2 + ds.X.values[0, 0, :, 1] ** 2) ** 0.5
    assert radial.max() == pytest.approx(0.3, rel=0.03)
    bad = {"polymorph": {"forms": {"w": {"pitch": 1.5, "radus": 0.3, "handedness": 2}}}}
    with pytest.raises(ConfigError, match=r"unknown key 'radus'.*\n.*radius is missing"):
        flagsim.simulate(bad)


def test_step_convergence_refuses_an_output_interval_past_its_span():
    from flagsim.analysis.probes import step_convergence

    with pytest.raises(ValueError, match="longer than --span"):
        step_convergence("no/run", None, 0.002, [1e-5], 0.005)


@pytest.mark.slow
def test_step_convergence_runs_from_a_stored_state_without_its_job_directory():
    """A state shipped with its overrides (tests/data/NAME.npz) is a run of its own for
    `flagsim-probe step-convergence`: the scene of those overrides (Fig. 10's pair at
    quick), started at the state's time, with the config changes given after it."""
    from pathlib import Path

    from flagsim.analysis.probes import step_convergence

    state = Path(__file__).parent / "data" / "fig10_quick_bundle.npz"
    rows = step_convergence(state, None, 2e-5, [1e-5, 5e-6], 1e-5, ["motor.body_radius=1.0"])
    t0 = float(np.load(state)["t"])
    assert len(rows) == 2 and np.allclose(rows.t0_s, t0, rtol=1e-12)
    assert list(rows.dt_s) == [1e-5, 5e-6] and rows.tip_vs_finest_um.iloc[-1] == "0 0"


def test_a_run_that_blows_up_says_how_to_go_on_from_its_checkpoint(tmp_path):
    """A run that blows up past its first checkpoint prints the command that branches from
    it at half the step into a job directory beside it; that command, run as printed,
    goes on from the checkpoint to t_end."""
    unstable = [*QUICK[:2], "solver.allow_unstable=true", QUICK[3], "solver.dt=6e-6"]
    args = [*unstable, "t_end=1e-3", "output.every=1e-4", "output.flush_every=1"]
    run = tmp_path / "run"
    p = flagsim_cli(run.mkdir() or run, *args)
    assert p.returncode == 3, p.stderr
    said = (p.stdout + p.stderr).split("at half the step: flagsim ")
    assert "checkpoint (t = 0.000102 s)" in said[0] and len(said) == 2
    command = said[1].split()
    assert "solver.dt=3e-06" in command and f"branch_from={run}" in command
    go_on = subprocess.run(
        [sys.executable, "-m", "flagsim", *command], capture_output=True, text=True, timeout=300
    )
    assert go_on.returncode == 0, go_on.stderr
    with xr.open_dataset(tmp_path / "run_dt3e-06" / "result.h5", engine="h5netcdf") as ds:
        assert float(ds.time[-1]) == pytest.approx(1e-3, abs=3e-6)  # t_end in whole steps
        assert ds.attrs["branched_dt_s"] == 6e-6 and ds.attrs["dt_s"] == 3e-6
        assert ds.attrs["branched_at_s"] == pytest.approx(1.02e-4)
