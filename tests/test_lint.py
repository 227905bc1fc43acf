"""The code stays ruff-clean (lint and format), so CI catches style drift too."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("args", [["check"], ["format", "--check"]], ids=["lint", "format"])
def test_ruff(args):
    ruff = shutil.which("ruff")
    assert ruff, "ruff is a test dependency: pip install -e '.[test]'"
    paths = [str(ROOT / d) for d in ("flagsim", "tests")]
    p = subprocess.run([ruff, *args, *paths], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
