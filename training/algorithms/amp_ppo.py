"""AMP baseline: PPO with an adversarial motion prior on state transitions (Peng et al. 2021).

The sample of a transition is (s_t, s_{t+1}) of the "amp" observation group (joint positions and
velocities, base height and orientation, racket pose; ``training.tasks.stage2_features``);
reference samples are consecutive frames of the reference clips. Least-squares discriminator,
gradient penalty on the reference samples, r_style = max(0, 1 - 0.25 (D - 1)^2). A transition
that ends an episode has no s_{t+1} of that episode (the env returns the next episode's first
observation), so it is left out and earns no style reward.
"""

from __future__ import annotations

import torch

from training.algorithms.adversarial_ppo import AdversarialPPO
from training.networks.discriminator import lsgan_discriminator_loss, style_reward_lsgan


class AmpPPO(AdversarialPPO):
    """``style_cfg`` adds ``amp_group`` (default "amp")."""

    threshold = 0.0  # D > 0: closer to the reference target (+1) than to the policy's (-1)

    def __init__(self, actor, critic, storage, *, style_cfg: dict, **kwargs):
        super().__init__(actor, critic, storage, style_cfg=style_cfg, **kwargs)
        self.amp_group = style_cfg.get("amp_group", "amp")

    def policy_samples(self, obs_before, actions, obs_after, dones):
        x = torch.cat([obs_before[self.amp_group], obs_after[self.amp_group]], dim=-1)
        return x, ~dones.bool()

    def disc_loss(self, ref, pol):
        d_ref, d_pol = self.disc.logit(ref), self.disc.logit(pol)
        # Peng et al. 2021 Eq. 8 writes the penalty as (w_gp / 2) E[|grad D|^2].
        loss = lsgan_discriminator_loss(d_ref, d_pol)
        return loss, {"accuracy_reference": float((d_ref > 0).float().mean()),
                      "accuracy_policy": float((d_pol <= 0).float().mean())}

    def style_reward(self, x):
        return style_reward_lsgan(self.disc.logit(x))
