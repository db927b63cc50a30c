"""Stage 3 learns (on CPU): positives pair latents whose first two components sit at
(+0.5, -0.5) (the other six spread like the untrained planner's exploration) with the env's own
robot states; 40 PPO iterations of StylePPO on the style reward alone (task reward weights 0)
raise the planner's style reward -log(1 - D): under the final discriminator the trained
planner's mean r_style exceeds the untrained planner's (same seeds, same D).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch

from tests.training.adversarial_eval import mean_style_reward
from tests.training.stage2_fixtures import arm_low_level
from tests.training.test_stage2_learning import CFG as STAGE2_CFG
from tests.training.test_stage2_learning import learning_setup
from training.config import load_stage2_config
from training.networks.frozen_low_level import FrozenLowLevel
from training.tasks.stage2_env import make_stage2_env
from training.tasks.stage2_runner import build_stage2_runner

Z_STAR = np.array([0.5, -0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
Z_SPREAD = np.array([0.1, 0.1, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3])
# A fixed PPO step: with the adaptive schedule the style reward's early swings cut the learning
# rate ~40x within 5 iterations (measured on the AMP test) and the policy stalls.
CFG = {**STAGE2_CFG, "seed": 6,
       "ppo": {**STAGE2_CFG["ppo"], "schedule": "fixed", "learning_rate": 1e-3},
       "rewards": {**STAGE2_CFG["rewards"],
                   "pre_contact": {"racket_distance": {"weight": 0.0, "sigma": 1.0}}}}


def _positives(cfg, low_level, model, env_cfg, n_steps=40) -> np.ndarray:
    env = make_stage2_env(cfg, num_envs=16, seed=99, low_level=low_level, threads=2,
                          model_cfg=model, env_cfg=env_cfg)  # fmt: skip
    rng = np.random.default_rng(0)
    rows = []
    try:
        for _ in range(n_steps):
            s = env.get_observations()["style"].numpy()
            z = Z_STAR + Z_SPREAD * rng.standard_normal((s.shape[0], 8))
            rows.append(np.concatenate([z, s], axis=1))
            env.step(torch.as_tensor(z, dtype=torch.float32))
    finally:
        env.close()
    return np.concatenate(rows).astype(np.float32)


@pytest.mark.slow
def test_stage3_style_reward_rises(tmp_path):
    model, env_cfg = learning_setup()
    cfg = load_stage2_config(overrides=CFG)
    low_level = FrozenLowLevel(arm_low_level(tmp_path / "low_level.npz"))
    np.savez(tmp_path / "pos.npz", x=_positives(cfg, low_level, model, env_cfg))
    style = {"weight": 2.0, "gradient_penalty": 1.0, "positive_label": 0.9, "max_reward": 10.0,
             "hidden_dims": [64, 64], "activation": "elu", "learning_rate": 3e-4,
             "batch_size": 256, "updates_per_iteration": 2, "buffer_size": 5000,
             "reference": str(tmp_path / "pos.npz")}  # fmt: skip
    runner = build_stage2_runner(cfg, method="style", out=None, num_envs=16, threads=2,
                                 low_level=low_level, style_cfg=style, model_cfg=model,
                                 env_cfg=env_cfg)  # fmt: skip
    stats = []
    runner.iteration_callbacks.append(lambda r, it, loss, st: stats.append(dict(st)))
    untrained = copy.deepcopy(runner.alg.get_policy())
    runner.learn_to(40, progress=False)
    runner.env.close()
    alg = runner.alg

    def evaluate(actor):
        env = make_stage2_env(cfg, num_envs=16, seed=777, low_level=low_level, threads=2,
                              model_cfg=model, env_cfg=env_cfg)  # fmt: skip
        try:
            return mean_style_reward(alg, actor, env, 30)
        finally:
            env.close()

    before, after = evaluate(untrained), evaluate(alg.get_policy())

    acc_pos = max(s.get("Style/accuracy_positive", 0.0) for s in stats)
    acc_neg = max(s.get("Style/accuracy_planner", 0.0) for s in stats)
    print(f"\nstage 3: r_style under the final D {before:.3f} (untrained) -> {after:.3f}; "
          f"mean r_style per iteration {[round(s['Style/mean_r_style'], 3) for s in stats]}; "
          f"best D accuracy positive {acc_pos:.2f} planner {acc_neg:.2f}")
    assert acc_pos > 0.5 and acc_neg > 0.5  # D tells the classes apart (a toy set: > 0.9 in
    # tests/training/test_stage3_discriminator.py)
    assert after > before + 0.1
