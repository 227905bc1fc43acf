"""flagsim installs like a package: the configs and the experiments ship inside it, and the
command runs from any directory."""

import fnmatch
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from flagsim.config import CONF_DIR, compose

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "flagsim"


def test_the_configs_live_in_the_package_and_every_one_is_package_data():
    """flagsim/conf/ holds config.yaml, its groups and the experiments; pyproject.toml's
    package data names every file there, so a wheel carries them all."""
    assert CONF_DIR == PACKAGE / "conf" and (CONF_DIR / "config.yaml").exists()
    globs = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"
    ]["flagsim"]
    files = [p.relative_to(PACKAGE).as_posix() for p in CONF_DIR.rglob("*.yaml")]
    assert len(files) > 30 and any(f.startswith("conf/experiment/") for f in files)

    def shipped(f):  # a glob's * stops at a slash, as setuptools' does
        return any(fnmatch.fnmatch(f, g) and f.count("/") == g.count("/") for g in globs)

    assert [f for f in files if not shipped(f)] == []


def test_compose_gives_what_the_command_runs():
    """flagsim.config.compose, what the tests and the benchmarks use, reads the package's
    configs: an experiment over a resolution, with its sweep."""
    cfg = compose(["experiment=fig10", "resolution=quick"], hydra=True)
    assert cfg.scene.layout == "parallel" and cfg.discretization.ds == 0.06
    assert "flagellum.hook.length" in cfg.hydra.sweeper.params


@pytest.mark.slow
def test_a_wheel_installed_into_a_fresh_environment_runs_an_experiment(tmp_path):
    """`pip install` of the wheel (no editable checkout) and `flagsim experiment=fig8
    resolution=quick t_end=0.01` from a directory outside the source tree."""
    wheels, venv, elsewhere = tmp_path / "wheels", tmp_path / "venv", tmp_path / "elsewhere"
    pip = [sys.executable, "-m", "pip"]
    subprocess.run([*pip, "wheel", str(ROOT), "--no-deps", "-q", "-w", wheels], check=True)
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", venv], check=True)
    python = venv / "bin" / "python"
    wheel = next(wheels.glob("flagsim-*.whl"))
    # --ignore-installed: a flagsim the base environment holds (an editable checkout) is
    # not this wheel, whatever its version says
    install = ["install", "-q", "--no-deps", "--ignore-installed", wheel]
    subprocess.run([python, "-m", "pip", *install], check=True)
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # no checkout on the path
    where = subprocess.run(
        [python, "-c", "import flagsim; print(flagsim.__file__)"],
        capture_output=True, text=True, cwd=elsewhere, check=True, env=env,
    ).stdout  # fmt: skip
    assert Path(where).is_relative_to(venv), where  # the wheel's, not the checkout's
    run = subprocess.run(
        [venv / "bin" / "flagsim", "experiment=fig8", "resolution=quick", "t_end=0.01"],
        capture_output=True, text=True, cwd=elsewhere, timeout=900, env=env,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]
    results = list(elsewhere.glob("outputs/*/*/result.h5"))
    assert len(results) == 1 and f"wrote {results[0]}" in run.stdout
