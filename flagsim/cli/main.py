"""The ``flagsim`` command: a Hydra app on the package's conf/config.yaml.

    flagsim scene=single t_end=0.01
    flagsim motor.rate=-100 discretization.ds=0.06

writes ``result.h5`` into the job's output directory (Hydra's ``runtime.output_dir``).
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import hydra
import numba
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, open_dict

from flagsim.config import CONF_DIR
from flagsim.config.build import ConfigError
from flagsim.config.schema import register
from flagsim.run import simulate
from flagsim.simulation.checkpoint import Checkpoint, checkpoint_path
from flagsim.simulation.guard import BlowupError

log = logging.getLogger("flagsim")
register()


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
def _app(cfg: DictConfig) -> None:
    hc = HydraConfig.get()
    out = Path(hc.runtime.output_dir) / cfg.output.file
    if hc.mode == RunMode.MULTIRUN:
        # Sweeps run one job per core: no progress bars, one Numba thread per job.
        with open_dict(cfg):
            cfg.output.progress = False if cfg.output.progress is None else cfg.output.progress
        numba.set_num_threads(1)
    try:
        ds = simulate(cfg, output=out)
    except (ConfigError, BlowupError) as e:
        log.error("%s", e)
        if isinstance(e, BlowupError):
            log.error("Partial result written to %s", out)
            ckpt = checkpoint_path(out)
            point = Checkpoint.load(ckpt) if ckpt.exists() else None
            dt = cfg.solver.dt if point is None or point.dt is None else point.dt
            t = 0.0 if point is None else point.step * dt
            if t > 0:  # a checkpoint past the start: go on from it
                command = go_on_command(hc.overrides.task, hc.runtime.output_dir, dt)
                log.error("Go on from its checkpoint (t = %g s) at half the step: %s", t, command)
        if hc.mode == RunMode.MULTIRUN:
            return  # one failed job must not stop the sweep; its result says complete = 0
        sys.exit(2 if isinstance(e, ConfigError) else 3)
    log.info("%d frames, t = %.4g s; wrote %s", ds.sizes["time"], float(ds.time[-1]), out)
    print(f"flagsim: wrote {out}")


def go_on_command(overrides: list[str], run_dir: str, dt: float) -> str:
    """The command that continues the run of ``overrides`` in ``run_dir``, blown up at the
    step ``dt`` (s), from its last checkpoint at half that step, into a job directory of its
    own beside it (restart.py: a branch may change solver.dt)."""
    dropped = ("solver.dt", "resume", "branch_from", "output.overwrite")
    kept = [o for o in overrides if o.split("=", 1)[0].lstrip("+~") not in dropped]
    half = f"{dt / 2:g}"
    into = f"{str(run_dir).rstrip('/')}_dt{half}"
    return " ".join(["flagsim", *kept, f"solver.dt={half}", f"branch_from={run_dir}",
                     f"hydra.run.dir={into}"])  # fmt: skip


def main() -> None:
    _app()


if __name__ == "__main__":
    main()
