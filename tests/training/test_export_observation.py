"""The joint-space baselines see the same observation in the Drake runtime as in training: the
Stage 2 env's actor observation (planner, policy, last_action) against the Drake JointPolicy's
"observation" output on a context whose inputs are FixValue'd from the same world state (the
planner observation from the MocapEstimator's output, its state set to the training mocap view).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hb_drake.config import load_config
from hb_drake.models import JOINT_NAMES, robot_table
from hb_drake.policies.checkpoint import save_policy_checkpoint
from hb_drake.policies.observation_layouts import (
    PLANNER_STATE_GROUPS, joint_policy_obs_names, planner_obs_names,
)  # fmt: skip
from tests.training.stage2_fixtures import SMALL_STAGE2
from training.config import load_stage2_config
from training.tasks.stage2_env import make_stage2_env
from training.tasks.stage2_runner import actor_groups
from training.tasks.stage2_terms import PLANNER_STATE_GROUPS as TRAINING_STATE_GROUPS

NOISE_FREE = {"task": {"obs_noise": {g: 0.0 for g in TRAINING_STATE_GROUPS}}}


def test_training_and_runtime_layouts_are_one_definition():
    """The names the training env gives each method's actor are the runtime's layouts."""
    assert tuple(TRAINING_STATE_GROUPS) == PLANNER_STATE_GROUPS
    cfg = load_stage2_config(overrides=SMALL_STAGE2)
    home = robot_table().home_q_rad()
    env = make_stage2_env(cfg, num_envs=1, seed=0, action_mode="joint", action_scale=0.25,
                          action_offset=home, threads=1)  # fmt: skip
    try:
        names = env.task.observation_names()
    finally:
        env.close()
    for method, want in (("direct-ppo", joint_policy_obs_names()), ("amp", joint_policy_obs_names()),
                         ("planner", planner_obs_names()), ("style", planner_obs_names())):
        assert [n for g in actor_groups(method) for n in names[g]] == want, method


def _joint_checkpoint(path):
    names = joint_policy_obs_names()
    rng = np.random.default_rng(0)
    n = len(names)
    net = {"arch": {"input_dim": n, "output_dim": 29, "hidden_dims": [16], "activation": "elu",
                    "output_activation": "identity"},
           "state_dict": {"0.weight": rng.normal(size=(16, n)) * 0.1, "0.bias": np.zeros(16),
                          "2.weight": rng.normal(size=(29, 16)) * 0.1,
                          "2.bias": np.zeros(29)}}  # fmt: skip
    return save_policy_checkpoint(path, kind="joint_policy", method="direct-ppo", network=net,
                                  obs_names=names, obs_mean=0.0, obs_std=1.0, action_scale=0.25,
                                  action_offset=robot_table().home_q_rad(),
                                  joint_names=JOINT_NAMES, policy_rate_hz=50.0,
                                  physics_rate_hz=1000.0, latent_dim=0)  # fmt: skip


def _drake_robot_state(layout, worlds, i):
    """The plant's instance state of world ``i`` (Drake's free body: quat wxyz, p; w_W, v_W)."""
    x = np.zeros(layout.state_size)
    x[layout.p_WB] = worlds.root_pos_m[i]
    x[layout.quat_wxyz] = worlds.root_quat_wxyz[i]
    x[layout.v_WB_W] = worlds.root_linvel_mps[i]
    x[layout.w_WB_W] = worlds.root_angvel_radps[i]
    x[layout.joint_q] = worlds.joint_pos_rad[i]
    x[layout.joint_v] = worlds.joint_vel_radps[i]
    return x


def _estimator_planner_observation(estimator, mocap, i):
    """The MocapEstimator's "planner_observation" with its state set to world i's mocap view."""
    from hb_drake.systems.mocap_tracking import MocapScalarsView as _ScalarView

    ctx = estimator.CreateDefaultContext()
    xd = ctx.get_discrete_state(estimator._scalars).get_value().copy()
    s = _ScalarView(xd)
    s.base_x, s.base_y, s.base_z = mocap.base_C_m[i]
    s.base_yaw = mocap.base_yaw_rad[i]
    s.history_filled = float(mocap.filled[i])
    ctx.SetDiscreteState(estimator._scalars, xd)
    ctx.SetDiscreteState(estimator._history, mocap.history_C_m[i].ravel())
    return estimator.GetOutputPort("planner_observation").Eval(ctx)


def _drake_contexts(h, env, held_last_action):
    """One JointPolicy context per world: inputs FixValue'd from the world's state and mocap
    view, the held last action set to ``held_last_action[i]``."""
    pol, out = h.joint_policy, []
    for i in range(env.num_envs):
        ctx = pol.CreateDefaultContext()
        pol.GetInputPort("planner_observation").FixValue(
            ctx, _estimator_planner_observation(h.estimator, env.task.mocap, i))
        pol.GetInputPort("robot_state").FixValue(
            ctx, _drake_robot_state(h.layout, env.worlds, i))
        x = ctx.get_discrete_state(0).get_value().copy()
        x[:29] = held_last_action[i]
        ctx.SetDiscreteState(0, x)
        out.append(ctx)
    return out


def _assert_same_observation(h, env, contexts) -> np.ndarray:
    groups = env.task.observations(env.worlds)  # the training env's observation function
    train = np.concatenate([groups[g] for g in actor_groups("direct-ppo")], axis=-1)
    names = joint_policy_obs_names()
    for i, ctx in enumerate(contexts):
        drake = h.joint_policy.GetOutputPort("observation").Eval(ctx)
        assert drake.shape == train[i].shape == (len(names),)
        for k, name in enumerate(names):
            assert abs(drake[k] - train[i, k]) <= 1e-6, (name, drake[k], train[i, k])
    return train


@pytest.mark.parametrize("steps", [0, 7])
def test_joint_policy_observation_equals_training(tmp_path, steps):
    """Term by term, in training's order, the last action included (0 steps: the reset state,
    no shuttle frame yet; 7 steps: a filled mocap history and a non-zero last action). Then the
    Drake policy's own tick drives one env step: the raw action it holds as its last action is
    the one the env's next observation holds."""
    from hb_drake.diagrams.rally_build import build_rally_diagram

    _joint_checkpoint(tmp_path / "policy" / "joint_policy.npz")
    _, h = build_rally_diagram(load_config(), str(tmp_path / "policy"))
    cfg = load_stage2_config(overrides={**SMALL_STAGE2, **NOISE_FREE})
    env = make_stage2_env(cfg, num_envs=2, seed=4, action_mode="joint", action_scale=0.25,
                          action_offset=robot_table().home_q_rad(), threads=1)  # fmt: skip
    rng = np.random.default_rng(1)
    try:
        for _ in range(steps):
            env.step(torch.as_tensor(rng.normal(size=(2, 29)) * 0.3))
        contexts = _drake_contexts(h, env, env.task.joint_action)
        train = _assert_same_observation(h, env, contexts)
        if steps:
            assert env.task.mocap.filled.all() and np.any(train[:, -29:] != 0.0)
        held = []
        for ctx in contexts:  # the Drake tick: network on the observation, raw action held
            ctx.SetDiscreteState(h.joint_policy.EvalUniquePeriodicDiscreteUpdate(ctx))
            held.append(ctx.get_discrete_state(0).get_value()[:29].copy())
        env.step(torch.as_tensor(np.stack(held)))
        train = _assert_same_observation(h, env, _drake_contexts(h, env, held))
        np.testing.assert_array_equal(train[:, -29:], np.stack(held))
        assert np.any(np.stack(held) != 0.0)
    finally:
        env.close()
