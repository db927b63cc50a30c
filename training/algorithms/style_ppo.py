"""Stage 3: PPO on the planner with the latent-style discriminator D(z, s~) (BCE, label 0.9).

The sample of a transition is (z, s~): the planner's action clipped to [-1, 1] (the z the
frozen low-level received) and the clean robot state ("style" observation group) it was
chosen in; positives are Stage 1's (z, s~) pairs (``training.collect_latents``).
"""

from __future__ import annotations

import torch

from training.algorithms.adversarial_ppo import AdversarialPPO
from training.networks.discriminator import accuracy, bce_discriminator_loss, style_reward_bce


class StylePPO(AdversarialPPO):
    """``style_cfg`` adds ``positive_label`` (0.9), ``max_reward`` (the r_style clamp) and
    ``style_group`` (observation group holding s~, default "style")."""

    def __init__(self, actor, critic, storage, *, style_cfg: dict, **kwargs):
        super().__init__(actor, critic, storage, style_cfg=style_cfg, **kwargs)
        self.positive_label = float(style_cfg["positive_label"])
        self.max_reward = float(style_cfg["max_reward"])
        self.style_group = style_cfg.get("style_group", "style")

    def policy_samples(self, obs_before, actions, obs_after, dones):
        z = torch.clamp(actions, -1.0, 1.0)
        x = torch.cat([z, obs_before[self.style_group]], dim=-1)
        return x, torch.ones(x.shape[0], dtype=torch.bool, device=x.device)

    def disc_loss(self, ref, pol):
        lp, ln = self.disc.logit(ref), self.disc.logit(pol)
        acc_p, acc_n = accuracy(lp, ln)
        loss = bce_discriminator_loss(lp, ln, self.positive_label)
        return loss, {"accuracy_positive": acc_p, "accuracy_planner": acc_n}

    def style_reward(self, x):
        return style_reward_bce(self.disc.logit(x), self.max_reward)
