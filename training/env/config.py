"""The env's configuration: ``env.yaml`` -> frozen, validated :class:`EnvConfig`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from hb_drake.config import TRAINING_SECTION, load_dataclass
from hb_drake.config.fields import param

DEFAULT_ENV_CONFIG_PATH = Path(__file__).with_name("env.yaml")


def _check_range(name: str, rng: tuple[float, float]) -> None:
    if rng[0] > rng[1]:
        raise ValueError(f"{name}: lower bound {rng[0]} exceeds upper bound {rng[1]}")


@dataclass(frozen=True)
class RandomizationConfig:
    """Per-world, per-episode domain randomization of the MuJoCo model (drawn at reset)."""

    enabled: bool = param()
    friction_scale_range: tuple[float, float] = param(0.1, 3.0)
    kp_scale_range: tuple[float, float] = param(0.1, 3.0)
    kd_scale_range: tuple[float, float] = param(0.1, 3.0)
    mass_scale_range: tuple[float, float] = param(0.5, 2.0)

    def validate(self) -> None:
        for name in ("friction_scale_range", "kp_scale_range", "kd_scale_range",
                     "mass_scale_range"):  # fmt: skip
            _check_range(name, getattr(self, name))


@dataclass(frozen=True)
class EnvConfig:
    """Episode length, serve schedule, sensed bodies, reset noise and randomization."""

    episode_length_s: float = param(0.1, 600.0, unit="s")
    serves_enabled: bool = param()
    first_serve_delay_range_s: tuple[float, float] = param(0.0, 60.0, unit="s")
    serve_draw_period_s: float = param(0.0, 5.0, unit="s", doc="serves are drawn in batches")
    tracked_bodies: tuple[str, ...] = param()
    foot_bodies: tuple[str, ...] = param()
    reset_joint_noise_rad: float = param(0.0, 0.5, unit="rad")
    randomization: RandomizationConfig = param()

    def validate(self) -> None:
        _check_range("first_serve_delay_range_s", self.first_serve_delay_range_s)
        if "racket" not in self.tracked_bodies:
            raise ValueError("tracked_bodies must include 'racket' (the swept contact reads it)")
        if self.tracked_bodies[0] != "pelvis":
            raise ValueError("tracked_bodies must start with 'pelvis' (the root accessors use it)")
        if len(set(self.tracked_bodies)) != len(self.tracked_bodies):
            raise ValueError("tracked_bodies has duplicates")


def load_env_config(path: str | Path | None = None, overrides: dict | None = None) -> EnvConfig:
    """``env.yaml`` merged with the ``training.env`` section of an optional user file (the same
    file every command's ``--config`` takes) and overrides (ConfigError on bad input)."""
    return load_dataclass(EnvConfig, DEFAULT_ENV_CONFIG_PATH, path, overrides,
                          section=(TRAINING_SECTION, "env"))  # fmt: skip
