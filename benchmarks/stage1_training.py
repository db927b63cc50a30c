"""Stage 1 training throughput: env steps with the Stage 1 task, PPO update cost, and what a
full-scale run would take at those rates.

Figures (CPU, measured in this run): policy steps x worlds per second of the Stage 1
``TaskVecEnv`` (zero actions, all clips, 64 worlds) and the share of it spent in physics (the
rest is the task's NumPy work and the VecEnv), the PPO update time per iteration with the
configured networks at a 64-world batch, and the time a full ``stage1.yaml`` run
(``training.num_envs`` x ``ppo.num_steps_per_env`` x ``training.iterations`` samples) needs at
the measured CPU sample rate. The GPU figure is a projection from mjlab's reported G1 tracking
rate (about 125K policy steps/s on one RTX 5090 at 4,096 envs, mjlab's published G1
motion-tracking figure), not a measurement.
"""

from __future__ import annotations

import time

import numpy as np
import torch

from benchmarks.registry import Figure, benchmark

NUM_WORLDS = 64
STEPS = 30
MJLAB_GPU_POLICY_STEPS_PER_S = 1.25e5  # mjlab's published G1 motion tracking, one RTX 5090


def _rate_and_physics_share(env, steps: int) -> tuple[float, float]:
    """Policy steps x worlds per second of ``env`` and the share of the step spent in the
    worlds' physics call (the rest is the task, the VecEnv and tensor conversion)."""
    worlds = env.worlds
    inner = worlds.step
    spent_physics = [0.0]

    def timed(targets):
        t0 = time.perf_counter()
        inner(targets)
        spent_physics[0] += time.perf_counter() - t0

    worlds.step = timed
    a = torch.zeros(env.num_envs, env.num_actions)
    env.step(a)  # warm-up (buffers)
    spent_physics[0] = 0.0
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step(a)
    total = time.perf_counter() - t0
    worlds.step = inner
    return steps * env.num_envs / total, spent_physics[0] / total


@benchmark("stage1_training")
def stage1_training() -> list[Figure]:
    from training.config import load_stage1_config
    from training.tasks.stage1_env import make_stage1_env
    from training.train import build_runner

    cfg = load_stage1_config()
    torch.set_num_threads(1)
    env = make_stage1_env(cfg, num_envs=NUM_WORLDS, seed=0, threads=2)
    stage1, physics_share = _rate_and_physics_share(env, STEPS)
    env.close()
    runner = build_runner(cfg, out=None, num_envs=NUM_WORLDS, device="cpu", threads=2)
    alg = runner.alg
    obs = runner.env.get_observations()
    with torch.inference_mode():
        for _ in range(cfg.ppo.num_steps_per_env):  # fill the storage (random transitions)
            alg.act(obs)
            alg.process_env_step(obs, torch.zeros(NUM_WORLDS), torch.zeros(NUM_WORLDS,
                                                                         dtype=torch.bool), {})
        alg.compute_returns(obs)
    t0 = time.perf_counter()
    alg.update()
    update_s = time.perf_counter() - t0
    runner.env.close()
    samples = cfg.training.num_envs * cfg.ppo.num_steps_per_env * cfg.training.iterations
    iter_samples = NUM_WORLDS * cfg.ppo.num_steps_per_env
    cpu_iter_s = iter_samples / stage1 + update_s
    cpu_rate = iter_samples / cpu_iter_s
    return [
        Figure("Stage 1 env, 64 worlds (policy steps x worlds/s)", stage1, "steps/s"),
        Figure("share of the env step in physics (mujoco.rollout + shuttle)", physics_share,
               "", f"task + VecEnv overhead {1.0 / physics_share:.2f}x"),
        Figure("PPO update, configured nets, 64 x 24 samples", update_s, "s"),
        Figure("CPU training rate (collect + update)", cpu_rate, "samples/s"),
        Figure("full stage1.yaml run: samples", samples, "samples",
               f"{cfg.training.num_envs} envs x {cfg.ppo.num_steps_per_env} x "
               f"{cfg.training.iterations} it"),
        Figure("full run on this CPU", samples / cpu_rate / 86400.0, "days"),
        Figure("full run at mjlab's GPU rate (projection)",
               samples / MJLAB_GPU_POLICY_STEPS_PER_S / 3600.0, "hours",
               "125K policy steps/s, one RTX 5090 (mjlab)"),
    ]  # fmt: skip
