"""AMP learns (on CPU): the least-squares discriminator on state transitions, with reference
transitions recorded from the env under a fixed joint-space action a* (right arm posed, the
rest at the action offset), and 20 PPO iterations of AmpPPO on the style reward alone (task
weights 0) raise the policy's style reward under the final discriminator above the untrained
policy's (same seeds, same D). The reference clips are the real prior (``amp_reference``); a
recorded reference keeps the target within a CPU budget's reach.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch

from hb_drake.models import JOINT_NAMES
from tests.training.adversarial_eval import mean_style_reward
from tests.training.stage2_fixtures import ARM
from tests.training.test_stage2_learning import CFG as STAGE2_CFG
from tests.training.test_stage2_learning import learning_setup
from training.config import load_stage2_config
from training.tasks.stage2_env import make_stage2_env
from training.tasks.stage2_runner import build_stage2_runner, stage1_action_map

# A fixed PPO step: with the adaptive schedule the style reward's early swings cut the learning
# rate ~40x within 5 iterations (measured) and the policy stalls.
CFG = {**STAGE2_CFG, "seed": 8,
       "ppo": {**STAGE2_CFG["ppo"], "schedule": "fixed", "learning_rate": 1e-3},
       "rewards": {**STAGE2_CFG["rewards"],
                   "pre_contact": {"racket_distance": {"weight": 0.0, "sigma": 1.0}}},
       "networks": {"planner_hidden_dims": [128, 128], "critic_hidden_dims": [128, 128],
                    "init_noise_std": 0.3}}  # fmt: skip
A_STAR = np.zeros(29)
for joint in ARM.values():
    A_STAR[JOINT_NAMES.index(joint)] = 0.6


def _joint_env(cfg, seed, model, env_cfg, n=16):
    scale, offset = stage1_action_map()
    return make_stage2_env(cfg, num_envs=n, seed=seed, action_mode="joint", action_scale=scale,
                           action_offset=offset, threads=2, model_cfg=model,
                           env_cfg=env_cfg)  # fmt: skip


def _reference(cfg, model, env_cfg, steps=60) -> torch.Tensor:
    env = _joint_env(cfg, 99, model, env_cfg)
    rows = []
    try:
        obs = env.get_observations()
        a = torch.as_tensor(np.tile(A_STAR, (16, 1)), dtype=torch.float32)
        for _ in range(steps):
            nxt, _, done, _ = env.step(a)
            keep = ~done
            rows.append(torch.cat([obs["amp"], nxt["amp"]], dim=1)[keep])
            obs = nxt
    finally:
        env.close()
    return torch.cat(rows)


@pytest.mark.slow
def test_amp_style_reward_rises():
    model, env_cfg = learning_setup()
    cfg = load_stage2_config(overrides=CFG)
    style = {"weight": 2.0, "gradient_penalty": 5.0, "hidden_dims": [128, 128],
             "activation": "relu", "learning_rate": 3e-4, "batch_size": 256,
             "updates_per_iteration": 2, "buffer_size": 5000,
             "reference": _reference(cfg, model, env_cfg)}  # fmt: skip
    runner = build_stage2_runner(cfg, method="amp", out=None, num_envs=16, threads=2,
                                 style_cfg=style, model_cfg=model, env_cfg=env_cfg)
    untrained = copy.deepcopy(runner.alg.get_policy())
    stats = []
    runner.iteration_callbacks.append(lambda r, it, loss, st: stats.append(dict(st)))
    runner.learn_to(20, progress=False)
    runner.env.close()

    def evaluate(actor):
        env = _joint_env(cfg, 555, model, env_cfg)
        try:
            return mean_style_reward(runner.alg, actor, env, 30)
        finally:
            env.close()

    before, after = evaluate(untrained), evaluate(runner.alg.get_policy())
    print(f"\namp: r_style under the final D {before:.3f} (untrained) -> {after:.3f}; mean "
          f"r_style per iteration {[round(s['Style/mean_r_style'], 3) for s in stats]}")
    assert after > before + 0.1
