"""What the adversarial learning tests on the robot env (Stage 3, AMP) share: the PPO and
discriminator settings of a 40-iteration, 16-world CPU run, the per-iteration statistics and
the style reward of a policy under a given discriminator."""

from __future__ import annotations

import numpy as np
import torch

ITERATIONS, NUM_ENVS, EVAL_STEPS, EVAL_SEED = 40, 16, 40, 321
PPO = {"num_steps_per_env": 24, "num_learning_epochs": 5, "num_mini_batches": 2,
       "learning_rate": 1e-3, "schedule": "fixed"}  # fmt: skip
# A discriminator that separates the classes within a few iterations (learning rate 1e-3, not
# stage3.yaml's 1e-4 for 10^4-iteration runs: at 1e-4 the planner-class accuracy was 0.2 after
# 30 iterations, measured, and the reward followed the discriminator's drift, not the policy),
# and the normalized style reward weighted 2 standard deviations against the task reward.
DISCRIMINATOR = {"weight": 2.0, "reward_normalization": True, "hidden_dims": [64, 64],
                 "learning_rate": 1e-3, "batch_size": 256, "updates_per_iteration": 5,
                 "buffer_size": 20000, "seed": 0}  # fmt: skip


def train_logging(runner, iterations: int) -> list[dict]:
    """Run ``iterations`` PPO iterations; the algorithm's statistics of each."""
    stats: list[dict] = []
    runner.iteration_callbacks.append(lambda r, it, loss, st: stats.append(dict(st)))
    runner.learn_to(iterations, progress=False)
    return stats


def window_means(values, k: int = 5) -> np.ndarray:
    """Means of the consecutive k-iteration windows of ``values``."""
    v = np.asarray(values, dtype=float)
    return np.convolve(v, np.ones(k) / k, mode="valid")


def style_under(alg, actor, env, steps: int = EVAL_STEPS, sample_seed: int | None = None) -> float:
    """Mean raw style reward of ``actor`` on ``env`` under ``alg``'s current discriminator (every
    valid transition of ``steps`` policy steps): its mean action, or with ``sample_seed`` its
    Gaussian's samples drawn from torch's generator seeded so."""
    obs = env.get_observations()
    rs = []
    if sample_seed is not None:
        torch.manual_seed(sample_seed)
    with torch.no_grad():
        for _ in range(steps):
            a = actor(obs, stochastic_output=sample_seed is not None)
            nxt, _, done, _ = env.step(a)
            x, valid = alg.policy_samples(obs, a, nxt, done)
            rs.append(alg.style_reward(x)[valid])
            obs = nxt
    return float(torch.cat(rs).mean())
