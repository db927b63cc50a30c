"""Configuration dataclasses and field parsers every training stage shares: rsl-rl-lib's PPO
hyperparameters, the run length, the actor's observation noise, the network activations, the
self-collision pair entries and the discriminator's knobs (Stage 3's style D and AMP's D).

Values live in the stage YAML files only; every field carries its allowed range.
"""

from __future__ import annotations

from dataclasses import dataclass

from hb_drake.config.fields import param

ACTIVATIONS = ("elu", "relu", "tanh", "selu", "gelu", "swish")


@dataclass(frozen=True)
class ObservationNoise:
    """Gaussian noise (std, in each group's units) on the actor's robot-context observation,
    drawn from each world's generator; the critic sees clean values."""

    base_lin_vel_B: float = param(0.0, 10.0, unit="m/s")
    base_ang_vel_B: float = param(0.0, 10.0, unit="rad/s")
    projected_gravity_B: float = param(0.0, 1.0)
    joint_pos_rel: float = param(0.0, 1.0, unit="rad")
    joint_vel: float = param(0.0, 10.0, unit="rad/s")


@dataclass(frozen=True)
class Ppo:
    """rsl-rl-lib PPO hyperparameters (passed through as its ``algorithm`` config)."""

    num_steps_per_env: int = param(1, 10000)
    num_learning_epochs: int = param(1, 100)
    num_mini_batches: int = param(1, 1024)
    learning_rate: float = param(1e-7, 1.0)
    schedule: str = param(choices=("adaptive", "fixed"))
    desired_kl: float = param(1e-5, 1.0)
    clip_param: float = param(0.01, 1.0)
    gamma: float = param(0.0, 1.0)
    lam: float = param(0.0, 1.0)
    entropy_coef: float = param(0.0, 1.0)
    value_loss_coef: float = param(0.0, 100.0)
    max_grad_norm: float = param(0.01, 100.0)


@dataclass(frozen=True)
class Training:
    num_envs: int = param(1, 1_000_000)
    iterations: int = param(1, 10_000_000)
    save_interval: int = param(1, 100_000, doc="iterations between checkpoints")
    env_threads: int = param(0, 1024, doc="rollout threads; 0 = one per CPU core")


@dataclass(frozen=True)
class DiscriminatorConfig:
    """A discriminator style reward (``training.algorithms.adversarial_ppo``)."""

    weight: float = param(0.0, 100.0, doc="w_style: r_total = r_task + w_style r_style")
    reward_normalization: bool = param(
        doc="add w_style (r_style - mean) / std over each rollout instead of w_style r_style")
    gradient_penalty: float = param(0.0, 1000.0)
    hidden_dims: tuple[int, ...] = param(1, 4096)
    activation: str = param(choices=ACTIVATIONS)
    learning_rate: float = param(1e-7, 1.0)
    batch_size: int = param(1, 1_000_000)
    updates_per_iteration: int = param(0, 1000)
    buffer_size: int = param(1, 100_000_000)


def collision_pairs(entries: tuple[str, ...]) -> list[tuple[str, str, float]]:
    """'body_a|body_b|min_distance_m' entries -> (body_a, body_b, min_distance_m).

    Raises:
        ValueError: an entry that is not three '|'-separated fields, or a distance that is not
            a number in (0, 1) m.
    """
    out = []
    for entry in entries:
        parts = entry.split("|")
        if len(parts) != 3:
            raise ValueError(f"self_collision_pairs: {entry!r} is not 'body_a|body_b|dist_m'")
        try:
            d = float(parts[2])
        except ValueError:
            raise ValueError(f"self_collision_pairs: {entry!r}: distance is not a number")
        if not 0.0 < d < 1.0:
            raise ValueError(f"self_collision_pairs: {entry!r}: distance must be in (0, 1) m")
        out.append((parts[0], parts[1], d))
    return out
