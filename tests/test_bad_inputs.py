"""Bad input gets a clear error at start-up, naming what to change.

Each case is composed as the `flagsim` command composes it (`flagsim.config.compose`:
flagsim/conf/config.yaml and the overrides) and run for t_end = 0.
`python -m tests.test_bad_inputs` prints the table in docs/stability.md ("Bad input").
"""

import functools
import re
from pathlib import Path

import pytest
from hydra.errors import HydraException
from omegaconf.errors import OmegaConfBaseException

import flagsim
from flagsim.config import compose
from flagsim.config.build import ConfigError

# (what a user tried, overrides, a regex the error must match)
BAD = [
    ("a misspelt key", ["solver.dtt=1e-6"], r"dtt"),
    ("a key added that no run reads", ["+unknown.key=1"], r"Key 'unknown' not in 'Config'"),
    ("a solver key added that none has", ["+solver.order=2"], r"full_key: solver\.order"),
    ("a misspelt experiment", ["experiment=fig08"], r"'experiment/fig08'.*options.*\bfig8\b"),
    ("an unknown resolution", ["resolution=fine"], r"'resolution/fine'.*options.*\bmedium\b"),
    ("an unknown scene", ["scene=hex"], r"'scene/hex'.*options.*\bring\b"),
    ("an unknown solver preset", ["solver=rk4"], r"'solver/rk4'.*options.*\bimplicit\b"),
    ("an unknown polymorph preset", ["polymorph=cycles"], r"'polymorph/cycles'.*\bcycle\b"),
    ("a number that is not one", ["solver.dt=fast"], r"solver\.dt"),
    ("a negative length", ["flagellum.filament.length=-1"], r"filament\.length must be"),
    ("a hook longer than the filament", ["flagellum.hook.length=10"], r"shorter than"),
    ("an unknown form", ["flagellum.filament.form=curly2"], r"unknown form 'curly2'"),
    ("an unknown integrator", ["solver.integrator=rk4"], r"solver\.integrator: unknown"),
    ("an unknown layout", ["scene.layout=hex"], r"unknown layout 'hex'"),
    ("Euler past its limit", ["solver=euler", "solver.dt=1e-6"], r"limit .* forward Euler"),
    ("an implicit step past its limit", ["solver.dt=1e-3"], r"limit .* implicit stepper"),
    ("a blob as small as the spacing", ["solver=euler", "discretization.eps_over_ds=1"], r"eps"),
    ("a hook spacing of zero", ["discretization.hook_ds=0"], r"hook_ds must be a positive"),
    ("implicit blocks of one node", ["solver.block=1"], r"solver\.block must be"),
    ("implicit clusters of no block", ["solver.merge=0"], r"solver\.merge must be"),
    ("a step control held for -1 substeps", ["solver.implicit.hold=-1"], r"implicit\.hold must be"),
    ("contact held past twice D_m", ["solver.operator.contact_hold=3"], r"contact_hold must be"),
    ("an unknown backend", ["solver.backend=gpu"], r"solver\.backend: 'gpu'"),
    ("a flux disk of negative radius", ["output.flux.radii=[1.0,-2.0]"], r"flux\.radii must"),
    ("a bundle that must hold for -1 s", ["stop.bundled_for=-1"], r"stop\.bundled_for must"),
    ("a cell body of negative radius", ["motor.body_radius=-0.5"], r"body_radius must be"),
    (
        "a cell body smaller than the blob",
        ["discretization.ds=0.1", "discretization.eps_over_ds=8", "motor.body_radius=0.5"],
        r"body_radius \(0\.5 um\) is smaller than the blob \(eps = 0\.8 um\)",
    ),
    (
        "a cell body for an anchored motor",
        ["motor.body_radius=0.5", "motor.tether_reaction_on_fluid=false"],
        r"tether_reaction_on_fluid=false keeps it out",
    ),
    (
        "a cell body behind motors facing opposite ways",
        [
            "scene.layout=list",
            "motor.body_radius=0.5",
            "+scene.flagella=[{position:[0,0,0],axis:[0,0,1]},{position:[3,0,0],axis:[0,0,-1]}]",
        ],
        r"axes cancel",
    ),
    (
        "a motor off the swimmer's body",
        ["experiment=swimmer", "scene.layout=single"],
        r"flagellum 0 \(scene\.layout = single\)\.position .* 1 um inside the body surface",
    ),
    (
        "a flagellum starting inside the cell's body",
        ["experiment=ecoli", "body.tilt=89"],
        r"flagellum 2's points\[\d+\] .* inside the cell body",
    ),
    (
        "a swimmer's body smaller than the blob",
        ["experiment=swimmer", "body.radius=0.1"],
        r"body: the body's narrowest radius \(0\.1 um.*\(eps = 0\.105",
    ),
    (
        "a motor torque beside its rate",
        ["motor.torque=1000"],
        r"motor\.torque \(1000\.0 pN nm\) and motor\.rate \(100\.0 Hz\) are both set",
    ),
    ("a body of an unknown shape", ["body.shape=cube"], r"body\.shape: unknown shape 'cube'"),
    (
        "a body wider than long",
        ["body.shape=spheroid", "body.width=3"],
        r"body\.width \(3\.0 um\) must not exceed body\.length",
    ),
    ("flagella overlapping at the start", ["scene=ring", "scene.radius=0.01"], r"overlap"),
    ("two flagella 0.05 um apart", ["scene=parallel", "scene.separation=0.05"], r"overlap"),
    (
        "a form with a typo and bad values",
        ["+polymorph.forms.x={radus:0.2,handedness:2}", "flagellum.filament.form=x"],
        r"unknown key 'radus'",
    ),
    (
        "a polymorph schedule on a straight rest form",
        [
            "+polymorph.forms.s={radius:0,handedness:-1}",
            "flagellum.filament.form=s",
            "polymorph=cycle",
        ],
        r"straight",
    ),
    (
        "a cycling flagellum that is not there",
        ["scene=ring", "scene.n=2", "polymorph=cycle", "polymorph.flagella=[5]"],
        r"index 5 is not one of the 2",
    ),
]


