"""Write the reference pages from the code that defines what they describe.

    python docs/reference/generate.py            # write docs/reference/config.md, output.md
    python docs/reference/generate.py --check    # exit 1 where a page differs (tests/test_docs.py)

config.md: every key of flagsim/config/schema.py with its type, its default there and under
the ``flagsim`` command (flagsim/conf/config.yaml's defaults: the resolution and solver
presets), and the schema's own comment for it; then every option of the flagsim/conf/
groups and what it sets.
output.md: every coordinate of a result (FrameSpec.coords) and every variable it may
record as flagsim.simulation.diagnostics.OUTPUTS declares it (dimensions, type, units,
meaning, how it is computed and taken in time, when it is recorded), and the result's
attributes (flagsim.run.run_attrs, FrameSpec.attrs, flagsim.simulation.output.run_status).
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import io
import sys
import tokenize
import types
import typing
from pathlib import Path

import yaml
from omegaconf import MISSING, OmegaConf

from flagsim.config import CONF_DIR, compose, schema
from flagsim.config.build import build_scene_from, flux_disk, to_config
from flagsim.config.solver import stepper_from
from flagsim.dynamics.implicit import REMEDY_CAUSES
from flagsim.dynamics.integrators import INTEGRATORS, make_stepper
from flagsim.run import run_attrs
from flagsim.simulation.diagnostics import OUTPUTS, FrameSpec, stepper_counts
from flagsim.simulation.output import run_status

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
GROUPS = ("scene", "flagellum", "motor", "polymorph", "fluid", "resolution", "solver", "output")
HEADER = "<!-- Written by python docs/reference/generate.py: edit the code it reads, not this. -->"


# -- config keys ---------------------------------------------------------------------------


def schema_comments() -> dict[tuple[str, str], str]:
    """(dataclass, field) -> the schema's comment for it: the comment lines just above the
    field and the comment on its line, in that order; (dataclass, "") -> its docstring.  A
    section mirrored from a stepper's settings (``mirrors``) takes its comments from there."""
    out = source_comments(Path(schema.__file__))
    for made in vars(schema).values():
        cls = getattr(made, "mirrors", None)
        if isinstance(made, type) and cls is not None:
            theirs = source_comments(Path(inspect.getsourcefile(cls)))
            out |= {
                (made.__name__, f): c for (owner, f), c in theirs.items() if owner == cls.__name__
            }
    return out


def source_comments(path: Path) -> dict[tuple[str, str], str]:
    """(class, field) -> the comments of a field of each class in the module at ``path``."""
    source = path.read_text()
    comments = {
        tok.start[0]: tok.string.lstrip("#").strip()
        for tok in tokenize.generate_tokens(io.StringIO(source).readline)
        if tok.type == tokenize.COMMENT
    }
    lines = source.splitlines()
    out = {}
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.ClassDef):
            continue
        out[node.name, ""] = " ".join((ast.get_docstring(node) or "").split())
        for stmt in node.body:
            if not (isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name)):
                continue
            above, k = [], stmt.lineno - 1
            while k >= 1 and lines[k - 1].strip().startswith("#"):
                above.insert(0, comments[k])
                k -= 1
            span = range(stmt.lineno, stmt.end_lineno + 1)
            trailing = [comments[n] for n in span if n in comments]
            out[node.name, stmt.target.id] = " ".join(above + trailing)
    return out


def _type_name(tp) -> str:
    if isinstance(tp, str):
        return tp
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        return " \\| ".join(_type_name(a) for a in typing.get_args(tp))
    if origin is not None:
        args = ", ".join(_type_name(a) for a in typing.get_args(tp))
        return f"{origin.__name__}[{args}]"
    return "null" if tp is type(None) else getattr(tp, "__name__", str(tp))


def _show(value) -> str:
    if value is MISSING or value == "???":
        return "required"
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_show(v)}" for k, v in value.items()) + "}"
    return str(value)


