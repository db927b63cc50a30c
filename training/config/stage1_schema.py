"""Stage 1 (skill encoder + low-level policy, PPO) configuration dataclasses.

Values live in ``stage1.yaml`` only; every field carries its allowed range. The PPO, training
and observation-noise sections are ``shared_schema``'s (one definition for every stage).
"""

from __future__ import annotations

from dataclasses import dataclass

from hb_drake.config.fields import param
from training.config.shared_schema import (ACTIVATIONS, ObservationNoise, Ppo, Training,
                                           collision_pairs)  # fmt: skip

TRACKING_TERMS = ("root_pos", "root_ori", "root_lin_vel", "joint_pos", "body_pos", "body_ori",
                  "body_lin_vel", "body_ang_vel")  # fmt: skip
TARGET_TERMS = ("racket_pos", "racket_vel", "racket_face")
REG_TERMS = ("action_rate", "joint_limits", "self_collision", "rapid_stepping")


@dataclass(frozen=True)
class KernelTerm:
    """A reward term exp(-err / sigma) with its weight; sigma in the term's error units."""

    weight: float = param(0.0, 100.0)
    sigma: float = param(1e-6, 1e4)


@dataclass(frozen=True)
class TrackingRewards:
    """Tracking terms (outside the hit window). Error units: m^2, rad^2, (m/s)^2, (rad/s)^2."""

    root_pos: KernelTerm
    root_ori: KernelTerm
    root_lin_vel: KernelTerm
    joint_pos: KernelTerm
    body_pos: KernelTerm
    body_ori: KernelTerm
    body_lin_vel: KernelTerm
    body_ang_vel: KernelTerm


@dataclass(frozen=True)
class TargetRewards:
    """Hit-target terms (inside the hit window)."""

    racket_pos: KernelTerm
    racket_vel: KernelTerm
    racket_face: KernelTerm


@dataclass(frozen=True)
class RegularizationRewards:
    """Penalty weights (r_reg = -sum w_k p_k) and the penalties' parameters."""

    scale: float = param(0.0, 100.0, doc="w_reg multiplying r_reg")
    action_rate: float = param(0.0, 100.0)
    joint_limits: float = param(0.0, 100.0)
    self_collision: float = param(0.0, 1000.0)
    rapid_stepping: float = param(0.0, 1000.0)
    joint_limit_soft_fraction: float = param(0.1, 1.0)
    min_air_time_s: float = param(0.0, 2.0, unit="s")
    self_collision_pairs: tuple[str, ...] = param(
        doc="'body_a|body_b|min_distance_m' entries watched by the self-collision proxy")

    def validate(self) -> None:
        self.pairs()

    def pairs(self) -> list[tuple[str, str, float]]:
        return collision_pairs(self.self_collision_pairs)


@dataclass(frozen=True)
class Rewards:
    tracking: TrackingRewards
    target: TargetRewards
    regularization: RegularizationRewards


@dataclass(frozen=True)
class Terminations:
    """Early termination: the robot fell (``robot.fall_pelvis_height_m`` of the runtime config)
    or left the reference."""

    max_anchor_height_error_m: float = param(0.01, 2.0, unit="m",
                                             doc="|z_pelvis - z_pelvis_ref|")
    max_body_pos_error_m: float = param(0.01, 5.0, unit="m",
                                        doc="worst tracked body, anchor-relative")
    max_tilt_rad: float = param(0.1, 3.2, unit="rad", doc="pelvis tilt from upright")


@dataclass(frozen=True)
class TaskConfig:
    """The Stage 1 task on the vectorized env."""

    dataset_dir: str = param(doc="clip directory; '' = the committed dataset")
    clips: tuple[str, ...] = param(doc="clip names to train on; empty = all clips")
    random_start_phase: bool = param(doc="start episodes at random clip frames")
    reference_lookahead_ticks: tuple[int, ...] = param(0, 200,
                                                       doc="future reference frames for z")
    anchor_body: str = param(doc="body the body terms are measured relative to")
    action_scale_factor: float = param(0.01, 2.0,
                                       doc="action scale = factor * effort / kp (per joint)")
    action_scale_min_rad: float = param(0.0, 2.0, unit="rad",
                                        doc="floor on the per-joint action scale")
    action_offset_pose: str = param(choices=("home", "clip_mean"),
                                    doc="pose action 0 commands: home posture or clip mean")
    target_scale: float = param(0.0, 4.0, doc="hit-target augmentation range scale")
    time_to_hit_horizon_s: float = param(0.1, 20.0, unit="s",
                                         doc="time-to-hit saturates here (no hit ahead)")
    terminations: Terminations
    obs_noise: ObservationNoise

    def validate(self) -> None:
        if not self.reference_lookahead_ticks:
            raise ValueError("reference_lookahead_ticks: at least one frame")


@dataclass(frozen=True)
class Networks:
    latent_dim: int = param(1, 64)
    encoder_hidden_dims: tuple[int, ...] = param(1, 4096)
    policy_hidden_dims: tuple[int, ...] = param(1, 4096)
    critic_hidden_dims: tuple[int, ...] = param(1, 4096)
    activation: str = param(choices=ACTIVATIONS)
    init_noise_std: float = param(0.01, 5.0)
    obs_normalization: bool = param()

    def validate(self) -> None:
        for name in ("encoder_hidden_dims", "policy_hidden_dims", "critic_hidden_dims"):
            if not getattr(self, name):
                raise ValueError(f"{name}: at least one hidden layer")


@dataclass(frozen=True)
class Stage1Config:
    seed: int = param(0, 2**31 - 1)
    task: TaskConfig
    rewards: Rewards
    networks: Networks
    ppo: Ppo
    training: Training
