"""Evaluation helper for the adversarial learning tests: a policy's mean style reward under a
given (frozen) discriminator, on a fresh seeded env."""

from __future__ import annotations

import numpy as np
import torch


def mean_style_reward(alg, actor, env, steps: int) -> float:
    """Mean r_style of ``actor``'s deterministic transitions on ``env`` under ``alg``'s current
    discriminator (no discriminator update)."""
    obs = env.get_observations()
    rewards = []
    with torch.no_grad():
        for _ in range(steps):
            a = actor(obs)
            nxt, _, done, _ = env.step(a)
            x, valid = alg.policy_samples(obs, a, nxt, done)
            r = alg.style_reward(x)
            rewards.append(r[valid].numpy())
            obs = nxt
    return float(np.mean(np.concatenate(rewards)))
