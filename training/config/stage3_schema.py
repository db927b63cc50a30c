"""Stage 3 (latent-style discriminator) and AMP baseline configuration dataclasses.

Values live in ``stage3.yaml`` only; every field carries its allowed range.
"""

from __future__ import annotations

from dataclasses import dataclass

from hb_drake.config.fields import param
from training.config.stage1_schema import Training

ACTIVATIONS = ("elu", "relu", "tanh", "selu", "gelu", "swish")


@dataclass(frozen=True)
class Style:
    weight: float = param(0.0, 100.0, doc="w_style")
    positive_label: float = param(0.5, 1.0, doc="BCE target of the Stage 1 pairs")
    gradient_penalty: float = param(0.0, 1000.0)
    max_reward: float = param(0.1, 1000.0, doc="clamp of -log(1 - D)")
    hidden_dims: tuple[int, ...] = param(1, 4096)
    activation: str = param(choices=ACTIVATIONS)
    learning_rate: float = param(1e-7, 1.0)
    batch_size: int = param(1, 1_000_000)
    updates_per_iteration: int = param(0, 1000)
    buffer_size: int = param(1, 100_000_000)


@dataclass(frozen=True)
class Collect:
    pairs: int = param(1, 1_000_000_000, doc="(z, s~) pairs to collect")
    chunk_pairs: int = param(1, 100_000_000)
    num_envs: int = param(1, 1_000_000)
    policy: str = param(choices=("mean", "sample"))


@dataclass(frozen=True)
class Amp:
    weight: float = param(0.0, 100.0)
    gradient_penalty: float = param(0.0, 1000.0)
    hidden_dims: tuple[int, ...] = param(1, 4096)
    activation: str = param(choices=ACTIVATIONS)
    learning_rate: float = param(1e-7, 1.0)
    batch_size: int = param(1, 1_000_000)
    updates_per_iteration: int = param(0, 1000)
    buffer_size: int = param(1, 100_000_000)


@dataclass(frozen=True)
class Stage3Config:
    seed: int = param(0, 2**31 - 1)
    style: Style
    collect: Collect
    amp: Amp
    training: Training
