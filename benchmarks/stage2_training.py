"""Stage 2 training throughput: the Stage 2 env step against Stage 1's and against the raw
``mujoco.rollout`` physics of the same worlds (ratios measured in one run), and the cost of the
planner + frozen low-level inference per policy step.

Figures (CPU, 32 worlds, 2 rollout threads): policy steps x worlds per second of the Stage 2
``TaskVecEnv`` (planner actions z = 0 through a Stage 1-sized frozen low level), of the Stage 1
``TaskVecEnv`` (zero actions), and of ``mujoco.rollout`` alone stepping the env's model for the
same 20 physics steps per policy step; the planner MLP (stage2.yaml sizes, torch, one thread)
and the frozen low-level MLP (stage1.yaml sizes, torch, one thread) per policy step of 32 worlds.
A random-weight low level of Stage 1's architecture stands in for a trained one (the cost does
not depend on the weights).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
import torch
from mujoco import rollout

from benchmarks.registry import Figure, benchmark

NUM_WORLDS = 32
STEPS = 20


def _env_rate(env, steps: int, actions: torch.Tensor) -> float:
    env.step(actions)  # warm-up
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step(actions)
    return steps * env.num_envs / (time.perf_counter() - t0)


def _stage1_sized_low_level(path: Path) -> Path:
    from hb_drake.models import JOINT_NAMES, robot_table
    from hb_drake.policies.checkpoint import build_torch_mlp, save_policy_checkpoint
    from hb_drake.policies.observation_terms import obs_names
    from training.config import load_stage1_config
    from training.tasks.stage1 import CONTEXT_GROUPS, action_scale_rad

    net = load_stage1_config().networks
    names = [f"z/{i}" for i in range(net.latent_dim)] + obs_names(CONTEXT_GROUPS)
    arch = {"input_dim": len(names), "output_dim": 29,
            "hidden_dims": list(net.policy_hidden_dims), "activation": net.activation,
            "output_activation": "identity"}  # fmt: skip
    torch.manual_seed(0)
    mlp = build_torch_mlp(arch)
    for p in mlp.parameters():
        p.data.mul_(0.01)  # small outputs: the robot holds the offset posture
    return save_policy_checkpoint(path, kind="low_level", network=mlp, arch=arch,
                                  obs_names=names, obs_mean=np.zeros(len(names)),
                                  obs_std=np.ones(len(names)),
                                  action_scale=action_scale_rad(0.25, 0.25),
                                  action_offset=robot_table().home_q_rad(),
                                  joint_names=JOINT_NAMES, policy_rate_hz=50.0,
                                  physics_rate_hz=1000.0, latent_dim=net.latent_dim)


@benchmark("stage2_training")
def stage2_training() -> list[Figure]:
    from training.config import load_stage1_config, load_stage2_config
    from training.networks.frozen_low_level import FrozenLowLevel
    from training.tasks.stage1_env import make_stage1_env
    from training.tasks.stage2_env import make_stage2_env
    from training.tasks.stage2_runner import build_stage2_runner

    torch.set_num_threads(1)
    tmp = Path(tempfile.mkdtemp(prefix="stage2_bench_"))
    low = FrozenLowLevel(_stage1_sized_low_level(tmp / "low_level.npz"))
    cfg2 = load_stage2_config()
    env2 = make_stage2_env(cfg2, num_envs=NUM_WORLDS, seed=0, low_level=low, threads=2)
    worlds = env2.worlds
    model, decimation = worlds.model, worlds.decimation
    state = worlds.backend.states()
    stage2 = _env_rate(env2, STEPS, torch.zeros(NUM_WORLDS, 8))
    # inference: the frozen low level and the planner (both torch) on the same worlds
    from training.tasks.stage2_terms import robot_state_groups

    terms = robot_state_groups(worlds, env2.task.home_q)
    terms["last_action"] = np.zeros((NUM_WORLDS, 29))
    z = np.zeros((NUM_WORLDS, 8))
    t0 = time.perf_counter()
    for _ in range(50):
        low.act(z, terms)
    low_s = (time.perf_counter() - t0) / 50
    env2.close()
    runner = build_stage2_runner(cfg2, method="planner", out=None, num_envs=NUM_WORLDS,
                                 threads=2, low_level=low)  # fmt: skip
    actor = runner.alg.get_policy()
    obs = runner.env.get_observations()
    with torch.no_grad():
        actor(obs)
        t0 = time.perf_counter()
        for _ in range(50):
            actor(obs)
        planner_s = (time.perf_counter() - t0) / 50
    runner.env.close()

    env1 = make_stage1_env(load_stage1_config(), num_envs=NUM_WORLDS, seed=0, threads=2)
    stage1 = _env_rate(env1, STEPS, torch.zeros(NUM_WORLDS, env1.num_actions))
    env1.close()

    # raw physics: the env's model, the same worlds' states, 20 physics steps per policy step
    control = np.tile(worlds.joint_targets_rad[:, None, :], (1, decimation, 1))
    datas = [mujoco.MjData(model) for _ in range(2)]
    with rollout.Rollout(nthread=2) as r:
        r.rollout(model, datas, state, control)
        t0 = time.perf_counter()
        for _ in range(STEPS):
            r.rollout(model, datas, state, control)
        raw = STEPS * NUM_WORLDS / (time.perf_counter() - t0)
    return [
        Figure(f"Stage 2 env, {NUM_WORLDS} worlds (policy steps x worlds/s)", stage2, "steps/s"),
        Figure(f"Stage 1 env, {NUM_WORLDS} worlds", stage1, "steps/s"),
        Figure("raw mujoco.rollout, 20 physics steps per policy step", raw, "steps/s"),
        Figure("Stage 2 / Stage 1 env rate", stage2 / stage1, "x"),
        Figure("Stage 2 env / raw rollout", stage2 / raw, "x"),
        Figure(f"frozen low level (torch, 1 thread, {NUM_WORLDS} worlds) per policy step",
               low_s * 1e3,
               "ms", "stage1.yaml policy_hidden_dims"),
        Figure(f"planner (torch, 1 thread, {NUM_WORLDS} worlds) per policy step",
               planner_s * 1e3, "ms", "stage2.yaml planner_hidden_dims"),
        Figure("planner + low level per world-step", (low_s + planner_s) / NUM_WORLDS * 1e6,
               "us"),
    ]  # fmt: skip
