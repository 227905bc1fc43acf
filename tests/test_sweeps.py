"""Sweeps as a lab runs them: joblib locally, submitit's local executor, then the table."""

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import xarray as xr

from flagsim.analysis.collect import collect
from flagsim.config import CONF_DIR, compose


def sweep(tmp_path, *args):
    cmd = [
        sys.executable,
        "-m",
        "flagsim",
        "-m",
        "experiment=fig10",
        "resolution=quick",
        "t_end=0.002",
        "output.every=1e-3",
        f"hydra.sweep.dir={tmp_path}",
        *args,
    ]
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    return p


def collected(sweep_dir: Path, **read) -> pd.DataFrame:
    """The sweep's table written to summary.csv, as flagsim-collect writes it, and read."""
    collect([sweep_dir]).to_csv(sweep_dir / "summary.csv", index=False)
    return pd.read_csv(sweep_dir / "summary.csv", **read)


@pytest.mark.slow
def test_fig10_sweep_through_joblib_becomes_the_bundling_table(tmp_path):
    p = sweep(tmp_path)
    assert "Joblib" in p.stdout + p.stderr
    results = sorted(tmp_path.glob("*/result.h5"))
    assert len(results) == 12  # 3 hook lengths x 4 hook moduli
    with xr.open_dataset(results[0], engine="h5netcdf") as ds:
        assert ds.sizes["flagellum"] == 2 and ds.attrs["complete"] == 1
    p = subprocess.run(
        [sys.executable, "-m", "flagsim.cli.collect", str(tmp_path)], capture_output=True, text=True
    )
    assert "12 jobs" in p.stdout, p.stderr
    table = pd.read_csv(tmp_path / "summary.csv")
    assert len(table) == 12
    grid = table[["flagellum.hook.length", "flagellum.hook.bend_ratio"]]
    assert sorted(set(grid["flagellum.hook.length"])) == [0.06, 0.12, 0.18]
    assert sorted(set(grid["flagellum.hook.bend_ratio"])) == [0.0125, 0.025, 0.05, 0.1]
    for column in (
        "bundle_onset_s",
        "bundle_duration_s",
        "final_tip_distance_um",
        "mean_flux_um3_s",
    ):
        assert column in table
    png = tmp_path / "fig10.png"
    figures = Path(__file__).resolve().parents[1] / "experiments" / "figures.py"
    drawn = subprocess.run(
        [sys.executable, str(figures), "fig10", str(tmp_path / "summary.csv"), "-o", str(png)],
        check=True,
        capture_output=True,
        text=True,
    )
    assert png.stat().st_size > 10_000
    rows = [line for line in drawn.stdout.splitlines() if line.startswith("| ")]
    assert len(rows) == 1 + 12 and rows[1].startswith("| 60 nm, a/10 |")  # header, jobs
    # parallel motors 1.2 um apart: the tips start about that far apart
    assert table.final_tip_distance_um.between(1.0, 1.4).all()


@pytest.mark.slow
def test_sweep_through_submitit_local_executor(tmp_path):
    p = sweep(
        tmp_path,
        "hydra/launcher=local",
        "flagellum.hook.length=0.06",
        "flagellum.hook.bend_ratio=0.1,0.05",
    )
    assert "Submitit 'local'" in p.stdout + p.stderr
    assert len(list(tmp_path.glob("*/result.h5"))) == 2


@pytest.mark.slow
def test_a_job_that_blows_up_does_not_stop_the_sweep(tmp_path):
    sweep(
        tmp_path,
        "t_end=0.004",
        "solver=euler",
        "solver.allow_unstable=true",
        "solver.dt=1e-7,4e-6",
        "flagellum.hook.length=0.06",
        "flagellum.hook.bend_ratio=0.05",
    )
    table = collected(tmp_path).sort_values("solver.dt")
    assert table.complete.tolist() == [1, 0]  # the unstable one stopped, the other finished


EXPERIMENTS = sorted(p.stem for p in (CONF_DIR / "experiment").glob("*.yaml"))


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_every_experiment_composes_into_a_valid_scene(name):
    """Each experiment, as `flagsim experiment=NAME` composes it, passes the checks and
    builds its scene at the paper's resolution."""
    from omegaconf import OmegaConf

    from flagsim.config.build import build_scene_from, to_config

    config = to_config(OmegaConf.to_container(compose([f"experiment={name}"]), resolve=True))
    assert config.t_end > 0.01  # the experiment's own end, not the default's
    assert build_scene_from(config).n_nodes >= 303


def test_the_command_prints_an_experiments_config(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "flagsim", "experiment=fig12", "--cfg", "job"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert p.returncode == 0, p.stderr
    assert "layout: central" in p.stdout and "t_end: 1.2" in p.stdout


def test_fig11_prints_the_steady_tip_distance_over_2phi_and_the_hook_modulus(tmp_path):
    """The table beside Fig. 11b: a row per 2 phi (twice the swept half angle), a column per
    hook modulus, stiffest first, each cell that job's steady tip distance."""
    table = pd.DataFrame(
        [
            {
                "scene.half_angle": phi,
                "flagellum.hook.bend_ratio": r,
                "steady_tip_distance_um": phi + r,
            }
            for phi in (5, 10)
            for r in (0.1, 0.0125)
        ]
    )
    table.to_csv(tmp_path / "summary.csv", index=False)
    figures = Path(__file__).resolve().parents[1] / "experiments" / "figures.py"
    drawn = subprocess.run(
        [sys.executable, str(figures), "fig11", str(tmp_path / "summary.csv"), "-o",
         str(tmp_path / "fig11.png")],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    rows = [line for line in drawn.stdout.splitlines() if line.startswith("| ")]
    assert rows == [
        "| 2 phi (deg) | a/10 | a/80 |",
        "| 10 | 5.1 | 5.01 |",
        "| 20 | 10.1 | 10.01 |",
    ]


def test_a_sweep_with_a_job_that_wrote_no_frame_yet_is_still_collected(tmp_path):
    """A sweep stopped while a job had just started (its result.h5 has no frame yet): the
    table has the finished job's row and, for the other, no numbers and why, not a
    traceback."""
    import flagsim

    cfg = {"t_end": 2e-5, "output": {"every": 1e-5}, "discretization": {"ds": 0.1}}
    ds = flagsim.simulate({**cfg, "solver": {"integrator": "euler", "dt": 1e-6}})
    for job, frames in (("0", ds), ("1", ds.isel(time=slice(0, 0)))):
        (tmp_path / job).mkdir()
        frames.to_netcdf(tmp_path / job / "result.h5", engine="h5netcdf")
    table = collected(tmp_path, keep_default_na=False)
    assert table.stop_reason.tolist() == ["", "no frames written"]
    assert table.complete.tolist() == [1, 0]
    assert float(table.t_end_s[0]) == pytest.approx(2e-5) and table.t_end_s[1] == ""
