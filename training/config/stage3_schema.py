"""Stage 3 (latent-style discriminator) and AMP baseline configuration dataclasses.

Values live in ``stage3.yaml`` only; every field carries its allowed range.
"""

from __future__ import annotations

from dataclasses import dataclass

from hb_drake.config.fields import param
from training.config.shared_schema import DiscriminatorConfig, Training


@dataclass(frozen=True)
class Style(DiscriminatorConfig):
    """Stage 3's latent-style D(z, s~) (binary cross-entropy)."""

    positive_label: float = param(0.5, 1.0, doc="BCE target of the Stage 1 pairs")
    max_reward: float = param(0.1, 1000.0, doc="clamp of -log(1 - D)")


@dataclass(frozen=True)
class Collect:
    pairs: int = param(1, 1_000_000_000, doc="(z, s~) pairs to collect")
    chunk_pairs: int = param(1, 100_000_000)
    num_envs: int = param(1, 1_000_000)
    policy: str = param(choices=("mean", "sample"))


@dataclass(frozen=True)
class Amp(DiscriminatorConfig):
    """The AMP baseline's least-squares D(s, s') (Peng et al. 2021)."""


@dataclass(frozen=True)
class Stage3Config:
    seed: int = param(0, 2**31 - 1)
    style: Style
    collect: Collect
    amp: Amp
    training: Training
