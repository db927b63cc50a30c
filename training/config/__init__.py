"""Training configuration: YAML (``stage1.yaml``, ``stage2.yaml``, ``stage3.yaml``) -> frozen,
validated dataclasses (``stage<N>_schema``; the parts every stage shares: ``shared_schema``)."""

from __future__ import annotations

import importlib
from pathlib import Path

from hb_drake.config import TRAINING_SECTION
from hb_drake.config.loader import load_dataclass

STAGE1_DEFAULT_PATH = Path(__file__).with_name("stage1.yaml")
STAGE2_DEFAULT_PATH = Path(__file__).with_name("stage2.yaml")
STAGE3_DEFAULT_PATH = Path(__file__).with_name("stage3.yaml")
_DEFAULT_PATHS = {1: STAGE1_DEFAULT_PATH, 2: STAGE2_DEFAULT_PATH, 3: STAGE3_DEFAULT_PATH}


def load_stage_config(stage: int, path: str | Path | None = None, overrides: dict | None = None):
    """``stage<N>.yaml`` merged with the ``training.stage<N>`` section of an optional user file
    (the same file every command's ``--config`` takes) and overrides -> ``Stage<N>Config``.

    Raises:
        hb_drake.config.ConfigError: naming the file, key and allowed range of a bad value.
    """
    schema = importlib.import_module(f"training.config.stage{stage}_schema")
    return load_dataclass(getattr(schema, f"Stage{stage}Config"), _DEFAULT_PATHS[stage], path,
                          overrides, section=(TRAINING_SECTION, f"stage{stage}"))  # fmt: skip


def load_stage1_config(path: str | Path | None = None, overrides: dict | None = None):
    """``load_stage_config(1, ...)``: the Stage 1 (skill encoder + low level) configuration."""
    return load_stage_config(1, path, overrides)


def load_stage2_config(path: str | Path | None = None, overrides: dict | None = None):
    """``load_stage_config(2, ...)``: the Stage 2 (planner) configuration."""
    return load_stage_config(2, path, overrides)


def load_stage3_config(path: str | Path | None = None, overrides: dict | None = None):
    """``load_stage_config(3, ...)``: the Stage 3 (style) and AMP configuration."""
    return load_stage_config(3, path, overrides)


__all__ = ["STAGE1_DEFAULT_PATH", "STAGE2_DEFAULT_PATH", "STAGE3_DEFAULT_PATH",
           "load_stage_config", "load_stage1_config", "load_stage2_config",
           "load_stage3_config"]  # fmt: skip
