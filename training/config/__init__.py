"""Training configuration: YAML (``stage1.yaml``) -> frozen, validated dataclasses."""

from __future__ import annotations

from pathlib import Path

from hb_drake.config import TRAINING_SECTION
from hb_drake.config.loader import load_dataclass

STAGE1_DEFAULT_PATH = Path(__file__).with_name("stage1.yaml")


def load_stage1_config(path: str | Path | None = None, overrides: dict | None = None):
    """``stage1.yaml`` merged with the ``training.stage1`` section of an optional user file (the
    same file every command's ``--config`` takes) and overrides -> ``Stage1Config``.

    Raises:
        hb_drake.config.ConfigError: naming the file, key and allowed range of a bad value.
    """
    from training.config.stage1_schema import Stage1Config

    return load_dataclass(Stage1Config, STAGE1_DEFAULT_PATH, path, overrides,
                          section=(TRAINING_SECTION, "stage1"))  # fmt: skip


__all__ = ["STAGE1_DEFAULT_PATH", "load_stage1_config"]

STAGE2_DEFAULT_PATH = Path(__file__).with_name("stage2.yaml")
STAGE3_DEFAULT_PATH = Path(__file__).with_name("stage3.yaml")


def load_stage2_config(path: str | Path | None = None, overrides: dict | None = None):
    """``stage2.yaml`` merged with the ``training.stage2`` section of an optional user file and
    overrides -> ``Stage2Config``."""
    from training.config.stage2_schema import Stage2Config

    return load_dataclass(Stage2Config, STAGE2_DEFAULT_PATH, path, overrides,
                          section=(TRAINING_SECTION, "stage2"))  # fmt: skip


def load_stage3_config(path: str | Path | None = None, overrides: dict | None = None):
    """``stage3.yaml`` merged with the ``training.stage3`` section of an optional user file and
    overrides -> ``Stage3Config``."""
    from training.config.stage3_schema import Stage3Config

    return load_dataclass(Stage3Config, STAGE3_DEFAULT_PATH, path, overrides,
                          section=(TRAINING_SECTION, "stage3"))  # fmt: skip


__all__ += ["STAGE2_DEFAULT_PATH", "STAGE3_DEFAULT_PATH", "load_stage2_config",
            "load_stage3_config"]  # fmt: skip
