"""Inverse-dynamics feedforward: the torques Drake's dynamics need, the MuJoCo control that
gives the same actuator law, and a swing tracked better than by PD alone."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from hb_drake.config import load_config
from hb_drake.control.feedforward import (UPPER_BODY, InverseDynamicsFeedforward,
                                          mujoco_ctrl_with_feedforward)  # fmt: skip
from hb_drake.models.drake_plant import add_g1_racket, set_home_state
from hb_drake.models.robot_table import NUM_JOINTS


@pytest.fixture(scope="module")
def rig():
    cfg = load_config()
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    handles = add_g1_racket(plant, sg, cfg)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, handles, base_xy_m=cfg.robot.base_xy_m)
    x = plant.GetPositionsAndVelocities(ctx, handles.model_instance)
    return plant, handles, ctx, x


def test_static_feedforward_is_minus_gravity_on_the_upper_body(rig):
    plant, handles, ctx, x = rig
    ff = InverseDynamicsFeedforward(plant, handles)
    q_d = plant.GetPositions(ctx)[handles.joint_position_indices(plant)]
    z = np.zeros(NUM_JOINTS)
    tau = ff.torque(x, q_d, z, z)
    g = plant.CalcGravityGeneralizedForces(ctx)[handles.joint_velocity_indices(plant)]
    np.testing.assert_allclose(tau[UPPER_BODY], -g[UPPER_BODY], atol=1e-9)
    assert np.all(tau[:12] == 0.0)
    assert np.max(np.abs(tau[UPPER_BODY])) > 0.5  # the arms do weigh something


def test_feedforward_matches_the_equations_of_motion(rig):
    """tau = M vdot + C v - tau_g on the upper-body rows (base at rest, not accelerating)."""
    plant, handles, ctx, x = rig
    rng = np.random.default_rng(3)
    ff = InverseDynamicsFeedforward(plant, handles)
    qi, vi = handles.joint_position_indices(plant), handles.joint_velocity_indices(plant)
    q_d = plant.GetPositions(ctx)[qi] + rng.uniform(-0.2, 0.2, NUM_JOINTS)
    v_d, a_d = rng.uniform(-2, 2, NUM_JOINTS), rng.uniform(-20, 20, NUM_JOINTS)
    tau = ff.torque(x, q_d, v_d, a_d)
    c = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(c, handles.model_instance, x)
    q = plant.GetPositions(c)
    q[qi] = q_d
    v = np.zeros(plant.num_velocities())
    v[vi] = v_d
    plant.SetPositions(c, q)
    plant.SetVelocities(c, v)
    vdot = np.zeros(plant.num_velocities())
    vdot[vi] = a_d
    rhs = (plant.CalcMassMatrix(c) @ vdot + plant.CalcBiasTerm(c)
           - plant.CalcGravityGeneralizedForces(c))[vi]  # fmt: skip
    np.testing.assert_allclose(tau[UPPER_BODY], rhs[UPPER_BODY], rtol=1e-9, atol=1e-8)


def test_mujoco_control_gives_drakes_pd_plus_feedforward():
    rng = np.random.default_rng(0)
    kp, kd = rng.uniform(10, 500, 29), rng.uniform(1, 20, 29)
    q, qdot = rng.normal(size=29), rng.normal(size=29)
    q_d, v_d, tau = rng.normal(size=29), rng.normal(size=29), rng.normal(size=29)
    ctrl = mujoco_ctrl_with_feedforward(q_d, v_d, tau, kp, kd)
    mujoco_force = kp * (ctrl - q) - kd * qdot  # MuJoCo <position>: gain kp, bias -kp q - kv q̇
    drake_force = -kp * (q - q_d) - kd * (qdot - v_d) + tau
    np.testing.assert_allclose(mujoco_force, drake_force, rtol=1e-12, atol=1e-9)


@pytest.mark.slow
def test_feedforward_tracks_the_swing_better_than_pd_alone():
    """A scripted serve on the striker bench (crossing 0.4 m right of the base at 1.6 m, returned
    either way): the swing joints' tracking error at the planned hit time with the feedforward
    is below 0.8x the PD-only error (measured 0.021 vs 0.037 rad)."""
    from hb_drake.physics.serve_solver import solve_launch_velocity
    from hb_drake.physics.serves import ServeRecord
    from rigs.striker_harness import build_bench, run_bench

    err = {}
    for ff in (False, True):
        cfg = load_config(overrides={"striker": {"feedforward": ff}})
        base = np.asarray(cfg.robot.base_xy_m)
        target = np.array([base[0] + 0.35, base[1] - 0.4, 1.6])
        p0, k, T = np.array([4.0, -0.3, 1.5]), 0.22, 1.1
        rec = ServeRecord(t_s=1.5, p0_C_m=p0, v0_C_mps=solve_launch_velocity(p0, target, T, k),
                          k_per_m=k, target_p_C_m=target, flight_time_s=T, needs_jump=False)
        res = run_bench(build_bench(cfg, [rec]), cfg)
        assert res["falls"] == 0
        err[ff] = res["outcomes"][0].tracking_error_rad
    assert np.isfinite(err[False]) and err[True] < 0.8 * err[False], err
