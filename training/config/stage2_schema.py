"""Stage 2 (planner over the frozen low-level policy, PPO) configuration dataclasses.

Values live in ``stage2.yaml`` only; every field carries its allowed range. The PPO, training
and observation-noise sections are ``shared_schema``'s (one definition for every stage).
"""

from __future__ import annotations

from dataclasses import dataclass

from hb_drake.config.fields import param
from training.config.shared_schema import (ACTIVATIONS, ObservationNoise, Ppo, Training,
                                           collision_pairs)  # fmt: skip

PRE_CONTACT_TERMS = ("lateral_alignment", "racket_distance", "racket_direction")
IMPACT_TERMS = ("racket_speed", "face_alignment")
POST_CONTACT_TERMS = ("toward_opponent", "clears_net", "lands_in")
JUMP_TERMS = ("elevated_contact", "upward_motion", "aerial_strike", "needless_jump")
REG_TERMS = ("upright", "base_height", "prolonged_contact", "action_rate", "joint_limits",
             "self_collision", "rapid_stepping")  # fmt: skip
GROUPS = {"pre_contact": PRE_CONTACT_TERMS, "impact": IMPACT_TERMS,
          "post_contact": POST_CONTACT_TERMS, "jump": JUMP_TERMS}  # fmt: skip


@dataclass(frozen=True)
class Term:
    """A reward term's weight and its scale (sigma: the term's own unit, see stage2.yaml)."""

    weight: float = param(0.0, 1000.0)
    sigma: float = param(1e-6, 1e4)


@dataclass(frozen=True)
class PreContact:
    lateral_alignment: Term
    lateral_offset_m: float = param(-2.0, 2.0, unit="m")
    racket_distance: Term
    racket_direction: Term
    direction_radius_m: float = param(0.01, 10.0, unit="m")


@dataclass(frozen=True)
class Impact:
    racket_speed: Term
    face_alignment: Term


@dataclass(frozen=True)
class PostContact:
    toward_opponent: Term
    clears_net: Term
    lands_in: Term


@dataclass(frozen=True)
class Jump:
    elevated_contact: Term
    contact_height_ref_m: float = param(0.0, 4.0, unit="m")
    upward_motion: Term
    aerial_strike: Term
    needless_jump: Term


@dataclass(frozen=True)
class Regularization:
    """Penalty weights (r = -sum w_k p_k) and the penalties' parameters."""

    upright: float = param(0.0, 1000.0)
    base_height: float = param(0.0, 1000.0)
    base_height_nominal_m: float = param(0.2, 1.5, unit="m")
    prolonged_contact: float = param(0.0, 1000.0)
    action_rate: float = param(0.0, 1000.0)
    joint_limits: float = param(0.0, 1000.0)
    self_collision: float = param(0.0, 1000.0)
    rapid_stepping: float = param(0.0, 1000.0)
    joint_limit_soft_fraction: float = param(0.1, 1.0)
    min_air_time_s: float = param(0.0, 2.0, unit="s")
    self_collision_pairs: tuple[str, ...] = param(
        doc="'body_a|body_b|min_distance_m' entries watched by the self-collision proxy")

    def pairs(self) -> list[tuple[str, str, float]]:
        return collision_pairs(self.self_collision_pairs)

    def validate(self) -> None:
        self.pairs()


@dataclass(frozen=True)
class Rewards:
    pre_contact: PreContact
    impact: Impact
    post_contact: PostContact
    jump: Jump
    regularization: Regularization
    alive: float = param(0.0, 100.0, doc="per policy step while not fallen")


@dataclass(frozen=True)
class Terminations:
    max_tilt_rad: float = param(0.1, 3.2, unit="rad", doc="pelvis tilt from upright")


@dataclass(frozen=True)
class TaskConfig:
    low_level: str = param(doc="Stage 1 run dir, model_*.pt, or export dir (low_level.npz)")
    mocap_dropout_probability: float = param(
        -1.0, 0.9, doc="per-frame dropout; negative: the runtime's mocap.dropout_probability")
    base_marker_baseline_m: float = param(0.01, 2.0, unit="m")
    obs_noise: ObservationNoise
    terminations: Terminations
    opponent_target_C_m: tuple[float, float, float] = param(-10.0, 10.0, unit="m")
    return_elevation_rad: float = param(-1.5, 1.5, unit="rad",
                                        doc="elevation of the feasible hitting direction")


@dataclass(frozen=True)
class Networks:
    planner_hidden_dims: tuple[int, ...] = param(1, 4096)
    critic_hidden_dims: tuple[int, ...] = param(1, 4096)
    activation: str = param(choices=ACTIVATIONS)
    init_noise_std: float = param(0.01, 5.0)
    obs_normalization: bool = param()


@dataclass(frozen=True)
class Stage2Config:
    seed: int = param(0, 2**31 - 1)
    task: TaskConfig
    rewards: Rewards
    networks: Networks
    ppo: Ppo
    training: Training
