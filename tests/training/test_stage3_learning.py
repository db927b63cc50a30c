"""Stage 3 learns on the robot env (CPU, 16 worlds, 40 iterations): StylePPO on the Stage 2 task
(stage2.yaml's reward and alive bonus) over the arm fixture low level, with positives (z, s~)
of the env driven at z* = (0.6, -0.6, 0.5, -0.4, 0, ...) (+ 0.1 noise): a skill that holds one
arm pose. The discriminator learns to flag the planner's samples, the logged mean r_style (under
the discriminator of its iteration) recovers from the trough where the discriminator caught up,
and under the final discriminator the trained deterministic planner's r_style exceeds the
untrained one's, its latent nearer z*. Measured (seeded, repeats exactly; 2026-12-24): r_style
under the final D 0.145 -> 0.698, |z - z*| on the arm latents 1.203 -> 0.242, the logged
5-iteration mean from its trough 0.493 to 0.599 at the end; 22-33 s on 2 cores.

Why the robot run rose only with the normalized style reward (stage3.yaml's
``reward_normalization``): this test with w_style r_style added raw (all else equal, measured
with MuJoCo's impratio 1)
left the planner where it was (under the final D 0.121 -> 0.166, |z - z*| 1.203 -> 0.990)
although its discriminator was as accurate. With gamma 0.99 the raw reward's offset
(~w_style 0.5 per step) is a new return of ~50 that the critic must absorb first, and the
latent-dependent part of r_style (~0.1-0.2 per step) is small beside it; standardized over
each rollout, the style reward is all signal. The discriminator learns at 1e-3: at
stage3.yaml's 1e-4 (a 10^4-iteration budget) its planner-class accuracy was 0.2 after 30
iterations (measured, impratio 1) and the reward followed its drift, not the planner.
"""

from __future__ import annotations

import copy
import time

import numpy as np
import pytest
import torch

from tests.training.stage2_fixtures import arm_low_level, latent_style_positives, learning_setup
from tests.training.style_learning import (DISCRIMINATOR, EVAL_SEED, ITERATIONS, NUM_ENVS, PPO,
                                           style_under, train_logging, window_means)
from training.config import load_stage2_config
from training.networks.frozen_low_level import FrozenLowLevel
from training.tasks.stage2_env import make_stage2_env
from training.tasks.stage2_runner import build_stage2_runner

Z_STAR = np.array([0.6, -0.6, 0.5, -0.4, 0.0, 0.0, 0.0, 0.0], dtype=np.float32)
CFG = {"seed": 4, "ppo": PPO,
       "networks": {"planner_hidden_dims": [64, 64], "critic_hidden_dims": [128, 128],
                    "init_noise_std": 0.5}}  # fmt: skip


@pytest.mark.slow
def test_stage3_style_reward_rises_on_the_robot_env(tmp_path):
    t0 = time.perf_counter()
    torch.set_num_threads(1)
    model, env_cfg = learning_setup()
    cfg = load_stage2_config(overrides=CFG)
    low_level = FrozenLowLevel(arm_low_level(tmp_path / "low_level.npz"))

    def env(seed):
        return make_stage2_env(cfg, num_envs=NUM_ENVS, seed=seed, low_level=low_level,
                               threads=2, model_cfg=model, env_cfg=env_cfg)  # fmt: skip

    pos_env = env(77)
    positives = latent_style_positives(pos_env, Z_STAR, steps=100, noise=0.1, seed=0)
    pos_env.close()
    style = {**DISCRIMINATOR, "gradient_penalty": 1.0, "positive_label": 0.9,
             "max_reward": 10.0, "activation": "elu", "reference": positives}  # fmt: skip
    runner = build_stage2_runner(cfg, method="style", out=None, num_envs=NUM_ENVS, threads=2,
                                 low_level=low_level, style_cfg=style, model_cfg=model,
                                 env_cfg=env_cfg)  # fmt: skip
    untrained = copy.deepcopy(runner.alg.get_policy())
    stats = train_logging(runner, ITERATIONS)
    runner.env.close()
    alg = runner.alg
    r_log = [s["Style/mean_r_style"] for s in stats]
    acc_n = [s["Style/accuracy_planner"] for s in stats]
    w = window_means(r_log)
    trough, final = float(w.min()), float(w[-1])
    e0, e1 = env(EVAL_SEED), env(EVAL_SEED)
    before, after = style_under(alg, untrained, e0), style_under(alg, alg.get_policy(), e1)
    z0 = untrained(e0.get_observations()).clamp(-1, 1).mean(0).detach().numpy()
    z1 = alg.get_policy()(e1.get_observations()).clamp(-1, 1).mean(0).detach().numpy()
    e0.close()
    e1.close()
    gap0 = float(np.linalg.norm(z0[:4] - Z_STAR[:4]))
    gap1 = float(np.linalg.norm(z1[:4] - Z_STAR[:4]))
    print(f"\nstage 3 (robot env): logged mean r_style per iteration {np.round(r_log, 3).tolist()}"
          f"; 5-iteration trough {trough:.3f} -> last {final:.3f}; D planner accuracy max "
          f"{max(acc_n):.2f}; under the final D untrained {before:.3f} -> trained {after:.3f}; "
          f"|z - z*| (arm) {gap0:.3f} -> {gap1:.3f}; {time.perf_counter() - t0:.0f} s")
    assert max(acc_n) > 0.9  # the discriminator told the planner's samples apart
    assert final > trough + 0.06  # measured 0.493 -> 0.599: the planner catches up with the D
    assert after > before + 0.2  # measured 0.145 -> 0.698
    assert gap1 < 0.4 * gap0  # measured 1.203 -> 0.242
