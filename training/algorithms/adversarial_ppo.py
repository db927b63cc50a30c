"""rsl-rl-lib's PPO with a discriminator-based style reward: the shared machinery.

Why a subclass: rsl-rl-lib's PPO has no hook that changes the reward stored for a transition
except its RND extension (a fixed intrinsic-reward network, not a trained discriminator), so
the two points where an adversarial prior plugs in are overridden and both call PPO's own code:

  - :meth:`process_env_step`: the style reward of the transition (from the discriminator
    evaluated on the sample this class extracts) is recorded and the sample kept in a ring
    buffer; PPO's own bookkeeping (time-out bootstrapping, storage, the logged episode reward:
    the task reward alone) runs on the task reward;
  - :meth:`compute_returns`: the rollout's style rewards are added to the stored rewards,
    r = r_task + w_style r_style, with ``reward_normalization`` r_style standardized over the
    rollout's valid transitions ((r_style - mean) / std of this rollout: the critic need not
    absorb an offset, and a discriminator that pulls r_style down over the run does not turn
    it into a per-step penalty that rewards ending episodes), then PPO's returns;
  - :meth:`update`: PPO's update, then ``updates_per_iteration`` discriminator steps on
    reference samples against the buffered policy samples; its losses and accuracies join PPO's
    ``loss_dict`` / ``stats_dict`` (the runner's logger writes them).

``save``/``load`` add the discriminator and its optimizer to PPO's dict. Subclasses define the
sample (:meth:`policy_samples`), the loss and the reward.
"""

from __future__ import annotations

import torch

from rsl_rl.algorithms import PPO
from training.networks.discriminator import Discriminator, accuracy, gradient_penalty


