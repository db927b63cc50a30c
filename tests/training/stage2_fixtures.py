"""Small fixture low-level policies and configs for the Stage 2/3 and baseline tests."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import torch

from hb_drake.config import load_config

from hb_drake.models import JOINT_NAMES, robot_table
from hb_drake.policies.checkpoint import save_policy_checkpoint
from hb_drake.policies.observation_terms import obs_names
from training.env import load_env_config
from training.tasks.stage1 import CONTEXT_GROUPS, action_scale_rad

# z_0..z_3 drive the right shoulder pitch/roll, elbow and wrist pitch (raw action = 4 z): a
# low level whose racket position the planner can steer, everything else at the home posture.
ARM = {0: "right_shoulder_pitch_joint", 1: "right_shoulder_roll_joint", 2: "right_elbow_joint",
       3: "right_wrist_pitch_joint"}  # fmt: skip
ARM_GAIN = 4.0


def arm_low_level(path: Path, gain: float = ARM_GAIN) -> Path:
    """A linear low_level.npz: raw action = gain * z on the ARM joints, 0 elsewhere."""
    names = [f"z/{i}" for i in range(8)] + obs_names(CONTEXT_GROUPS)
    n_in, hidden = len(names), 8
    w0 = np.zeros((hidden, n_in))
    w0[np.arange(8), np.arange(8)] = 1.0  # the hidden layer passes z through (identity act.)
    w1 = np.zeros((29, hidden))
    for k, joint in ARM.items():
        w1[JOINT_NAMES.index(joint), k] = gain
    arch = {"input_dim": n_in, "output_dim": 29, "hidden_dims": [hidden],
            "activation": "identity", "output_activation": "identity"}  # fmt: skip
    return save_policy_checkpoint(
        path, kind="low_level", network={"arch": arch, "state_dict": {
            "0.weight": w0, "0.bias": np.zeros(hidden), "2.weight": w1, "2.bias": np.zeros(29)}},
        obs_names=names, obs_mean=np.zeros(n_in), obs_std=np.ones(n_in),
        action_scale=action_scale_rad(0.25, 0.25), action_offset=robot_table().home_q_rad(),
        joint_names=JOINT_NAMES, policy_rate_hz=50.0, physics_rate_hz=1000.0,
        latent_dim=8)  # fmt: skip


SMALL_STAGE2 = {
    "networks": {"planner_hidden_dims": [64, 64], "critic_hidden_dims": [64, 64],
                 "init_noise_std": 0.5},
    "ppo": {"num_steps_per_env": 16, "num_learning_epochs": 4, "num_mini_batches": 2},
    "training": {"num_envs": 4, "iterations": 2, "save_interval": 1, "env_threads": 2},
}  # fmt: skip


def learning_setup():
    """(runtime config, env config) of the learning tests: the first serve comes at once (0-50
    ms after reset) with 0.9-1.0 s flights, so the shuttle reaches the robot before the fixture
    (which holds the home posture and sags) falls; episodes are 1.4 s."""
    model = load_config()
    model = dataclasses.replace(model, serve=dataclasses.replace(model.serve,
                                                                 flight_time_range_s=(0.9, 1.0)))
    env_cfg = load_env_config(overrides={"serves_enabled": True, "episode_length_s": 1.4,
                                         "first_serve_delay_range_s": [0.0, 0.05],
                                         "serve_draw_period_s": 0.0})  # fmt: skip
    return model, env_cfg


def latent_style_positives(env, z_star: np.ndarray, steps: int, noise: float,
                           seed: int) -> torch.Tensor:  # fmt: skip
    """(steps x num_envs, 8 + |s~|) (z, s~) pairs of a Stage 2 env driven by z = z* + noise
    (clipped to [-1, 1]): the latent-style positives of a skill that holds one arm pose."""
    rng = np.random.default_rng(seed)
    rows = []
    obs = env.get_observations()
    for _ in range(steps):
        z = np.clip(z_star + noise * rng.standard_normal((env.num_envs, 8)), -1.0, 1.0)
        z = z.astype(np.float32)
        rows.append(np.concatenate([z, obs["style"].numpy()], axis=1))
        obs, *_ = env.step(torch.as_tensor(z))
    return torch.as_tensor(np.concatenate(rows))
