"""AMP learns (on CPU): 20 PPO iterations of AmpPPO on 16 worlds raise the policy's style
reward under the final discriminator above the untrained policy's (same seeds, same D)."""

from __future__ import annotations

import copy

import pytest

from tests.training.adversarial_eval import mean_style_reward
from tests.training.test_stage2_learning import learning_setup
from training.config import load_stage2_config
from training.tasks.stage2_env import make_stage2_env
from training.tasks.stage2_runner import build_stage2_runner, stage1_action_map

CFG = {"seed": 8, "networks": {"planner_hidden_dims": [128, 128], "critic_hidden_dims": [128, 128],
                               "init_noise_std": 0.3},
       "ppo": {"num_steps_per_env": 24, "num_learning_epochs": 5, "num_mini_batches": 2,
               "learning_rate": 1e-3}}  # fmt: skip


@pytest.mark.slow
def test_amp_style_reward_rises():
    model, env_cfg = learning_setup()
    cfg = load_stage2_config(overrides=CFG)
    style = {"weight": 2.0, "gradient_penalty": 5.0, "hidden_dims": [128, 128],
             "activation": "relu", "learning_rate": 1e-3, "batch_size": 256,
             "updates_per_iteration": 5, "buffer_size": 20000}  # fmt: skip
    runner = build_stage2_runner(cfg, method="amp", out=None, num_envs=16, threads=2,
                                 style_cfg=style, model_cfg=model, env_cfg=env_cfg)
    untrained = copy.deepcopy(runner.alg.get_policy())
    stats = []
    runner.iteration_callbacks.append(lambda r, it, loss, st: stats.append(dict(st)))
    runner.learn_to(20, progress=False)
    runner.env.close()
    scale, offset = stage1_action_map()

    def evaluate(actor):
        env = make_stage2_env(cfg, num_envs=16, seed=555, action_mode="joint",
                              action_scale=scale, action_offset=offset, threads=2,
                              model_cfg=model, env_cfg=env_cfg)  # fmt: skip
        try:
            return mean_style_reward(runner.alg, actor, env, 30)
        finally:
            env.close()

    before, after = evaluate(untrained), evaluate(runner.alg.get_policy())
    print(f"\namp: r_style under the final D {before:.3f} (untrained) -> {after:.3f}; mean "
          f"r_style per iteration {[round(s['Style/mean_r_style'], 3) for s in stats]}")
    assert after > before + 0.05
