"""The swing's support check: ZMP and free yaw moment from the momentum, the support polygon,
the check on the G1 plant, and the stroke planner's gate."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.config import load_config
from hb_drake.control.balance_model import DrakeBalanceModel
from hb_drake.control.strike_plan import JointTrajectory
from hb_drake.control.striker_controller import StrikerController
from hb_drake.control.swing_balance import (SwingSupportCheck, hull_halfplanes,
                                            outside_distance_m, swing_balance,
                                            zmp_from_momentum)  # fmt: skip
from hb_drake.models.drake_plant import set_home_state
from hb_drake.models.robot_table import JOINT_NAMES

G = 9.81


def test_zmp_of_a_resting_body_is_under_its_com():
    ts = np.linspace(0.0, 1.0, 11)
    c = np.tile([0.3, -0.2, 0.7], (11, 1))
    zmp, tau_z = zmp_from_momentum(ts, np.zeros((11, 3)), np.zeros((11, 3)), c, 30.0)
    np.testing.assert_allclose(zmp, np.tile([0.3, -0.2], (11, 1)), atol=1e-12)
    np.testing.assert_allclose(tau_z, 0.0, atol=1e-12)


def test_zmp_of_an_accelerating_point_mass_follows_the_cart_table():
    """A point mass at height h accelerating at a along x: z_x = c_x - h a / g."""
    m, h, a = 30.0, 0.7, 2.0
    ts = np.linspace(0.0, 0.5, 51)
    c = np.column_stack([0.5 * a * ts**2, np.zeros_like(ts), np.full_like(ts, h)])
    P = m * np.column_stack([a * ts, np.zeros_like(ts), np.zeros_like(ts)])
    H = np.cross(c, P)  # a point mass: momentum about the origin only
    zmp, _ = zmp_from_momentum(ts, H, P, c, m)
    np.testing.assert_allclose(zmp[1:-1, 0], c[1:-1, 0] - h * a / G, atol=1e-9)
    np.testing.assert_allclose(zmp[:, 1], 0.0, atol=1e-12)


def test_a_spinning_wheel_needs_a_free_yaw_moment():
    """Angular momentum about z growing at 10 N m with the CoM still: tau_z = 10 N m."""
    ts = np.linspace(0.0, 1.0, 21)
    H = np.column_stack([np.zeros_like(ts), np.zeros_like(ts), 10.0 * ts])
    c = np.tile([0.0, 0.0, 0.5], (21, 1))
    zmp, tau_z = zmp_from_momentum(ts, H, np.zeros((21, 3)), c, 20.0)
    np.testing.assert_allclose(tau_z, 10.0, atol=1e-9)
    np.testing.assert_allclose(zmp, 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="increasing"):
        zmp_from_momentum(ts[::-1], H, np.zeros((21, 3)), c, 20.0)


def test_support_polygon_of_two_soles():
    """Two 0.2 x 0.1 m soles side by side, 0.2 m apart: the hull is 0.2 m x 0.3 m."""
    sole = np.array([[-0.1, -0.05], [0.1, -0.05], [0.1, 0.05], [-0.1, 0.05]])
    corners = np.vstack([sole + [0.0, 0.1], sole - [0.0, 0.1]])
    A, b = hull_halfplanes(corners)
    d = outside_distance_m(A, b, np.array([[0.0, 0.0], [0.3, 0.0], [0.0, -0.25], [0.09, 0.0]]))
    np.testing.assert_allclose(d, [-0.1, 0.2, 0.1, -0.01], atol=1e-12)
    with pytest.raises(ValueError, match="3 distinct"):
        hull_halfplanes(corners[:2])


@pytest.fixture(scope="module")
def standing(drake_plant):
    """(config, plant, handles, context) with the robot standing at its home pose."""
    plant, _, handles, _ = drake_plant
    cfg = load_config(overrides={"striker": {"hit_search_step_s": 0.0}})
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, handles, cfg.robot.base_xy_m)
    return cfg, plant, handles, ctx


def test_a_fast_waist_twist_is_flagged_and_a_slow_one_is_not(standing):
    cfg, plant, handles, ctx = standing
    model = DrakeBalanceModel(plant, handles)
    q_full = plant.GetPositions(ctx)
    corners = np.vstack([k[:, :2] for k in model.corners_W(ctx)])
    q0 = q_full[model.q_idx]
    q1 = q0.copy()
    q1[JOINT_NAMES.index("waist_yaw_joint")] += 1.2
    q1[JOINT_NAMES.index("right_shoulder_pitch_joint")] -= 1.0

    def check(duration_s):
        traj = JointTrajectory.rest_to_rest(q0, q1, 0.0, duration_s)
        return swing_balance(model, plant.CreateDefaultContext(), q_full, traj,
                             np.linspace(0.0, duration_s, 41), corners)  # fmt: skip

    slow, fast = check(2.0), check(0.15)
    assert slow.zmp_out_m < -0.02 and slow.yaw_moment_Nm < 3.0
    assert fast.zmp_out_m > 0.0 and fast.yaw_moment_Nm > 50.0 * slow.yaw_moment_Nm


def _swing_plan(cfg, plant, handles, ctx):
    ctl = StrikerController(plant, handles, cfg)
    x = plant.GetPositionsAndVelocities(ctx, handles.model_instance)
    base = np.asarray(cfg.robot.base_xy_m)
    crossing = np.array([2.2, base[0] + 0.35, base[1] - 0.25, 1.35, 1.0])
    return ctl.update_plan(ctl.initial_plan(0.0), 1.0, crossing, x)


def test_the_stroke_planner_rejects_a_swing_the_soles_cannot_hold(standing):
    cfg, plant, handles, ctx = standing
    plan = _swing_plan(cfg, plant, handles, ctx)
    assert plan.swing and np.isfinite(plan.ik_info["swing_zmp_out_m"])
    assert plan.ik_info["swing_yaw_moment_Nm"] > 0.0
    # The same stroke with the ZMP required 0.2 m inside the soles' hull (beyond its half-width):
    strict = load_config(overrides={"striker": {"hit_search_step_s": 0.0,
                                                "max_swing_zmp_out_m": -0.2}})  # fmt: skip
    rejected = _swing_plan(strict, plant, handles, ctx)
    assert not rejected.swing and rejected.ik_info["no_swing_reason"] == "balance"
    assert rejected.ik_info["swing_zmp_out_m"] > -0.2


def test_the_check_needs_a_planted_foot(standing):
    """From a state with both feet 0.3 m off the floor there is no support: no check (None);
    standing, the same still plan's ZMP lies inside the soles' hull."""
    cfg, plant, handles, ctx = standing
    check = SwingSupportCheck(plant, handles)
    x = plant.GetPositionsAndVelocities(ctx, handles.model_instance)
    q0 = plant.GetPositions(ctx)[handles.joint_position_indices(plant)]
    still = JointTrajectory.rest_to_rest(q0, q0, 0.0, 0.5)
    assert check(x, still, 0.0, 0.5).zmp_out_m < -0.02
    lifted = x.copy()
    lifted[6] += 0.3  # the floating base's z (quaternion first, then xyz)
    assert check(lifted, still, 0.0, 0.5) is None
    with pytest.raises(ValueError, match="positive"):
        SwingSupportCheck(plant, handles, step_s=0.0)


def test_the_check_leaves_the_shuttle_out(standing):
    """The shuttle's free body belongs to the robot's model instance; the check takes it out:
    the same swing gives the same ZMP with the shuttle 6 m away at 20 m/s as with it parked at
    the feet (5 g at 6 m would move the CoM by ~1 mm)."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.math import SpatialVelocity

    cfg, plant, handles, ctx = standing
    check = SwingSupportCheck(plant, handles)
    q_idx = handles.joint_position_indices(plant)
    q0 = plant.GetPositions(ctx)[q_idx]
    q1 = q0.copy()
    q1[JOINT_NAMES.index("waist_yaw_joint")] += 0.8
    traj = JointTrajectory.rest_to_rest(q0, q1, 0.0, 0.4)
    out = []
    for p_W, v_W in (([4.0, 0.0, 3.0], [-20.0, 0.0, 0.0]), ([-2.0, 0.0, 0.02], [0.0, 0.0, 0.0])):
        c = plant.CreateDefaultContext()
        plant.SetPositionsAndVelocities(c, plant.GetPositionsAndVelocities(ctx))
        plant.SetFreeBodyPose(c, handles.shuttle, RigidTransform(p_W))
        plant.SetFreeBodySpatialVelocity(c, handles.shuttle, SpatialVelocity(np.zeros(3), v_W))
        x = plant.GetPositionsAndVelocities(c, handles.model_instance)
        out.append(check(x, traj, 0.0, 0.4))
    assert out[0].zmp_out_m == pytest.approx(out[1].zmp_out_m, abs=1e-6)
    assert out[0].yaw_moment_Nm == pytest.approx(out[1].yaw_moment_Nm, abs=1e-3)
