"""The docs say what the archived runs say: their generated tables match what the scripts
compute now."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _script(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("doc", ["docs/results.md"])
def test_the_results_tables_are_the_archived_runs(doc):
    """Every table between tables.py markers is what experiments/tables.py computes from
    experiments/runs/ now (python experiments/tables.py rewrites them)."""
    tables = _script(ROOT / "experiments" / "tables.py")
    text = (ROOT / doc).read_text()
    assert tables.MARKED.search(text), f"{doc} has no generated table"
    for m in tables.MARKED.finditer(text):
        assert m["body"] == tables.TABLES[m["name"]]() + "\n", (
            f"{doc}: table {m['name']} differs from the archives: python experiments/tables.py"
        )
