"""One table per sweep, a row per job (``flagsim-collect`` writes it as CSV).

Each row holds the job's swept parameters (its Hydra overrides) and the metrics of
:func:`flagsim.analysis.metrics.summary`.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import xarray as xr
import yaml

from flagsim.analysis.metrics import BUNDLE_UM, MEET_UM, summary


def results_in(paths: list[Path], name: str = "result.h5") -> list[Path]:
    """Result files: the given files, and every ``name`` under the given directories."""
    found = []
    for p in paths:
        found += sorted(p.rglob(name), key=_job_order) if p.is_dir() else [p]
    return found


def _job_order(p: Path):
    return (len(p.parts), int(p.parent.name) if p.parent.name.isdigit() else p.parent.name)


def overrides_of(result: Path) -> dict:
    """The job's command-line overrides (Hydra's .hydra/overrides.yaml), as columns."""
    f = result.parent / ".hydra" / "overrides.yaml"
    if not f.exists():
        return {}
    out = {}
    for item in yaml.safe_load(f.read_text()) or []:
        key, _, value = str(item).partition("=")
        out[key.lstrip("+~")] = yaml.safe_load(value) if value else None
    return out


def collect(paths: list[Path], meet: float = MEET_UM, bundle: float = BUNDLE_UM) -> pd.DataFrame:
    """A row per result under ``paths`` (:func:`results_in`): its job directory, overrides
    and summary metrics (``meet``, ``bundle``: the distances, um, of a meeting and a bundle)."""
    rows = []
    for r in results_in(paths):
        with xr.open_dataset(r, engine="h5netcdf") as ds:
            rows.append({"job": str(r.parent), **overrides_of(r), **summary(ds, meet, bundle)})
    return pd.DataFrame(rows)
