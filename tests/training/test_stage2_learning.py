"""Stage 2 learns (on CPU): a planner over a small fixture low level (z steers the right arm,
``stage2_fixtures.arm_low_level``) raises its pre-contact racket-shuttle reward and brings the
racket closer to the incoming shuttle over 120 PPO iterations on 16 worlds, against the
untrained planner from the same seeds.

The setting keeps every episode informative on a CPU budget: the first serve comes at once
(0-50 ms after reset) with 0.9-1.0 s flights, so the shuttle reaches the robot before the
fixture (which holds the home posture and sags) falls; episodes are 1.4 s. The figure: the
deterministic planner's racket_distance term exp(-d^2 / sigma) summed over 70 steps of 16 fixed
seeded worlds, and the mean closest racket-shuttle distance of the serve's incoming flight.
The run is seeded and repeats exactly here. Measured (2026-12-24, 2 cores, ~70 s): return
4.86 -> 5.73 (iteration 20) -> 7.56 (40) -> 9.34 (60) -> 14.27 (80) -> 13.66 (100) -> 14.15
(120); closest distance 1.007 -> 0.83 -> 0.903 -> 0.817 -> 0.449 -> 0.343 -> 0.283 m. The
curve is not monotonic before ~80 iterations, hence 120: with the training seed 5 or 6 in
place of 4 the run passes too (return 6.15 -> 11.29 and 6.82 -> 11.04, distance 0.847 ->
0.467 and 0.662 -> 0.347 m), where at 60 iterations neither of them did.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import torch

from tests.training.stage2_fixtures import arm_low_level, learning_setup
from training.config import load_stage2_config
from training.networks.frozen_low_level import FrozenLowLevel
from training.tasks.stage2_env import make_stage2_env
from training.tasks.stage2_runner import build_stage2_runner

ITERATIONS, NUM_ENVS, EVAL_ENVS, EVAL_STEPS, EVAL_SEED = 120, 16, 16, 70, 321
CFG = {
    "seed": 4,
    # the objective alone: the fixture holds the home posture and sags whatever z does, so the
    # posture penalties and the alive bonus would only add noise to the advantages
    "rewards": {"pre_contact": {"racket_distance": {"weight": 10.0, "sigma": 1.0}},
                "alive": 0.0, "jump": {"needless_jump": {"weight": 0.0, "sigma": 1.0}},
                "regularization": {k: 0.0 for k in (
                    "upright", "base_height", "prolonged_contact", "action_rate",
                    "joint_limits", "self_collision", "rapid_stepping")}},
    "networks": {"planner_hidden_dims": [64, 64], "critic_hidden_dims": [128, 128],
                 "init_noise_std": 0.5},
    "ppo": {"num_steps_per_env": 24, "num_learning_epochs": 5, "num_mini_batches": 2,
            "learning_rate": 1e-3},
}  # fmt: skip


def evaluate(actor, cfg, low_level, model, env_cfg, **env_kw) -> tuple[float, float]:
    """(pre-contact racket-distance return, mean closest racket-shuttle distance (m) of the
    serve's incoming flight) of the deterministic planner, first episode of each world."""
    env = make_stage2_env(cfg, num_envs=EVAL_ENVS, seed=EVAL_SEED, low_level=low_level,
                          threads=2, model_cfg=model, env_cfg=env_cfg, **env_kw)  # fmt: skip
    try:
        obs = env.get_observations()
        alive = np.ones(EVAL_ENVS, dtype=bool)
        total = np.zeros(EVAL_ENVS)
        closest = np.full(EVAL_ENVS, np.inf)
        with torch.no_grad():
            for _ in range(EVAL_STEPS):
                obs, _, done, _ = env.step(actor(obs))
                raw = env.task.last_raw
                total += np.where(alive, raw["pre_contact/racket_distance"], 0.0)
                d = np.where(alive & raw["incoming"], raw["racket_shuttle_m"], np.inf)
                closest = np.minimum(closest, d)
                alive &= ~done.numpy()
        return float(total.mean()), float(np.mean(closest[np.isfinite(closest)]))
    finally:
        env.close()


@pytest.mark.slow
def test_stage2_planner_improves_pre_contact_reward(tmp_path):
    model, env_cfg = learning_setup()
    cfg = load_stage2_config(overrides=CFG)
    low_level = FrozenLowLevel(arm_low_level(tmp_path / "low_level.npz"))
    runner = build_stage2_runner(cfg, method="planner", out=None, num_envs=NUM_ENVS, threads=2,
                                 low_level=low_level, model_cfg=model, env_cfg=env_cfg)
    actor = runner.alg.get_policy()
    t0 = time.perf_counter()
    curve = [(0, *evaluate(actor, cfg, low_level, model, env_cfg))]
    for k in range(20, ITERATIONS + 1, 20):
        runner.learn_to(k, progress=False)
        curve.append((k, *evaluate(actor, cfg, low_level, model, env_cfg)))
    runner.env.close()
    print(f"\nstage 2 learning curve (iteration, pre-contact racket-distance return, closest "
          f"racket-shuttle distance m): {[(k, round(v, 2), round(d, 3)) for k, v, d in curve]}; "
          f"{time.perf_counter() - t0:.0f} s")
    (_, before, d_before), (_, after, d_after) = curve[0], curve[-1]
    # The objective (the pre-contact racket-distance return) and the closest distance, which the
    # return rewards only through exp(-d^2 / sigma), each by a margin.
    assert after > 1.5 * before and after > before + 2.0  # measured 4.86 -> 14.15
    assert d_after < 0.8 * d_before and d_after < d_before - 0.2  # measured 1.007 -> 0.283 m
