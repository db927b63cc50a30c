"""Stage 1 learns: on one clip with 16 worlds, 30 PPO iterations on CPU raise the
deterministic policy's tracking return clearly above the untrained policy's, same seeds.

The figure: r_track (weighted tracking terms, max 6.5 per step) summed over 50 policy steps
(1 s) from 16 fixed seeded starts, 0 after a fall (``training.tasks.stage1_eval``).
Measured on a 2-core machine shared with other jobs (2026-12-24): 68.6 untrained -> 76.9,
84.7, 90.5 after 10, 20, 30 iterations (x1.32; survival over the horizon 25 % -> 44 %), 14-110 s.
The asserted margin (x1.15 and +10) leaves room for float differences between machines; the
run itself is seeded and repeats exactly here.
"""

from __future__ import annotations

import time

import pytest

from training.config import load_stage1_config
from training.tasks.stage1 import select_clips
from training.tasks.stage1_env import make_stage1_env
from training.tasks.stage1_eval import evaluate_tracking
from training.train import build_runner

pytestmark = pytest.mark.slow  # a learning run (30 PPO iterations)

SMALL = {
    "seed": 1,
    "task": {"clips": ["forehand_clear"]},
    "networks": {"policy_hidden_dims": [128, 128], "critic_hidden_dims": [128, 128],
                 "encoder_hidden_dims": [64, 64], "init_noise_std": 0.5},
    "ppo": {"num_steps_per_env": 24, "num_learning_epochs": 4, "num_mini_batches": 2},
}  # fmt: skip
ITERATIONS = 30
NUM_ENVS = 16
EVAL_ENVS, EVAL_HORIZON, EVAL_SEED = 16, 50, 123


def test_stage1_tracking_improves_on_cpu():
    cfg = load_stage1_config(overrides=SMALL)
    clips = select_clips(cfg)
    runner = build_runner(cfg, out=None, num_envs=NUM_ENVS, device="cpu", threads=2,
                          clips=clips)  # fmt: skip

    def evaluate():
        w = runner.env.worlds  # the same model and env config as training
        env = make_stage1_env(cfg, num_envs=EVAL_ENVS, seed=EVAL_SEED, threads=2, clips=clips,
                              model_cfg=w.cfg, env_cfg=w.env_cfg)
        try:
            return evaluate_tracking(runner.alg.get_policy(), env, EVAL_HORIZON)
        finally:
            env.close()

    t0 = time.perf_counter()
    before = evaluate()
    curve = [(0, before.mean_track_return)]
    for k in range(10, ITERATIONS + 1, 10):
        runner.learn_to(k, progress=False)
        curve.append((k, evaluate().mean_track_return))
    after = evaluate()
    runner.env.close()
    elapsed = time.perf_counter() - t0
    print(f"\nstage 1 learning curve (iteration, tracking return over {EVAL_HORIZON} steps): "
          f"{[(k, round(v, 1)) for k, v in curve]}; survival {before.survived_fraction:.2f} -> "
          f"{after.survived_fraction:.2f}; {elapsed:.0f} s")  # fmt: skip
    assert after.mean_track_return > 1.15 * before.mean_track_return
    assert after.mean_track_return > before.mean_track_return + 10.0
