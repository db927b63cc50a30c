"""Stage 3's algorithm learns (on CPU, no physics): StylePPO on a toy env whose only reward is
the style reward, with positives whose latents sit at z* = (0.6, -0.6, 0, ...) (the other
components and s~ spread like the toy's samples). Over 40 iterations the discriminator learns
to flag the planner's early samples, the planner's mean latent moves to z*, and under the final
discriminator its mean style reward -log(1 - D) exceeds the untrained planner's. (On a
separable toy set the discriminator's accuracy on both classes exceeds 0.9:
test_stage3_discriminator.py.) Measured: r_style 0.502 -> 0.599, |z - z*| 1.071 -> 0.064.

On the robot env (the arm fixture of test_stage2_learning.py) 20-40 iterations did not raise
the style reward under the final discriminator (0.588 -> 0.587, measured): a CPU-sized run is
too short there, so the algorithm's test runs on the toy env.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch

from tests.training.toy_envs import ToyLatentEnv
from training.config import load_stage2_config
from training.tasks.stage2_runner import rsl_rl_cfg
from training.runner import Stage1Runner

Z_STAR = torch.tensor([0.6, -0.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
CFG = {"networks": {"planner_hidden_dims": [32, 32], "critic_hidden_dims": [32, 32],
                    "init_noise_std": 0.3},
       "ppo": {"num_steps_per_env": 8, "num_learning_epochs": 5, "num_mini_batches": 2,
               "learning_rate": 1e-3, "schedule": "fixed"}}  # fmt: skip


def _mean_style(alg, actor, env, steps=10) -> tuple[float, torch.Tensor]:
    rs, zs = [], []
    obs = env.get_observations()
    with torch.no_grad():
        for _ in range(steps):
            a = actor(obs)
            x, _ = alg.policy_samples(obs, a, None, None)
            rs.append(alg.style_reward(x))
            zs.append(torch.clamp(a, -1, 1))
            obs, *_ = env.step(a)
    return float(torch.cat(rs).mean()), torch.cat(zs).mean(dim=0)


@pytest.mark.slow
def test_stage3_style_reward_rises():
    torch.manual_seed(0)
    torch.set_num_threads(1)
    g = torch.Generator().manual_seed(1)
    n = 4000
    z = Z_STAR + torch.cat([0.1 * torch.randn(n, 2, generator=g),
                            0.3 * torch.randn(n, 6, generator=g)], dim=1)
    pos = torch.cat([z, torch.randn(n, 6, generator=g)], dim=1)
    style = {"weight": 1.0, "gradient_penalty": 1.0, "positive_label": 0.9, "max_reward": 10.0,
             "hidden_dims": [32, 32], "activation": "elu", "learning_rate": 1e-3,
             "batch_size": 256, "updates_per_iteration": 2, "buffer_size": 4000,
             "reference": pos, "input_dim": 14}  # fmt: skip
    cfg = load_stage2_config(overrides=CFG)
    env = ToyLatentEnv(seed=0)
    train_cfg = rsl_rl_cfg(cfg, "style", style)
    runner = Stage1Runner(env, train_cfg, None, "cpu", layout={}, config_dict={},
                          total_iterations=40)  # fmt: skip
    untrained = copy.deepcopy(runner.alg.get_policy())
    stats = []
    runner.iteration_callbacks.append(lambda r, it, loss, st: stats.append(dict(st)))
    runner.learn_to(40, progress=False)
    alg = runner.alg
    before, z0 = _mean_style(alg, untrained, ToyLatentEnv(seed=9))
    after, z1 = _mean_style(alg, alg.get_policy(), ToyLatentEnv(seed=9))
    acc_p = max(s.get("Style/accuracy_positive", 0) for s in stats)
    acc_n = max(s.get("Style/accuracy_planner", 0) for s in stats)
    gap0 = float(torch.norm(z0[:2] - Z_STAR[:2]))
    gap1 = float(torch.norm(z1[:2] - Z_STAR[:2]))
    print(f"\nstage 3 (toy): r_style under the final D {before:.3f} -> {after:.3f}; |z - z*| "
          f"(first two) {gap0:.3f} -> {gap1:.3f}; best D accuracy positive {acc_p:.2f} "
          f"planner {acc_n:.2f}; mean r_style per iteration "
          f"{[round(s['Style/mean_r_style'], 2) for s in stats[::5]]}")
    assert acc_n > 0.9  # D flagged the planner's samples while they differed
    assert after > before + 0.05
    assert gap1 < 0.5 * gap0
    assert np.isfinite(after)
