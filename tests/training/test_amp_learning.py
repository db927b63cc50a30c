"""AMP learns on the robot env (CPU, 16 worlds, 40 iterations): AmpPPO (joint actions, Stage 1's
action map) on the Stage 2 task (stage2.yaml's reward and alive bonus) with the reference
clips' consecutive-frame transitions. The least-squares discriminator learns to tell the
policy's transitions from the clips', the logged mean r_style (under the discriminator of its
iteration) rises from its trough, and under the final discriminator the trained deterministic
policy's r_style (its Gaussian's samples) exceeds the untrained one's. Measured (seeded,
repeats exactly; 2026-12-24): logged 5-iteration mean r_style from its trough 0.235 to 0.362 at
the end; under the final D 0.101 -> 0.383; 23-44 s on 2 cores.

The discriminator learns at 1e-3 and the style reward is normalized (``style_learning``): with
stage3.yaml's 1e-4 the reference-class accuracy stayed below 0.25 for 40 iterations (measured
with MuJoCo's impratio 1), so the logged reward's rise (0.08 -> 0.34 -> 0.23) followed the
discriminator, not the policy.
"""

from __future__ import annotations

import copy
import time

import numpy as np
import pytest
import torch

from tests.training.stage2_fixtures import learning_setup
from tests.training.style_learning import (DISCRIMINATOR, EVAL_SEED, ITERATIONS, NUM_ENVS, PPO,
                                           style_under, train_logging, window_means)
from training.config import load_stage2_config
from training.tasks.stage2_env import make_stage2_env
from training.tasks.stage2_runner import build_stage2_runner, stage1_action_map

CFG = {"seed": 4, "ppo": PPO,
       "networks": {"planner_hidden_dims": [64, 64], "critic_hidden_dims": [128, 128],
                    "init_noise_std": 0.5}}  # fmt: skip


@pytest.mark.slow
def test_amp_style_reward_rises_on_the_robot_env():
    t0 = time.perf_counter()
    torch.set_num_threads(1)
    model, env_cfg = learning_setup()
    cfg = load_stage2_config(overrides=CFG)
    # Peng et al. 2021's gradient penalty (stage3.yaml's amp value, w_gp / 2 = 5)
    style = {**DISCRIMINATOR, "gradient_penalty": 5.0, "activation": "relu"}
    runner = build_stage2_runner(cfg, method="amp", out=None, num_envs=NUM_ENVS, threads=2,
                                 style_cfg=style, model_cfg=model, env_cfg=env_cfg)
    untrained = copy.deepcopy(runner.alg.get_policy())
    stats = train_logging(runner, ITERATIONS)
    runner.env.close()
    alg = runner.alg
    r_log = [s["Style/mean_r_style"] for s in stats]
    acc_r = [s["Style/accuracy_reference"] for s in stats]
    acc_p = [s["Style/accuracy_policy"] for s in stats]
    w = window_means(r_log)
    trough, final = float(w.min()), float(w[-1])
    scale, offset = stage1_action_map()

    def env():
        return make_stage2_env(cfg, num_envs=NUM_ENVS, seed=EVAL_SEED, action_mode="joint",
                               action_scale=scale, action_offset=offset, threads=2,
                               model_cfg=model, env_cfg=env_cfg)  # fmt: skip

    e0, e1 = env(), env()
    # the policies' Gaussians (their mean actions both hold the clips' mean pose, measured with
    # MuJoCo's impratio 1: 0.707 vs 0.710 under the final D)
    before = style_under(alg, untrained, e0, sample_seed=5)
    after = style_under(alg, alg.get_policy(), e1, sample_seed=5)
    std = [s.get("Model/mean_policy_std", float("nan")) for s in stats]
    e0.close()
    e1.close()
    print(f"\namp (robot env): logged mean r_style per iteration {np.round(r_log, 3).tolist()}; "
          f"5-iteration trough {trough:.3f} -> last {final:.3f}; D accuracy max reference "
          f"{max(acc_r):.2f} policy {max(acc_p):.2f}; under the final D untrained {before:.3f} "
          f"-> trained {after:.3f} (sampled actions); action std {std[0]:.3f} -> {std[-1]:.3f}; "
          f"{time.perf_counter() - t0:.0f} s")
    assert max(acc_r) > 0.9 and max(acc_p) > 0.9  # the discriminator separated the classes
    assert final > trough + 0.08  # measured 0.235 -> 0.362
    assert after > before + 0.15  # measured 0.101 -> 0.383
