"""TaskVecEnv speaks rsl-rl-lib's VecEnv interface: a smoke test per task, time-outs, logging,
and one real OnPolicyRunner iteration."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from training.env import BatchedWorlds, StandTask, TaskVecEnv, load_env_config


def _stand_env(n=3, **overrides) -> TaskVecEnv:
    worlds = BatchedWorlds(num_worlds=n, seed=0, env_cfg=load_env_config(overrides=overrides))
    return TaskVecEnv(worlds, StandTask(n))


def _stage1_env(n=3) -> TaskVecEnv:
    from training.config import load_stage1_config
    from training.tasks.stage1_env import make_stage1_env

    return make_stage1_env(load_stage1_config(), num_envs=n, seed=0, threads=2)


# Every task built on the env registers an env factory here: (num_worlds) -> TaskVecEnv.
TASKS = {"stand": _stand_env, "stage1": _stage1_env}


def _env(task_name="stand", n=3, **overrides) -> TaskVecEnv:
    return TASKS[task_name](n, **overrides)


@pytest.mark.parametrize("task_name", sorted(TASKS))
def test_smoke_reset_step_zeros_shapes_no_nan(task_name):
    env = _env(task_name)
    assert isinstance(env, VecEnv)
    obs = env.get_observations()
    assert isinstance(obs, TensorDict) and {"policy", "critic"} <= set(obs.keys())
    for _ in range(5):
        obs, rew, dones, extras = env.step(torch.zeros(env.num_envs, env.num_actions))
    for key in ("policy", "critic"):
        assert obs[key].shape[0] == env.num_envs and obs[key].dtype == torch.float32
        assert torch.isfinite(obs[key]).all()
    assert rew.shape == (env.num_envs,) and torch.isfinite(rew).all()
    assert dones.shape == (env.num_envs,) and dones.dtype == torch.bool
    assert extras["time_outs"].shape == (env.num_envs,)
    assert extras["time_outs"].dtype == torch.bool
    assert extras["log"] and all("/" in k for k in extras["log"])
    env.close()


def test_time_out_at_max_episode_length_resets_and_is_not_a_termination():
    env = _env(episode_length_s=0.1, serves_enabled=False)
    assert env.max_episode_length == 5
    zeros = torch.zeros(env.num_envs, env.num_actions)
    for step in range(1, 6):
        obs, _, dones, extras = env.step(zeros)
        assert bool(extras["time_outs"].all()) == (step == 5)
        assert torch.equal(dones, extras["time_outs"])
    assert torch.all(env.episode_length_buf == 0)
    assert np.all(env.worlds.time_s == 0.0)  # the worlds were reset, obs are the new episodes'
    assert "Episode_Reward/upright" in extras["log"]
    # The runner may overwrite episode_length_buf (init_at_random_ep_len); the env follows it.
    env.episode_length_buf = torch.full_like(env.episode_length_buf, 4)
    _, _, dones, extras = env.step(zeros)
    assert extras["time_outs"].all()
    env.close()


def test_on_policy_runner_runs_an_iteration(tmp_path):
    from rsl_rl.runners import OnPolicyRunner

    env = _env(n=2)
    cfg = {
        "num_steps_per_env": 4, "save_interval": 100, "obs_groups": {"actor": ["policy"],
                                                                     "critic": ["critic"]},
        "algorithm": {"class_name": "PPO", "num_learning_epochs": 1, "num_mini_batches": 1},
        "actor": {"class_name": "MLPModel", "hidden_dims": [16], "activation": "elu",
                  "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": 0.5}},
        "critic": {"class_name": "MLPModel", "hidden_dims": [16], "activation": "elu"},
    }  # fmt: skip
    runner = OnPolicyRunner(env, cfg, log_dir=None, device="cpu")
    before = [p.detach().clone() for p in runner.alg.actor.parameters()]
    runner.learn(1)
    after = list(runner.alg.actor.parameters())
    assert any(not torch.equal(a, b) for a, b in zip(after, before))  # PPO updated the actor
    assert np.all(env.worlds.time_s > 0.0)  # 4 env steps were collected
    env.close()
