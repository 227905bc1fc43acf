"""``flagsim-probe``: measure a run again at a saved state, or step on from it.

    flagsim-probe step-map RUN              # does a step amplify perturbations at RUN's state?
    flagsim-probe step-convergence RUN      # RUN's stepper at several steps from its state
    flagsim-probe refresh RUN               # RUN's loads between the implicit stepper's refreshes
    flagsim-probe flux-disks RUN            # the flux through disks of several sizes at RUN's state
    flagsim-probe flux-disks RUN --by-part  # ... split by motor / hook / filament / contact
    flagsim-probe lateral-flow RUN          # the flow beside RUN's first flagellum
    flagsim-probe rotation-resistance RUN   # RUN's shape turned rigidly, at several spacings
    flagsim-probe bundle-motion RUN         # how RUN's flagella move over a short span

RUN is a job directory (its .hydra/config.yaml gives the scene, its checkpoint the state;
``--state`` another .npz with X, D, t).  Prints the table of each probe of
:mod:`flagsim.analysis.probes` as Markdown.
"""

from __future__ import annotations

import argparse

from flagsim.analysis import probes
from flagsim.analysis.markdown import markdown
from flagsim.dynamics.steppers import BlowupError

RUN = "a job directory (its .hydra/config.yaml gives the scene)"
STATE = "an .npz with X, D, t (default: the run's checkpoint)"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="flagsim-probe", description=__doc__, formatter_class=argparse.RawTextHelpFormatter
    )
    sub = p.add_subparsers(dest="what", required=True)

    def probe(name: str, about: str, run_help: str = RUN) -> argparse.ArgumentParser:
        q = sub.add_parser(name, help=about)
        q.add_argument("run", help=run_help)
        q.add_argument("--state", help=STATE)
        return q

    sm = probe("step-map", "largest eigenvalues of the step map at a run's state")
    sm.add_argument("--dt", type=float, default=5e-6, help="the implicit stepper's step, s")
    sm.add_argument("--blocks", type=int, nargs="+", default=[8, 16])
    sc = probe(
        "step-convergence",
        "a run's stepper at several steps from a state: tip gaps",
        RUN + ", or a stored state with its overrides (tests/data/NAME.npz)",
    )
    sc.add_argument("--span", type=float, default=0.02, help="simulated time, s")
    sc.add_argument("--dts", type=float, nargs="+", default=[5e-6, 2.5e-6, 1.25e-6])
    sc.add_argument("--every", type=float, default=5e-3, help="output interval, s")
    sc.add_argument("--euler", action="store_true", help="also the paper's Euler, 1e-7 s")
    sc.add_argument(
        "--stepper",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="implicit stepper settings by name (of solver.implicit, solver.operator), "
        "e.g. wobble=1e-3 first_merge=16",
    )
    sc.add_argument(
        "--variants",
        nargs="*",
        default=[],
        metavar="KEY=VALUE[,KEY=VALUE]",
        help="run each step with each of these limits on top of --stepper, e.g. hold=100 "
        "hold=1000; one naming dt runs at that step only, e.g. turn_segments=true,dt=4e-5",
    )
    sc.add_argument("overrides", nargs="*", help="config changes, e.g. solver.refresh=100")
    rf = probe("refresh", "a run's flux between the implicit stepper's refreshes, against Euler")
    rf.add_argument("--span", type=float, default=1e-3, help="simulated time, s")
    rf.add_argument("--refreshes", type=int, nargs="+", default=[50, 10, 1])
    rf.add_argument(
        "--euler-dt", type=float, default=2.5e-8, help="forward Euler's step, s (converged)"
    )
    fd = probe("flux-disks", "flux through disks of several radii and heights at a run's state")
    fd.add_argument("--radii", type=float, nargs="+", default=[0.5, 1.0, 2.0, 3.0, 5.0])
    fd.add_argument(
        "--heights",
        type=float,
        nargs="+",
        default=[-4.0, -2.0, 0.0, 2.0],
        help="um along the normal from the run's disk (0: its own)",
    )
    fd.add_argument(
        "--by-part",
        action="store_true",
        help="the run's disk only, the flux split by motor / hook / filament / contact loads",
    )
    lf = probe("lateral-flow", "the flow beside a run's first flagellum, reaction and the rest")
    lf.add_argument("--radius", type=float, default=1.2, help="um from the motor axis")
    lf.add_argument("--heights", type=float, nargs="+", default=[0.06, 0.5, 1.0, 2.0, 4.0, 8.0])
    rr = probe(
        "rotation-resistance",
        "a run's shape turned rigidly: thrust, torque, flux at several filament spacings",
    )
    rr.add_argument("--spacings", type=float, nargs="+", default=[0.045, 0.03], help="um")
    bm = probe("bundle-motion", "how a run's flagella move: turn, non-rigid part, thrust, flux")
    bm.add_argument("--span", type=float, default=0.01, help="simulated time, s")
    bm.add_argument("--every", type=float, default=2.5e-4, help="sample interval, s")
    bm.add_argument("--skip", type=float, default=1e-3, help="first span left out, s")
    bm.add_argument("--samples", action="store_true", help="a row per sample")
    bm.add_argument("overrides", nargs="*", help="config changes, e.g. solver.dt=2.5e-6")
    return p


def _table(a: argparse.Namespace) -> str:
    if a.what == "step-map":
        return markdown(probes.step_map(a.run, a.state, a.dt, a.blocks))
    if a.what == "step-convergence":
        settings = dict(kv.split("=", 1) for kv in a.stepper)
        variants = [dict(kv.split("=", 1) for kv in v.split(",")) for v in a.variants] or [{}]
        return markdown(
            probes.step_convergence(
                a.run, a.state, a.span, a.dts, a.every, a.overrides, a.euler, settings, variants
            )
        )
    if a.what == "refresh":
        return markdown(probes.refresh(a.run, a.state, a.span, a.refreshes, a.euler_dt))
    if a.what == "flux-disks" and a.by_part:
        return markdown(probes.flux_parts(a.run, a.state, a.radii))
    if a.what == "flux-disks":
        return markdown(probes.flux_disks(a.run, a.state, a.radii, a.heights))
    if a.what == "lateral-flow":
        summary, rows = probes.lateral_flow(a.run, a.state, a.radius, a.heights)
        return "# " + ", ".join(f"{k} {v:.4g}" for k, v in summary.items()) + "\n" + markdown(rows)
    if a.what == "rotation-resistance":
        return markdown(probes.rotation_resistance(a.run, a.state, a.spacings))
    rows = probes.bundle_motion(a.run, a.state, a.span, a.every, a.skip, a.overrides, a.samples)
    return markdown(rows)


def main(argv: list[str] | None = None) -> None:
    p = _parser()
    a = p.parse_args(argv)
    try:
        print(_table(a))
    except ValueError as e:  # a span, interval or spacing that cannot be measured
        p.error(str(e))
    except BlowupError as e:  # the scene, stepped on with the probe's changes, blew up
        p.exit(1, f"flagsim-probe: the run blew up: {e}\n")


if __name__ == "__main__":
    main()