class AdversarialPPO(PPO):
    """PPO + a discriminator style reward. ``style_cfg`` keys: ``input_dim``, ``reference``
    (a (M, input_dim) tensor or a path to a ``.npz``/``.pt`` holding it under "x"),
    ``weight`` (w_style), ``hidden_dims``, ``learning_rate``, ``gradient_penalty``,
    ``batch_size``, ``updates_per_iteration``, ``buffer_size``, ``reward_normalization`` and the
    subclass's keys."""

    def __init__(self, actor, critic, storage, *, style_cfg: dict, **kwargs):
        super().__init__(actor, critic, storage, **kwargs)
        c = dict(style_cfg)
        self.style_weight = float(c["weight"])
        self.gp_coef = float(c["gradient_penalty"])
        self.disc_batch = int(c["batch_size"])
        self.disc_updates = int(c["updates_per_iteration"])
        self.disc = Discriminator(int(c["input_dim"]), tuple(c["hidden_dims"]),
                                  c.get("activation", "elu")).to(self.device)  # fmt: skip
        ref = load_reference(c["reference"]).to(self.device)
        if ref.ndim != 2 or ref.shape[1] != self.disc.input_dim:
            raise ValueError(f"reference samples must be (M, {self.disc.input_dim}), got "
                             f"{tuple(ref.shape)}")  # fmt: skip
        self.reference = ref
        self.disc.set_normalization(ref)
        self.disc_optimizer = torch.optim.Adam(self.disc.parameters(), lr=float(c["learning_rate"]))
        self.style_cfg = c
        size = int(c["buffer_size"])
        self._buffer = torch.zeros(size, self.disc.input_dim, device=self.device)
        self._buffer_n = 0
        self._buffer_head = 0
        self._gen = torch.Generator(device="cpu").manual_seed(int(c.get("seed", 0)))
        self.reward_normalization = bool(c.get("reward_normalization", False))
        self._rollout_style: list[tuple[torch.Tensor, torch.Tensor]] = []
        self._r_style_sum = 0.0
        self._r_task_sum = 0.0
        self._steps = 0

    # -- subclass interface ----------------------------------------------------------------
    def policy_samples(self, obs_before, actions, obs_after, dones) -> tuple[torch.Tensor,
                                                                            torch.Tensor]:
        """(samples (N, input_dim), valid (N,) bool) of this transition."""
        raise NotImplementedError

    def disc_loss(self, ref: torch.Tensor, pol: torch.Tensor) -> tuple[torch.Tensor, dict]:
        raise NotImplementedError

    def style_reward(self, x: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    # -- PPO overrides ---------------------------------------------------------------------
    def process_env_step(self, obs, rewards, dones, extras):
        x, valid = self.policy_samples(self.transition.observations, self.transition.actions,
                                       obs, dones)  # fmt: skip
        with torch.no_grad():
            r_style = torch.where(valid, self.style_reward(x), torch.zeros_like(rewards))
        self._push(x[valid])
        self._rollout_style.append((r_style, valid))
        self._r_style_sum += float(r_style.mean())
        self._r_task_sum += float(rewards.mean())
        self._steps += 1
        return super().process_env_step(obs, rewards, dones, extras)

    def compute_returns(self, obs):
        """Add w_style r_style of the rollout's transitions to the stored rewards (normalized
        over the rollout with ``reward_normalization``), then PPO's returns and advantages."""
        if self._rollout_style:
            r = torch.stack([r for r, _ in self._rollout_style])  # (T, N)
            valid = torch.stack([v for _, v in self._rollout_style])
            if self.reward_normalization and bool(valid.any()):
                mean, std = r[valid].mean(), r[valid].std(unbiased=False)
                r = torch.where(valid, (r - mean) / (std + 1e-6), torch.zeros_like(r))
            self.storage.rewards[: r.shape[0]] += self.style_weight * r.unsqueeze(-1)
            self._rollout_style = []
        super().compute_returns(obs)

    def update(self):
        loss_dict, stats = super().update()
        d_stats = self.update_discriminator()
        loss_dict.update({k: v for k, v in d_stats.items() if k.startswith("disc")})
        stats.update({f"Style/{k}": v for k, v in d_stats.items() if not k.startswith("disc")})
        n = max(self._steps, 1)
        stats["Style/mean_r_style"] = self._r_style_sum / n
        stats["Style/mean_r_task"] = self._r_task_sum / n
        self._r_style_sum = self._r_task_sum = 0.0
        self._steps = 0
        return loss_dict, stats

    def update_discriminator(self) -> dict[str, float]:
        """``updates_per_iteration`` Adam steps; returns the last step's losses, accuracies."""
        if self._buffer_n == 0:
            return {}
        out: dict[str, float] = {}
        for _ in range(self.disc_updates):
            ref = self._sample(self.reference, self.reference.shape[0])
            pol = self._sample(self._buffer, self._buffer_n)
            loss, parts = self.disc_loss(ref, pol)
            gp = gradient_penalty(self.disc, ref)
            total = loss + self.gp_coef * gp
            self.disc_optimizer.zero_grad()
            total.backward()
            self.disc_optimizer.step()
            out = {"disc": float(loss.detach()), "disc_gp": float(gp.detach()), **parts}
        return out

    def _sample(self, data: torch.Tensor, n: int) -> torch.Tensor:
        idx = torch.randint(0, n, (self.disc_batch,), generator=self._gen)
        return data[idx.to(data.device)].clone()

    def _push(self, x: torch.Tensor) -> None:
        size = self._buffer.shape[0]
        x = x[-size:]
        k = x.shape[0]
        idx = (self._buffer_head + torch.arange(k, device=self.device)) % size
        self._buffer[idx] = x.to(self._buffer.dtype)
        self._buffer_head = int((self._buffer_head + k) % size)
        self._buffer_n = min(self._buffer_n + k, size)

    def accuracies(self, ref: torch.Tensor, pol: torch.Tensor) -> tuple[float, float]:
        with torch.no_grad():
            return accuracy(self.disc.logit(ref), self.disc.logit(pol), self.threshold)

    threshold = 0.0

    # -- save / load -----------------------------------------------------------------------
    def save(self) -> dict:
        d = super().save()
        d["discriminator_state_dict"] = self.disc.state_dict()
        d["discriminator_optimizer_state_dict"] = self.disc_optimizer.state_dict()
        return d

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        it = super().load(loaded_dict, load_cfg, strict)
        if "discriminator_state_dict" in loaded_dict and (load_cfg is None
                                                          or load_cfg.get("discriminator", True)):
            self.disc.load_state_dict(loaded_dict["discriminator_state_dict"])
            self.disc_optimizer.load_state_dict(loaded_dict["discriminator_optimizer_state_dict"])
        return it


def load_reference(ref) -> torch.Tensor:
    """Reference samples as a float tensor: a tensor/array, or a ``.npz``/``.pt`` file with "x"."""
    if isinstance(ref, torch.Tensor):
        return ref.float()
    if isinstance(ref, str):
        if ref.endswith(".pt"):
            return torch.load(ref, weights_only=True)["x"].float()
        import numpy as np

        with np.load(ref, allow_pickle=False) as f:
            return torch.as_tensor(f["x"], dtype=torch.float32)
    return torch.as_tensor(ref, dtype=torch.float32)
