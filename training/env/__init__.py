"""Batched MuJoCo training worlds (G1 + racket + analytic shuttle) and the rsl-rl VecEnv.

Entry points: :class:`BatchedWorlds` (physics, shuttle, serves, resets, randomization),
:class:`TaskVecEnv` (rsl-rl-lib ``VecEnv``), the :class:`Task` protocol and :class:`StandTask`.
"""

from training.env.backend import BACKENDS, backend_for_device
from training.env.config import EnvConfig, RandomizationConfig, load_env_config
from training.env.stand_task import StandTask
from training.env.task import Task
from training.env.vec_env import TaskVecEnv
from training.env.worlds import BatchedWorlds

__all__ = ["BACKENDS", "BatchedWorlds", "backend_for_device", "EnvConfig", "RandomizationConfig", "StandTask", "Task",
           "TaskVecEnv", "load_env_config"]  # fmt: skip