def _keys(cls, prefix: str, comments: dict) -> list[tuple[str, str, str, str]]:
    """(key, type, schema default, comment) of every leaf field of ``cls``, depth first."""
    hints = typing.get_type_hints(cls)
    instance = cls() if all(_has_default(f) for f in dataclasses.fields(cls)) else None
    rows = []
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        key = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(tp):
            about = comments.get((tp.__name__, ""), "")
            rows.append((key, "section", "", about))
            rows += _keys(tp, key + ".", comments)
            continue
        item = typing.get_args(tp)[0] if typing.get_origin(tp) is list else None
        default = getattr(instance, f.name) if instance is not None else f.default
        about = [comments.get((cls.__name__, f.name), "")]
        if dataclasses.is_dataclass(item):
            about.append(comments.get((item.__name__, ""), ""))
        rows.append((key, _type_name(tp), _show(default), " ".join(a for a in about if a)))
        if dataclasses.is_dataclass(item):
            rows += _keys(item, key + "[i].", comments)
    return rows


def _has_default(f: dataclasses.Field) -> bool:
    return f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING


def command_defaults() -> dict:
    """The config the ``flagsim`` command runs with no overrides (flagsim/conf/config.yaml)."""
    return OmegaConf.to_container(compose(), resolve=True)


def _lookup(tree: dict, key: str):
    for part in key.split("."):
        if "[i]" in part or not isinstance(tree, dict) or part not in tree:
            return None
        tree = tree[part]
    return tree


def config_page() -> str:
    comments = schema_comments()
    flagsim = command_defaults()
    rows = _keys(schema.Config, "", comments)
    sections: dict[str, list[str]] = {}
    about: dict[str, str] = {}
    for key, tp, default, comment in rows:
        top = key.split(".")[0] if "." in key else "(top level)"
        if tp == "section":
            if comment and "." not in key:
                about[key] = comment
            elif comment:
                sections.setdefault(top, []).append(f"| `{key}.*` | | | | {_escape(comment)} |")
            continue
        command = _lookup(flagsim, key)
        shown = _show(command) if command is not None or "[i]" not in key else default
        cell = "" if shown == default or "[i]" in key else shown
        sections.setdefault(top, []).append(
            f"| `{key}` | {tp} | {default} | {cell} | {_escape(comment)} |"
        )
    out = [
        HEADER,
        "",
        "# Reference: configuration",
        "",
        "Every key `flagsim` and `flagsim.simulate` accept, from `flagsim/config/schema.py`:",
        "its type, its default there (what `flagsim.simulate` uses), its default under the",
        "`flagsim` command where that differs (`flagsim/conf/config.yaml` composes the `paper`",
        "resolution and the `implicit` solver presets over the schema), and the schema's",
        "comment on it. Units: µm, s, g. A key not listed here, or a value of the wrong type,",
        "stops a run at start-up naming the key; each section of the schema checks its values",
        "further (its `problems()`). Set a key on the command line (`flagsim solver.dt=2.5e-6`)",
        "or in a dict",
        "(`flagsim.simulate({'solver': {'dt': 2.5e-6}})`); `flagsim --cfg job` prints the",
        "resolved config.",
        "",
    ]
    for top, lines in sections.items():
        out += [
            f"## `{top}`" if top != "(top level)" else "## Top level",
            "",
            *([about[top], ""] if top in about else []),
            "| key | type | default | `flagsim` default | meaning |",
            "|---|---|---|---|---|",
            *lines,
            "",
        ]
    out += presets()
    return "\n".join(out).rstrip() + "\n"


def _escape(text: str) -> str:
    return text.replace("|", "\\|")


def _flat(tree, prefix: str = "") -> list[str]:
    if isinstance(tree, dict):
        return [x for k, v in tree.items() for x in _flat(v, f"{prefix}{k}.")]
    return [f"{prefix[:-1]}={_show(tree)}"]


def _about(path: Path) -> str:
    """A YAML file's leading comment, without Hydra's package line."""
    lines = []
    for line in path.read_text().splitlines():
        if not line.startswith("#"):
            break
        text = line.lstrip("#").strip()
        if not text.startswith("@package"):
            lines.append(text)
    return " ".join(lines)


