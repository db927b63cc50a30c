"""Direct PPO learns (on CPU): joint-space actions (Stage 1's action map), the planner's
observation plus proprioception, no motion prior; 60 PPO iterations on 16 worlds raise the
same pre-contact racket-shuttle return as the Stage 2 test, in the same setting and seeds."""

from __future__ import annotations

import time

import pytest

from tests.training.test_stage2_learning import CFG, ITERATIONS, NUM_ENVS, evaluate, learning_setup
from training.config import load_stage2_config
from training.tasks.stage2_runner import build_stage2_runner, stage1_action_map


@pytest.mark.slow
def test_direct_ppo_improves_pre_contact_reward():
    model, env_cfg = learning_setup()
    cfg = load_stage2_config(overrides={**CFG, "networks": {
        "planner_hidden_dims": [128, 128], "critic_hidden_dims": [128, 128],
        "init_noise_std": 0.3}})  # fmt: skip
    runner = build_stage2_runner(cfg, method="direct-ppo", out=None, num_envs=NUM_ENVS,
                                 threads=2, model_cfg=model, env_cfg=env_cfg)  # fmt: skip
    scale, offset = stage1_action_map()
    kw = {"action_mode": "joint", "action_scale": scale, "action_offset": offset}
    actor = runner.alg.get_policy()
    t0 = time.perf_counter()
    curve = [(0, *evaluate(actor, cfg, None, model, env_cfg, **kw))]
    runner.learn_to(ITERATIONS, progress=False)
    curve.append((ITERATIONS, *evaluate(actor, cfg, None, model, env_cfg, **kw)))
    runner.env.close()
    print(f"\ndirect PPO (iteration, racket-distance return, closest distance m): "
          f"{[(k, round(v, 2), round(d, 3)) for k, v, d in curve]}; "
          f"{time.perf_counter() - t0:.0f} s")
    (_, before, _), (_, after, _) = curve
    assert after > 1.2 * before and after > before + 0.5
