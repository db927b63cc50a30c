"""Direct PPO learns (on CPU): joint-space actions (Stage 1's action map), the planner's
observation plus proprioception, no motion prior; 80 PPO iterations on 16 worlds raise the
deterministic policy's task return (stage2.yaml's reward, all five groups and the alive bonus,
summed over each world's first episode) above the untrained policy's, same seeds.

Measured (seeded, repeats exactly; 2026-12-24, ~45 s on 2 cores): 24.02 -> 40.08. With the
training seed 5 or 6 in place of 4: 30.23 -> 45.51 and 30.26 -> 40.22. At 40 iterations the
margin did not hold across seeds (seed 4: 24.02 -> 28.53; seed 5: 30.23 -> 34.16, under the
asserted 34.25)."""

from __future__ import annotations

import time

import numpy as np
import pytest
import torch

from tests.training.stage2_fixtures import learning_setup
from tests.training.test_stage2_learning import EVAL_ENVS, EVAL_SEED, EVAL_STEPS
from training.config import load_stage2_config
from training.tasks.stage2_env import make_stage2_env
from training.tasks.stage2_runner import build_stage2_runner, stage1_action_map

ITERATIONS = 80
CFG = {"seed": 4, "networks": {"planner_hidden_dims": [128, 128],
                               "critic_hidden_dims": [128, 128], "init_noise_std": 0.3},
       "ppo": {"num_steps_per_env": 24, "num_learning_epochs": 5, "num_mini_batches": 2,
               "learning_rate": 1e-3}}  # fmt: skip


def task_return(actor, cfg, model, env_cfg) -> float:
    scale, offset = stage1_action_map()
    env = make_stage2_env(cfg, num_envs=EVAL_ENVS, seed=EVAL_SEED, action_mode="joint",
                          action_scale=scale, action_offset=offset, threads=2, model_cfg=model,
                          env_cfg=env_cfg)  # fmt: skip
    try:
        obs = env.get_observations()
        alive = np.ones(EVAL_ENVS, dtype=bool)
        total = np.zeros(EVAL_ENVS)
        with torch.no_grad():
            for _ in range(EVAL_STEPS):
                obs, rew, done, _ = env.step(actor(obs))
                total += np.where(alive, rew.numpy(), 0.0)
                alive &= ~done.numpy()
        return float(total.mean())
    finally:
        env.close()


@pytest.mark.slow
def test_direct_ppo_improves_task_return():
    model, env_cfg = learning_setup()
    cfg = load_stage2_config(overrides=CFG)
    runner = build_stage2_runner(cfg, method="direct-ppo", out=None, num_envs=16, threads=2,
                                 model_cfg=model, env_cfg=env_cfg)  # fmt: skip
    actor = runner.alg.get_policy()
    t0 = time.perf_counter()
    before = task_return(actor, cfg, model, env_cfg)
    runner.learn_to(ITERATIONS, progress=False)
    after = task_return(actor, cfg, model, env_cfg)
    runner.env.close()
    print(f"\ndirect PPO task return over {EVAL_STEPS} steps: {before:.2f} (untrained) -> "
          f"{after:.2f} after {ITERATIONS} iterations; {time.perf_counter() - t0:.0f} s")
    assert after > before + 0.1 * abs(before) + 1.0  # measured 24.02 -> 40.08
