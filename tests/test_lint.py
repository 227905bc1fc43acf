"""The code stays ruff-clean (lint and format), so CI catches style drift too."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHECKED = ("flagsim", "tests", "benchmarks", "experiments", "docs")


@pytest.mark.parametrize("args", [["check"], ["format", "--check"]], ids=["lint", "format"])
def test_ruff(args):
    """ruff of the interpreter running the tests (``python -m ruff``), so an unactivated
    virtual environment's ``.venv/bin/python -m pytest`` finds it without PATH."""
    paths = [str(ROOT / d) for d in CHECKED if (ROOT / d).exists()]
    p = subprocess.run(
        [sys.executable, "-m", "ruff", *args, *paths], capture_output=True, text=True, cwd=ROOT
    )
    missing = "No module named ruff" in p.stderr
    assert not missing, "ruff is a test dependency: pip install -e '.[test]'"
    assert p.returncode == 0, p.stdout + p.stderr
