"""rsl-rl-lib's ``VecEnv`` on top of :class:`BatchedWorlds` and a :class:`Task`.

The interface (rsl_rl/env/vec_env.py of ``training.RSL_RL_VERSION``): attributes ``num_envs``, ``num_actions``,
``max_episode_length``, ``episode_length_buf`` (a tensor the runner may replace, e.g. with
random lengths), ``device``, ``cfg``; ``get_observations() -> TensorDict`` with groups
"policy" and "critic" (map them with the runner's ``obs_groups``); ``step(actions) -> (obs,
rewards, dones, extras)`` with ``extras["time_outs"]`` (truncations, for value bootstrapping)
and ``extras["log"]`` (per-term rewards, keys with "/" so the logger writes them as is).
Worlds that are done are reset inside ``step``; the returned observations are the new
episodes' first ones (the Isaac Lab / rsl-rl convention).
"""

from __future__ import annotations

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from training.env.task import Task
from training.env.worlds import BatchedWorlds


class TaskVecEnv(VecEnv):
    """A task on batched worlds as an rsl-rl ``VecEnv``.

    Args:
        worlds: the batched worlds (their episode length comes from ``env_cfg``).
        task: the task (observations, rewards, terminations, resets, action mapping).
        device: torch device of the returned tensors.
        cfg: anything the runner should record as the env config (dict).
    """

    def __init__(self, worlds: BatchedWorlds, task: Task, device: str | torch.device = "cpu",
                 cfg: dict | None = None):  # fmt: skip
        self.worlds = worlds
        self.task = task
        self.num_envs = worlds.num_worlds
        self.num_actions = int(task.num_actions)
        self.max_episode_length = int(round(worlds.env_cfg.episode_length_s / worlds.policy_dt_s))
        self.device = torch.device(device)
        self.cfg = cfg if cfg is not None else {"episode_length_s": worlds.env_cfg.episode_length_s,
                                                "num_envs": self.num_envs}  # fmt: skip
        self.episode_length_buf = torch.zeros(self.num_envs, dtype=torch.long, device=self.device)
        self._episode_sums: dict[str, np.ndarray] = {}
        task.reset(worlds, np.arange(self.num_envs), worlds.rngs)
        self._obs = self._observations()

    def _tensor(self, x: np.ndarray, dtype=torch.float32) -> torch.Tensor:
        return torch.as_tensor(np.ascontiguousarray(x), dtype=dtype, device=self.device)

    def _observations(self) -> TensorDict:
        groups = self.task.observations(self.worlds)
        for name in ("policy", "critic"):
            if name not in groups:
                raise KeyError(f"task observations lack the {name!r} group")
        return TensorDict({k: self._tensor(v) for k, v in groups.items()},
                          batch_size=[self.num_envs], device=self.device)  # fmt: skip

    def get_observations(self) -> TensorDict:
        return self._obs

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        a = actions.detach().to("cpu", torch.float64).numpy()
        if a.shape != (self.num_envs, self.num_actions):
            raise ValueError(f"actions must be ({self.num_envs}, {self.num_actions}), "
                             f"got {tuple(a.shape)}")  # fmt: skip
        self.worlds.step(self.task.action_to_targets(a))
        self.episode_length_buf += 1
        reward, terms = self.task.rewards(self.worlds)
        terminated, task_time_out = self.task.terminations(self.worlds)
        length_out = (self.episode_length_buf >= self.max_episode_length).cpu().numpy()
        time_out = (np.asarray(task_time_out, bool) | length_out) & ~np.asarray(terminated, bool)
        dones = np.asarray(terminated, bool) | time_out
        log = {f"Reward/{k}": float(np.mean(v)) for k, v in terms.items()}
        for k, v in terms.items():
            self._episode_sums.setdefault(k, np.zeros(self.num_envs))
            self._episode_sums[k] += v
        done_ids = np.flatnonzero(dones)
        if done_ids.size:
            for k, s in self._episode_sums.items():
                log[f"Episode_Reward/{k}"] = float(np.mean(s[done_ids]))
                s[done_ids] = 0.0
            log["Episode/terminated"] = float(np.mean(np.asarray(terminated, bool)[done_ids]))
            self.task.reset(self.worlds, done_ids, self.worlds.rngs)
            self.episode_length_buf[torch.as_tensor(done_ids, device=self.device)] = 0
        self._obs = self._observations()
        extras = {"time_outs": self._tensor(time_out, torch.bool), "log": log}
        return self._obs, self._tensor(reward), self._tensor(dones, torch.bool), extras

    def close(self) -> None:
        self.worlds.close()