@functools.cache
def error_of(overrides: tuple[str, ...]) -> str:
    """The message a run with these overrides stops with ('' if it runs), the composed
    config handed over as the command hands it."""
    try:
        flagsim.simulate(compose([*overrides, "t_end=0"]))
    except (ConfigError, HydraException, OmegaConfBaseException) as e:
        cause = f"\n{e.__cause__}" if e.__cause__ is not None else ""  # Hydra's reason
        return f"{e}{cause}"
    return ""


@pytest.mark.parametrize("what, overrides, expected", BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_refused_with_a_clear_message(what, overrides, expected):
    message = error_of(tuple(overrides))
    assert message, f"{what}: ran without an error"
    assert re.search(expected, message, re.S), message


def table() -> str:
    """The table of docs/stability.md, "Bad input": each case's first lines of error."""
    rows = ["| input | overrides | error (first lines) |", "|---|---|---|"]
    for what, overrides, _ in BAD:
        # a list Hydra prints a line each (valid options) on the line that names it
        message = re.sub(
            r":?\n\t", lambda m: ": " if m[0][0] == ":" else ", ", error_of(tuple(overrides))
        )
        message = message.split("\nConfig search path")[0]  # where this checkout is
        lines = [x.strip(" -") for x in message.splitlines() if x.strip()]
        said = " / ".join(lines[:3]).replace("|", "/")
        rows.append(f"| {what} | `{' '.join(overrides)}` | {said[:200]}{'…' * (len(said) > 200)} |")
    return "\n".join(rows) + "\n"


def test_the_bad_input_table_of_the_docs_is_what_the_cases_say():
    page = (Path(__file__).resolve().parents[1] / "docs" / "stability.md").read_text()
    assert table() in page, "docs/stability.md: python -m tests.test_bad_inputs > table"


def test_a_form_of_ones_own_is_still_added_with_plus():
    """+polymorph.forms.NAME={...} adds to a mapping the schema leaves open."""
    form = "+polymorph.forms.s={pitch:1000,radius:0.0001,handedness:-1}"
    assert error_of((form, "flagellum.filament.form=s", "discretization.ds=0.1")) == ""


if __name__ == "__main__":
    print(table(), end="")