def _parent(entry) -> str:
    """A defaults-list entry: 'fig12', or 'scene: central' for an override."""
    if isinstance(entry, dict):
        return ", ".join(f"{k.removeprefix('override /')}: {v}" for k, v in entry.items())
    return str(entry)


def presets() -> list[str]:
    """Every option of the flagsim/conf/ groups and of experiment=, with what it sets."""
    out = [
        "## Presets",
        "",
        "Config groups in `flagsim/conf/` (`flagsim GROUP=OPTION`; the default option first),",
        "and the experiments (`flagsim experiment=NAME`, `flagsim/conf/experiment/NAME.yaml`;",
        "`-m` runs its sweep).",
        "",
        "| group | option | sets | about |",
        "|---|---|---|---|",
    ]
    defaults = {
        next(iter(d)).split("/")[-1]: d[next(iter(d))]
        for d in yaml.safe_load((CONF_DIR / "config.yaml").read_text())["defaults"]
        if isinstance(d, dict)
    }
    for group in (*GROUPS, "experiment", "hydra/launcher"):
        folder = CONF_DIR / group
        files = sorted(folder.glob("*.yaml"), key=lambda p: (p.stem != defaults.get(group), p.stem))
        for path in files:
            data = yaml.safe_load(path.read_text()) or {}
            sweep = (data.pop("hydra", None) or {}).get("sweeper", {}).get("params", {})
            parents = [_parent(d) for d in data.pop("defaults", []) if d != "_self_"]
            sets = _flat(data)
            if parents:
                sets.insert(0, "defaults: " + ", ".join(parents))
            if sweep:
                sets.append("sweep: " + "; ".join(f"{k}={v}" for k, v in sweep.items()))
            cells = "<br>".join(f"`{_escape(s)}`" for s in sets) or "–"
            out.append(f"| {group} | `{path.stem}` | {cells} | {_escape(_about(path))} |")
    return out


# -- output variables ----------------------------------------------------------------------

ATTRIBUTES = {
    "config": "the resolved config, YAML (a resume or branch compares against it)",
    "git_revision": "the source tree's git revision, -dirty if modified, or unknown",
    "flagsim_version": "flagsim's version",
    "eps_um": "the blob eps, um",
    "ds_um": "the filament's point spacing, um",
    "hook_ds_um": "the hook's point spacing, um",
    "dt_s": "the configured time step, s (a branch's own; see retried_dt_s)",
    "motor_convention": "the sign of a motor rate",
    "backend": "where the Stokes sums ran: cpu or cuda",
    "flux_sample_interval_s": "s between the samples of flux_mean (with flux_mean)",
    "flux_disk_center_um": "the flux disk's centre, um",
    "flux_disk_normal": "the flux disk's normal (flux > 0 along it)",
    "flux_disk_radius_um": "the flux disk's radius, um",
    "n_points": "points per flagellum",
    "n_hook_segments": "hook segments per flagellum",
    "steps_done": "steps of dt taken (resumes included)",
    "t_reached_s": "simulated time reached, s",
    "complete": "1 if the run reached t_end, 0 if it stopped before",
    "substeps_accepted": "substeps taken (adaptive and implicit steppers)",
    "substeps_rejected": "substeps rejected and retried (adaptive and implicit steppers)",
    "factorizations": "factorizations of the implicit matrix",
    **{
        f"remedies_{cause}": f"times the implicit step control stepped in for {cause}"
        for cause in REMEDY_CAUSES
    },
    "stop_reason": "why the run stopped early: bundled, hook folded, blew up (absent: it did not)",
    "branched_from": "the run this one branched from (branch_from)",
    "branched_at_s": "the time of that run's checkpoint it started from, s",
    "branched_dt_s": "that run's step, where the branch steps differently, s",
    "retried_at_s": "the times of the checkpoints a failed run went back to (solver.retries), s",
    "retried_dt_s": "the step it went on at from each of those times, s",
}


