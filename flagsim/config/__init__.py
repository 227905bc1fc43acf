"""Top layer: the typed configuration schema, the builder from config to model, and the
Hydra configs shipped with the package (``flagsim/conf/``).

:func:`compose` gives the config the ``flagsim`` command runs for a list of overrides; the
command itself (:mod:`flagsim.cli.main`), the tests and the benchmarks all read
:data:`CONF_DIR` through it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from omegaconf import DictConfig

# config.yaml and its groups (scene/, resolution/, experiment/, ...), package data
CONF_DIR = Path(__file__).resolve().parents[1] / "conf"


def compose(overrides: Sequence[str] = (), *, hydra: bool = False) -> DictConfig:
    """The config ``flagsim OVERRIDES...`` composes (``flagsim/conf/config.yaml``), as an
    OmegaConf tree; with ``hydra`` also its ``hydra`` node (a sweep's parameters)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    from flagsim.config.schema import register

    register()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return hydra_compose("config", overrides=list(overrides), return_hydra_config=hydra)
