"""Configuration: YAML files loaded into validated frozen dataclasses.

The section dataclasses live in ``hb_drake.config.schema`` (the court's in
``hb_drake.config.court``). The package is the bottom layer: it imports nothing else of
``hb_drake``, and every other layer reads its configuration from here.
"""

from __future__ import annotations

from pathlib import Path

from hb_drake.config.loader import ConfigError, load_dataclass, read_yaml

DEFAULT_CONFIG_PATH = Path(__file__).with_name("default.yaml")
# One user file configures everything: its top level is merged over default.yaml, and its
# ``training:`` section over training's own defaults (``training: {env: ..., stage1: ...}``,
# read by ``training.env.load_env_config`` and ``training.config.load_stage1_config``), so every
# command line takes the same ``--config FILE``.
TRAINING_SECTION = "training"


def load_config(path: str | Path | None = None, overrides: dict | None = None):
    """Load the runtime ``HbConfig``: ``default.yaml`` merged with ``path`` (its ``training:``
    section skipped) and ``overrides``.

    Raises:
        ConfigError: naming the file, the key and the allowed range of any bad value.
    """
    from hb_drake.config.schema import HbConfig

    return load_dataclass(HbConfig, DEFAULT_CONFIG_PATH, path, overrides,
                          exclude=(TRAINING_SECTION,))  # fmt: skip


__all__ = ["ConfigError", "DEFAULT_CONFIG_PATH", "TRAINING_SECTION", "load_config",
           "load_dataclass", "read_yaml"]  # fmt: skip
