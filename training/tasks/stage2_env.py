"""Building the Stage 2 environment: serving worlds, the planner task, the VecEnv."""

from __future__ import annotations

import os

from hb_drake.config import load_config
from training.config.stage2_schema import Stage2Config
from training.env import BatchedWorlds, TaskVecEnv, load_env_config
from training.tasks.stage2 import Stage2Task


def stage2_env_config(env_config_path=None):
    """``env.yaml`` (merged with ``env_config_path``'s ``training.env`` section), serves on."""
    return load_env_config(env_config_path, overrides={"serves_enabled": True})


def make_stage2_env(cfg: Stage2Config, *, num_envs: int, seed: int, low_level=None,
                    action_mode: str = "latent", action_scale=None, action_offset=None,
                    device: str = "cpu", backend: str = "cpu", threads: int = 0,
                    model_cfg=None, env_cfg=None, env_config_path=None,
                    stage: int | str = 2) -> TaskVecEnv:  # fmt: skip
    """The Stage 2 ``TaskVecEnv`` (also the baselines' and Stage 3's: same serves and reward)."""
    threads = threads or max(1, len(os.sched_getaffinity(0)))
    model_cfg = model_cfg if model_cfg is not None else load_config()
    worlds = BatchedWorlds(model_cfg, num_worlds=num_envs, seed=seed, backend=backend,
                           threads=threads, device=device if backend == "warp" else None,
                           env_cfg=env_cfg or stage2_env_config(env_config_path))
    task = Stage2Task(cfg, worlds, low_level, action_mode, action_scale, action_offset)
    return TaskVecEnv(worlds, task, device=device,
                      cfg={"stage": stage, "num_envs": num_envs, "action_mode": action_mode,
                           "low_level": getattr(low_level, "source", "")})  # fmt: skip
