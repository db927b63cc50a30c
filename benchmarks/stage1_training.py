"""Stage 1 training throughput: env steps with the Stage 1 task, PPO update cost, and what a
full-scale run would take at those rates.

Figures (CPU, measured in this run): policy steps x worlds per second of the Stage 1
``TaskVecEnv`` (zero actions, all clips, 64 worlds) next to the same env stepping the plain
``StandTask`` (the task's own overhead), the PPO update time per iteration with the
configured networks at a 64-world batch, and the time a full ``stage1.yaml`` run
(``training.num_envs`` x ``ppo.num_steps_per_env`` x ``training.iterations`` samples) needs at
the measured CPU sample rate. The GPU figure is a projection from mjlab's reported G1 tracking
rate (about 125K policy steps/s on one RTX 5090; FACTS.md), not a measurement.
"""

from __future__ import annotations

import time

import numpy as np
import torch

from benchmarks.registry import Figure, benchmark

NUM_WORLDS = 64
STEPS = 30
MJLAB_GPU_POLICY_STEPS_PER_S = 1.25e5  # FACTS.md: mjlab G1 tracking, one RTX 5090


def _rate(env, steps: int) -> float:
    a = torch.zeros(env.num_envs, env.num_actions)
    env.step(a)  # warm-up (buffers)
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step(a)
    return steps * env.num_envs / (time.perf_counter() - t0)


@benchmark("stage1_training")
def stage1_training() -> list[Figure]:
    from training.config import load_stage1_config
    from training.env import BatchedWorlds, StandTask, TaskVecEnv
    from training.tasks.stage1_env import make_stage1_env
    from training.train import build_runner

    cfg = load_stage1_config()
    torch.set_num_threads(1)
    env = make_stage1_env(cfg, num_envs=NUM_WORLDS, seed=0, threads=2)
    stage1 = _rate(env, STEPS)
    w = env.worlds
    stand_env = TaskVecEnv(BatchedWorlds(w.cfg, NUM_WORLDS, seed=0, threads=2,
                                         env_cfg=w.env_cfg), StandTask(NUM_WORLDS))  # fmt: skip
    stand = _rate(stand_env, STEPS)
    env.close()
    stand_env.close()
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
        Figure("same worlds, StandTask (policy steps x worlds/s)", stand, "steps/s",
               f"Stage 1 task overhead {stand / stage1:.2f}x"),
        Figure("PPO update, configured nets, 64 x 24 samples", update_s, "s"),
        Figure("CPU training rate (collect + update)", cpu_rate, "samples/s"),
        Figure("full stage1.yaml run: samples", samples, "samples",
               f"{cfg.training.num_envs} envs x {cfg.ppo.num_steps_per_env} x "
               f"{cfg.training.iterations} it"),
        Figure("full run on this CPU", samples / cpu_rate / 86400.0, "days"),
        Figure("full run at mjlab's GPU rate (projection)",
               samples / MJLAB_GPU_POLICY_STEPS_PER_S / 3600.0, "hours",
               "125K policy steps/s, one RTX 5090 (FACTS.md)"),
    ]  # fmt: skip
