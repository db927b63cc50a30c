"""Tiny rsl-rl VecEnvs (no physics) for the adversarial algorithms' learning tests: the
algorithm's own objective without the cost and noise of the robot.

``ToyLatentEnv``: one-step episodes; observation groups "planner", "policy", "critic" (noise)
and "style" (s~, noise); actions are latents z; task reward 0. ``ToyMotionEnv``: state x in R^d
integrates the action (x' = x + 0.1 a), "amp" = x; episodes of 20 steps from x = 0.
"""

from __future__ import annotations

import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict


class _Toy(VecEnv):
    def __init__(self, num_envs: int, num_actions: int, episode: int, seed: int):
        self.num_envs, self.num_actions = num_envs, num_actions
        self.max_episode_length = episode
        self.device = torch.device("cpu")
        self.cfg = {"toy": True}
        self.episode_length_buf = torch.zeros(num_envs, dtype=torch.long)
        self.gen = torch.Generator().manual_seed(seed)

    def _noise(self, d: int) -> torch.Tensor:
        return torch.randn(self.num_envs, d, generator=self.gen)


class ToyLatentEnv(_Toy):
    def __init__(self, num_envs: int = 64, style_dim: int = 6, seed: int = 0):
        super().__init__(num_envs, 8, 1, seed)
        self.style_dim = style_dim
        self._obs = self._make()

    def _make(self) -> TensorDict:
        return TensorDict({"planner": self._noise(4), "policy": self._noise(4),
                           "critic": self._noise(2), "style": self._noise(self.style_dim)},
                          batch_size=[self.num_envs])  # fmt: skip

    def get_observations(self) -> TensorDict:
        return self._obs

    def step(self, actions):
        self._obs = self._make()
        done = torch.ones(self.num_envs, dtype=torch.bool)
        return self._obs, torch.zeros(self.num_envs), done, {"time_outs": done.clone(),
                                                             "log": {}}


class ToyMotionEnv(_Toy):
    def __init__(self, num_envs: int = 64, dim: int = 4, episode: int = 20, seed: int = 0):
        super().__init__(num_envs, dim, episode, seed)
        self.x = torch.zeros(num_envs, dim)

    def _obs(self) -> TensorDict:
        return TensorDict({"planner": self.x.clone(), "policy": self.x.clone(),
                           "last_action": torch.zeros(self.num_envs, 1),
                           "critic": self.x.clone(), "amp": self.x.clone()},
                          batch_size=[self.num_envs])  # fmt: skip

    def get_observations(self) -> TensorDict:
        return self._obs()

    def step(self, actions):
        self.x = self.x + 0.1 * torch.clamp(actions, -1.0, 1.0)
        self.episode_length_buf += 1
        done = self.episode_length_buf >= self.max_episode_length
        obs_after = self._obs()
        self.x[done] = 0.0
        self.episode_length_buf[done] = 0
        out = self._obs() if done.any() else obs_after
        return out, torch.zeros(self.num_envs), done, {"time_outs": done.clone(), "log": {}}
