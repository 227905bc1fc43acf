"""The docs say what the archived runs and the code say: their generated tables and
reference pages match what the scripts compute now, every picture names the command that
draws it, every test they cite exists, and no page speaks of how the work was done."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _script(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _pages() -> list[Path]:
    return [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]


@pytest.mark.parametrize(
    "doc", ["docs/results.md", "docs/swimming.md", "docs/performance.md", "README.md"]
)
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


def test_every_picture_is_drawn_by_a_command_printed_beside_it_and_every_png_is_shown():
    shown = set()
    for page in _pages():
        lines = page.read_text().splitlines()
        for i, line in enumerate(lines):
            for png in re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", line):
                target = (page.parent / png).resolve()
                assert target.exists(), f"{page.name}:{i + 1}: {png} does not exist"
                shown.add(target)
                rel = target.relative_to(ROOT).as_posix()
                commands = [x for x in lines[max(0, i - 30) : i] if x.startswith("    ")]
                assert any(rel in x for x in commands), (
                    f"{page.name}:{i + 1}: no command writing {rel} printed above {png}"
                )
    unshown = sorted(p.name for p in DOCS.rglob("*.png") if p.resolve() not in shown)
    assert not unshown, f"pictures no page shows: {unshown}"


# how the work was done is git's business (the words are split so this file passes)
HISTORY = re.compile(r"\b(sess" r"ions?|tu" r"rn [0-9]+|iss" r"ue [0-9]+)\b", re.I)
CHECKED = (
    "README.md", "CHANGELOG.md", "docs", "experiments", "benchmarks", "flagsim", "tests", ".ci"
)  # fmt: skip


def test_no_page_or_source_says_how_the_work_was_done():
    found = []
    for top in CHECKED:
        path = ROOT / top
        files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
        for f in files:
            if f.suffix in {".h5", ".npz", ".png", ".pyc"} or "__pycache__" in f.parts:
                continue
            for n, line in enumerate(f.read_text(errors="ignore").splitlines(), 1):
                if HISTORY.search(line):
                    found.append(f"{f.relative_to(ROOT)}:{n}: {line.strip()[:80]}")
    assert not found, "\n".join(found[:20])


def test_the_reference_pages_are_the_schema_and_the_output_declarations():
    """docs/reference/config.md and output.md are what docs/reference/generate.py writes
    from flagsim/config/schema.py, flagsim/conf/ and FrameSpec now."""
    generate = _script(DOCS / "reference" / "generate.py")
    for name, page in generate.PAGES.items():
        assert (DOCS / "reference" / name).read_text() == page(), (
            f"docs/reference/{name} is out of date: python docs/reference/generate.py"
        )
    assert set(generate.ATTRIBUTES) == set(generate.result_attributes()), "attributes drifted"


def test_the_metrics_reference_lists_every_column_of_a_sweep_table():
    import numpy as np
    import xarray as xr

    from flagsim.analysis.metrics import summary

    t = np.linspace(0, 1, 11)
    tip = np.zeros((t.size, 2, 3))
    tip[:, 1, 0] = 1 - t
    ds = xr.Dataset(
        {
            "tip": (("time", "flagellum", "xyz"), tip),
            "X": (("time", "flagellum", "point", "xyz"), np.stack([tip, tip + 1], axis=2)),
            "flux": (("time",), np.ones(t.size)),
            "energy": (("time", "kind"), np.ones((t.size, 4))),
            "motor_torque": (("time", "flagellum"), np.ones((t.size, 2))),
        },
        coords={"time": t, "kind": ["bend", "twist", "shear", "stretch"]},
        attrs={"n_hook_segments": [0, 0]},
    )
    page = (DOCS / "reference" / "metrics.md").read_text()
    listed = set(re.findall(r"^\| `(\w+)`(?:, `(\w+)`)? \|", page, re.M))
    listed = {name for pair in listed for name in pair if name}
    assert set(summary(ds)) <= listed, set(summary(ds)) - listed


def test_every_test_a_page_cites_exists():
    names = set()
    for f in (ROOT / "tests").glob("test_*.py"):
        names |= set(re.findall(r"^def (test_\w+)", f.read_text(), re.M))
    cited = set()
    for page in _pages():
        cited |= set(re.findall(r"\b(test_[a-z0-9_]+)\b(?!\.py|\.\.\.|_\.\.\.)", page.read_text()))
    modules = {f.stem for f in (ROOT / "tests").glob("test_*.py")}
    assert not cited - names - modules, sorted(cited - names - modules)


def test_every_section_the_code_points_to_is_there():
    """A comment's pointer, docs/PAGE.md, "Section", names a page that exists and a heading
    or a bold paragraph lead on it that starts so."""
    pointer = re.compile(r'(docs/[\w/-]+\.md)(?:, | \()"([^"]+)"', re.S)
    missing = []
    for top in ("flagsim", "tests", "benchmarks", "experiments"):
        for f in sorted((ROOT / top).rglob("*")):
            if f.suffix not in {".py", ".yaml"} or "runs" in f.parts or f.name == "test_docs.py":
                continue
            for page, section in pointer.findall(f.read_text()):
                section = " ".join(section.split())
                target = ROOT / page
                text = target.read_text() if target.exists() else ""
                leads = re.findall(r"^#+ (.+)$|\*\*([^*]+?)\.?\*\*", text, re.M)
                if not any(x.startswith(section) for pair in leads for x in pair if x):
                    missing.append(f'{f.relative_to(ROOT)}: {page}, "{section}"')
    assert not missing, "\n".join(missing)


def test_every_link_between_pages_resolves():
    pages = [*_pages(), ROOT / "CHANGELOG.md", ROOT / "experiments" / "README.md"]
    broken = []
    for page in pages:
        for link in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", page.read_text()):
            if not link.startswith("http") and not (page.parent / link).exists():
                broken.append(f"{page.relative_to(ROOT)}: {link}")
    assert not broken, broken


def test_ci_runs_exactly_the_readmes_set_up_and_test_command():
    """.ci/run's commands are the README's first code block under "Install and test", and
    the README names the command of the slow checks, which pyproject.toml's addopts leave
    out of the default run."""
    import tomllib

    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Install and test", 1)[1]
    block = re.search(r"```bash\n(.*?)```", section, re.S)[1]
    commands = [line for line in block.splitlines() if line.strip()]
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    ran = [line for line in ci if line.startswith("python ")]
    assert ran == commands
    assert "python -m pytest -m slow" in section
    pytest_ini = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]
    assert "-m 'not slow'" in pytest_ini["ini_options"]["addopts"]
