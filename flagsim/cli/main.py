"""The ``flagsim`` command: a Hydra app on conf/config.yaml.

    flagsim scene=single t_end=0.01
    flagsim motor.rate=-100 discretization.ds=0.06

writes ``result.h5`` into the job's output directory (Hydra's ``runtime.output_dir``).
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from flagsim.config.build import ConfigError
from flagsim.config.schema import register
from flagsim.run import simulate
from flagsim.simulation.guard import BlowupError

log = logging.getLogger("flagsim")
register()
CONF = str(Path(__file__).resolve().parents[2] / "conf")  # the repository's conf/


@hydra.main(version_base="1.3", config_path=CONF, config_name="config")
def _app(cfg: DictConfig) -> None:
    out = Path(HydraConfig.get().runtime.output_dir) / cfg.output.file
    try:
        ds = simulate(cfg, output=out)
    except ConfigError as e:
        log.error("%s", e)
        sys.exit(2)
    except BlowupError as e:
        log.error("%s\nPartial result written to %s", e, out)
        sys.exit(3)
    log.info("%d frames, t = %.4g s; wrote %s", ds.sizes["time"], float(ds.time[-1]), out)
    print(f"flagsim: wrote {out}")


def main() -> None:
    _app()


if __name__ == "__main__":
    main()