def _spec(overrides: dict) -> tuple[FrameSpec, object, object]:
    cfg = {"discretization": {"ds": 0.3}, "flagellum": {"filament": {"length": 3.0}}}
    config = to_config(OmegaConf.merge(cfg, overrides))
    scene = build_scene_from(config)
    sv = config.solver
    stepper = stepper_from(sv, scene.eps, sv.dt)
    f = config.output.flux
    average = None if f.average_every is None else (1, f.average_every)
    disk = flux_disk(config, scene)
    spec = FrameSpec(scene, disk, config.output.triads, stepper, f.radii, average)
    return spec, config, scene


# a config whose results record every coordinate there is
EVERYTHING = {"scene": {"layout": "parallel"}, "output": {"flux": {"radii": [2.0]}}}


def result_attributes() -> list[str]:
    """The names of every attribute a result may carry, from the code that writes them."""
    spec, config, scene = _spec({"output": {"flux": {"radii": [2.0]}}})
    stepper = make_stepper("implicit", 0.1, 1e-4, 5e-6)
    sim = types.SimpleNamespace(step=0, n_steps=1, t=0.0, stepper=stepper, stop_reason="x")
    names = [*run_attrs(config, scene, config.solver.dt), "backend", *spec.attrs()]
    restarts = ["branched_from", "branched_at_s", "branched_dt_s", "retried_at_s", "retried_dt_s"]
    return [*dict.fromkeys(names + list(run_status(sim))), *restarts]


def output_page() -> str:
    coords = _spec(EVERYTHING)[0].coords()
    out = [
        HEADER,
        "",
        "# Reference: output",
        "",
        'A run writes `result.h5` (netCDF4/HDF5; `xr.open_dataset(path, engine="h5netcdf")`)',
        "into its job directory, with `result.ckpt.npz` (the checkpoint a resume starts from)",
        "and `flagsim.log`. Every frame (`output.every`) appends one entry along `time` to each",
        "variable below; per-flagellum arrays are padded to the longest flagellum with NaN",
        "(integers: -1). The declarations are `flagsim.simulation.diagnostics.OUTPUTS`, which",
        "the writer reads too.",
        "",
        "## Coordinates",
        "",
        "| name | dimensions | units | meaning |",
        "|---|---|---|---|",
        "| `time` | (time) | s | simulated time |",
    ]
    for name, (dims, values, attrs) in coords.items():
        meaning = attrs.get("long_name") or (
            ", ".join(map(str, values)) if values.dtype == object else "index, from 0"
        )
        out.append(
            f"| `{name}` | ({', '.join(dims)}) | {attrs.get('units', '–')} | {_escape(meaning)} |"
        )
    out += [
        "",
        "## Variables",
        "",
        "| name | dimensions | type | units | meaning | computed | in time | recorded |",
        "|---|---|---|---|---|---|---|---|",
    ]
    counting = {}  # stepper attribute -> the integrators whose steppers keep it
    for integrator in INTEGRATORS:
        for key in stepper_counts(make_stepper(integrator, 0.1, 1e-4, 5e-6)):
            counting.setdefault(key, []).append(integrator)
    for o in OUTPUTS:
        when = o.recorded
        if o.counter is not None:
            when = "solver.integrator=" + " or ".join(counting[o.counter])
        cells = (o.long_name, o.method, o.time, when)
        out.append(
            f"| `{o.name}` | (time{''.join(', ' + d for d in o.dims)}) | {o.dtype} | "
            f"{o.units or '–'} | " + " | ".join(_escape(c) for c in cells) + " |"
        )
    out += ["", "## Attributes", "", "| name | meaning |", "|---|---|"]
    out += [f"| `{name}` | {_escape(ATTRIBUTES[name])} |" for name in result_attributes()]
    return "\n".join(out) + "\n"


PAGES = {"config.md": config_page, "output.md": output_page}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--check", action="store_true", help="compare, do not write")
    a = p.parse_args(argv)
    stale = [name for name, page in PAGES.items() if _read(HERE / name) != page()]
    if a.check:
        if stale:
            sys.exit(f"out of date: {', '.join(stale)} (python docs/reference/generate.py)")
        return
    for name in stale:
        (HERE / name).write_text(PAGES[name]())
        print(f"wrote docs/reference/{name}")


def _read(path: Path) -> str:
    return path.read_text() if path.exists() else ""


if __name__ == "__main__":
    main()
