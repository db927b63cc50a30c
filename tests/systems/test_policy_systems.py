"""PlannerPolicy / LowLevelPolicy / JointPolicy: ports, ticks against a hand-built observation,
refusals."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hb_drake.config import load_config
from hb_drake.models import JOINT_NAMES
from hb_drake.models.drake_plant import set_home_state
from hb_drake.models.robot_table import robot_table
from hb_drake.policies.checkpoint import CheckpointMismatch, build_torch_mlp, save_policy_checkpoint
from hb_drake.policies.observation_layouts import JOINT_POLICY_GROUPS, PLANNER_STATE_GROUPS
from hb_drake.policies.observation_terms import obs_names
from hb_drake.systems.joint_policy import JointPolicy
from hb_drake.systems.low_level_policy import LowLevelPolicy
from hb_drake.systems.planner_policy import PlannerPolicy

CFG = load_config()


def _ckpt(path, kind, groups, out_dim, rate=50.0, out_act="identity", scale=0.5, offset=None,
          latent_dim=8, method=""):  # fmt: skip
    names = obs_names(groups, latent_dim)
    torch.manual_seed(7)
    arch = {"input_dim": len(names), "output_dim": out_dim, "hidden_dims": [16],
            "activation": "elu", "output_activation": out_act}  # fmt: skip
    net = build_torch_mlp(arch).double()
    rng = np.random.default_rng(2)
    mean, std = rng.normal(size=len(names)) * 0.1, rng.uniform(0.5, 2.0, len(names))
    save_policy_checkpoint(path, kind=kind, network=net, arch=arch, obs_names=names,
                           obs_mean=mean, obs_std=std, action_scale=scale,
                           action_offset=np.zeros(out_dim) if offset is None else offset,
                           joint_names=JOINT_NAMES, policy_rate_hz=rate, physics_rate_hz=1000.0,
                           latent_dim=latent_dim, method=method)  # fmt: skip

    def reference(obs):
        with torch.no_grad():
            return net(torch.as_tensor((obs - mean) / std)).numpy()

    return reference


def _robot_state(plant, handles):
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, handles, (-2.5, 0.3), 0.2)
    q = plant.GetPositions(ctx).copy()
    v = np.random.default_rng(0).normal(size=plant.num_velocities()) * 0.1
    qi = handles.joint_position_indices(plant)
    q[qi] += np.linspace(-0.1, 0.1, 29)
    plant.SetPositions(ctx, q)
    plant.SetVelocities(ctx, v)
    return ctx, plant.GetPositionsAndVelocities(ctx, handles.model_instance)


def test_low_level_tick_matches_hand_built_observation(drake_plant, tmp_path):
    plant, _, handles, _ = drake_plant
    home = robot_table().home_q_rad()
    ref = _ckpt(tmp_path / "ll.npz", "low_level", ("z", "joint_pos_rel", "joint_vel",
                                                    "projected_gravity_B", "last_action"), 29,
                offset=home)  # fmt: skip
    pol = LowLevelPolicy(plant, handles, tmp_path / "ll.npz", CFG.sim)
    ctx = pol.CreateDefaultContext()
    np.testing.assert_allclose(pol.GetOutputPort("joint_targets").Eval(ctx), home)
    pctx, x = _robot_state(plant, handles)
    z = np.linspace(-0.8, 0.8, 8)
    pol.GetInputPort("z").FixValue(ctx, z)
    pol.GetInputPort("robot_state").FixValue(ctx, x)
    ctx.SetDiscreteState(pol.EvalUniquePeriodicDiscreteUpdate(ctx))
    qj = plant.GetPositions(pctx)[handles.joint_position_indices(plant)]
    vj = plant.GetVelocities(pctx)[handles.joint_velocity_indices(plant)]
    R_WB = plant.EvalBodyPoseInWorld(pctx, handles.pelvis).rotation().matrix()
    obs = np.concatenate([z, qj - home, vj, R_WB.T @ [0, 0, -1.0], np.zeros(29)])
    a1 = ref(obs)
    np.testing.assert_allclose(pol.GetOutputPort("joint_targets").Eval(ctx), home + 0.5 * a1,
                               atol=1e-10)  # fmt: skip
    ds = pol.GetOutputPort("desired_state").Eval(ctx)
    np.testing.assert_allclose(ds, np.concatenate([home + 0.5 * a1, np.zeros(29)]), atol=1e-10)
    np.testing.assert_allclose(pol.GetOutputPort("latent").Eval(ctx), z)
    # second tick: last_action is the first tick's raw output
    ctx.SetDiscreteState(pol.EvalUniquePeriodicDiscreteUpdate(ctx))
    obs[-29:] = a1
    np.testing.assert_allclose(pol.GetOutputPort("joint_targets").Eval(ctx), home + 0.5 * ref(obs),
                               atol=1e-10)  # fmt: skip


def test_planner_output_z(drake_plant, tmp_path):
    plant, _, handles, _ = drake_plant
    ref = _ckpt(tmp_path / "pl.npz", "planner", ("planner_obs", "base_ang_vel_B",
                                                 "base_heading_C"), 8, out_act="tanh",
                scale=1.0)  # fmt: skip
    pol = PlannerPolicy(plant, handles, tmp_path / "pl.npz", CFG.sim)
    ctx = pol.CreateDefaultContext()
    pctx, x = _robot_state(plant, handles)
    p_obs = np.random.default_rng(5).normal(size=35)
    pol.GetInputPort("planner_observation").FixValue(ctx, p_obs)
    pol.GetInputPort("robot_state").FixValue(ctx, x)
    R_WB = plant.EvalBodyPoseInWorld(pctx, handles.pelvis).rotation().matrix()
    w_W = plant.EvalBodySpatialVelocityInWorld(pctx, handles.pelvis).rotational()
    heading = R_WB[:2, 0] / np.linalg.norm(R_WB[:2, 0])
    np.testing.assert_allclose(heading, [np.cos(0.2), np.sin(0.2)], atol=1e-9)
    obs = np.concatenate([p_obs, R_WB.T @ w_W, heading])
    z = pol.GetOutputPort("z").Eval(ctx)
    np.testing.assert_allclose(z, ref(obs), atol=1e-10)
    assert np.all(np.abs(z) <= 1.0)


def test_mismatched_checkpoints_are_refused(drake_plant, tmp_path):
    plant, _, handles, _ = drake_plant
    _ckpt(tmp_path / "fast.npz", "low_level", ("z", "joint_pos"), 29, rate=100.0)
    with pytest.raises(CheckpointMismatch,
                       match=r"policy_rate_hz: checkpoint 100.0 Hz, runtime 50.0"):
        LowLevelPolicy(plant, handles, tmp_path / "fast.npz", CFG.sim)
    _ckpt(tmp_path / "pl.npz", "planner", ("planner_obs",), 8)
    with pytest.raises(CheckpointMismatch,
                       match="kind: checkpoint is 'planner', runtime needs 'low_level'"):
        LowLevelPolicy(plant, handles, tmp_path / "pl.npz", CFG.sim)
    _ckpt(tmp_path / "pl2.npz", "planner", ("planner_obs", "last_action"), 8)
    with pytest.raises(CheckpointMismatch, match="can read only groups"):
        PlannerPolicy(plant, handles, tmp_path / "pl2.npz", CFG.sim)


def _joint_ckpt(path, groups=JOINT_POLICY_GROUPS, **kw):
    return _ckpt(path, "joint_policy", groups, 29, offset=robot_table().home_q_rad(),
                 latent_dim=0, method="direct-ppo", **kw)  # fmt: skip


def test_joint_policy_ticks_on_planner_observation_state_and_last_action(drake_plant, tmp_path):
    plant, _, handles, _ = drake_plant
    home = robot_table().home_q_rad()
    ref = _joint_ckpt(tmp_path / "jp.npz")
    pol = JointPolicy(plant, handles, tmp_path / "jp.npz", CFG.sim)
    ctx = pol.CreateDefaultContext()
    np.testing.assert_allclose(pol.GetOutputPort("joint_targets").Eval(ctx), home)
    pctx, x = _robot_state(plant, handles)
    p_obs = np.random.default_rng(5).normal(size=35)
    pol.GetInputPort("planner_observation").FixValue(ctx, p_obs)
    pol.GetInputPort("robot_state").FixValue(ctx, x)
    R_WB = plant.EvalBodyPoseInWorld(pctx, handles.pelvis).rotation().matrix()
    V_W = plant.EvalBodySpatialVelocityInWorld(pctx, handles.pelvis)
    qj = plant.GetPositions(pctx)[handles.joint_position_indices(plant)]
    vj = plant.GetVelocities(pctx)[handles.joint_velocity_indices(plant)]
    obs = np.concatenate([p_obs, R_WB.T @ V_W.translational(), R_WB.T @ V_W.rotational(),
                          R_WB.T @ [0, 0, -1.0], qj - home, vj, np.zeros(29)])  # fmt: skip
    np.testing.assert_allclose(pol.GetOutputPort("observation").Eval(ctx), obs, atol=1e-12)
    ctx.SetDiscreteState(pol.EvalUniquePeriodicDiscreteUpdate(ctx))
    a1 = ref(obs)
    np.testing.assert_allclose(pol.GetOutputPort("joint_targets").Eval(ctx), home + 0.5 * a1,
                               atol=1e-10)  # fmt: skip
    np.testing.assert_allclose(pol.GetOutputPort("desired_state").Eval(ctx),
                               np.concatenate([home + 0.5 * a1, np.zeros(29)]), atol=1e-10)
    # the next observation holds the first tick's raw action as its last action
    obs[-29:] = a1
    np.testing.assert_allclose(pol.GetOutputPort("observation").Eval(ctx), obs, atol=1e-12)
    ctx.SetDiscreteState(pol.EvalUniquePeriodicDiscreteUpdate(ctx))
    np.testing.assert_allclose(pol.GetOutputPort("joint_targets").Eval(ctx), home + 0.5 * ref(obs),
                               atol=1e-10)  # fmt: skip


def test_joint_policy_refuses_another_layout_or_kind(drake_plant, tmp_path):
    plant, _, handles, _ = drake_plant
    _joint_ckpt(tmp_path / "no_last.npz", groups=("planner_obs", *PLANNER_STATE_GROUPS))
    with pytest.raises(CheckpointMismatch, match=r"missing from checkpoint \['last_action/"):
        JointPolicy(plant, handles, tmp_path / "no_last.npz", CFG.sim)
    _joint_ckpt(tmp_path / "order.npz", groups=("last_action", "planner_obs",
                                                *PLANNER_STATE_GROUPS))  # fmt: skip
    with pytest.raises(CheckpointMismatch, match="same names, different order: first "
                                                 "difference at index 0"):
        JointPolicy(plant, handles, tmp_path / "order.npz", CFG.sim)
    _ckpt(tmp_path / "ll.npz", "low_level", ("planner_obs", *PLANNER_STATE_GROUPS,
                                             "last_action"), 29)  # fmt: skip
    with pytest.raises(CheckpointMismatch,
                       match="kind: checkpoint is 'low_level', runtime needs 'joint_policy'"):
        JointPolicy(plant, handles, tmp_path / "ll.npz", CFG.sim)
