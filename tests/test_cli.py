"""The flagsim command and flagsim.simulate as a new user meets them."""

import subprocess
import sys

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
        [sys.executable, "-m", "flagsim.cli.main", *args, f"hydra.run.dir={tmp_path}"],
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
        ("flagellum.hook.length=-1", "flagellum.hook.length must be a positive number"),
        ("flagellum.hook.length=5", "must be shorter than flagellum.filament.length"),
        ("flagellum.filament.form=curly7", "unknown form 'curly7'"),
        ("solver.dt=fast", "full_key: solver.dt"),
    ],
)
def test_bad_configs_fail_at_start_naming_the_key(tmp_path, override, message):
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
