"""Building the Stage 1 environment: worlds configured for the task, the task, the VecEnv."""

from __future__ import annotations

import os

from hb_drake.config import load_config
from training.config.stage1_schema import Stage1Config
from training.env import BatchedWorlds, TaskVecEnv, load_env_config
from training.motions.clip import MotionClip
from training.tasks.stage1 import Stage1Task


def stage1_env_config(cfg: Stage1Config, env_config_path=None):
    """``env.yaml`` (merged with ``env_config_path``'s ``training.env`` section) with no serves:
    Stage 1 hits virtual targets; the shuttle stays parked."""
    return load_env_config(env_config_path, overrides={"serves_enabled": False})


def make_stage1_env(cfg: Stage1Config, *, num_envs: int, seed: int, device: str = "cpu",
                    backend: str = "cpu", threads: int = 0, clips: list[MotionClip] | None = None,
                    env_config_path=None, model_cfg=None, env_cfg=None,
                    physics_device: str | None = None) -> TaskVecEnv:  # fmt: skip
    """The Stage 1 ``TaskVecEnv`` (``threads`` 0 = one rollout thread per CPU core;
    ``model_cfg`` the ``HbConfig``, ``hb_drake/config/default.yaml`` when None; ``env_cfg`` an
    already built :func:`stage1_env_config`, e.g. another env's, to build a twin;
    ``physics_device`` the warp backend's device when it differs from the torch ``device``,
    e.g. "cuda:0" physics with CPU tensors)."""
    threads = threads or max(1, len(os.sched_getaffinity(0)))
    model_cfg = model_cfg if model_cfg is not None else load_config()
    worlds = BatchedWorlds(model_cfg, num_worlds=num_envs, seed=seed, backend=backend,
                           threads=threads,
                           device=(physics_device or device) if backend == "warp" else None,
                           env_cfg=env_cfg or stage1_env_config(cfg, env_config_path))
    task = Stage1Task(cfg, worlds, clips)
    return TaskVecEnv(worlds, task, device=device,
                      cfg={"stage": 1, "num_envs": num_envs,
                           "clips": list(task.ref.names)})  # fmt: skip
