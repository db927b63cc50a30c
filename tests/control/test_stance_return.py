"""The stance return: which feet are off home, the plan that steps them back, the jump gate,
and (slow) a simulated return that ends with both feet at home."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from hb_drake.control.footwork import FootworkParams
from hb_drake.control.leg_plan import foot_poses
from hb_drake.control.stance_return import (StanceReturnParams, feet_off, jump_allowed,
                                            jump_refusal, plan_stance_return, planned_return,
                                            return_duration_s, stance_errors)  # fmt: skip
from hb_drake.models.drake_plant import set_home_state
from tests.control.stance_fixtures import right_foot_off

HOME_XY_M = (-2.5, 0.0)


@pytest.fixture(scope="module")
def robot(drake_plant):
    plant, _, h, _ = drake_plant
    return plant, h


def _pose(x, y, yaw):
    return RigidTransform(RollPitchYaw(0.0, 0.0, yaw), [x, y, 0.035])


def test_stance_errors_and_the_feet_off():
    home = [_pose(0.0, 0.12, 0.0), _pose(0.0, -0.12, 0.0)]
    feet = [_pose(0.01, 0.12, 0.12), _pose(0.0, -0.07, 0.0)]  # left turned, right 5 cm in
    e = stance_errors(feet, home)
    np.testing.assert_allclose(e, [[0.01, 0.12], [0.05, 0.0]], atol=1e-12)
    p = StanceReturnParams(pos_tol_m=0.03, yaw_tol_rad=0.08)
    # Right: 0.05 / 0.03 = 1.67 of its position tolerance; left: 0.12 / 0.08 = 1.5 of its yaw
    # tolerance: the right foot first.
    assert feet_off(e, p.pos_tol_m, p.yaw_tol_rad) == [1, 0]
    assert feet_off(e, 0.03, 0.2) == [1]
    assert feet_off(e, 0.06, 0.2) == []
    assert not jump_allowed(e, p)  # the right foot is 5 cm off, over the jump's 4 cm
    assert jump_allowed(e, StanceReturnParams(jump_pos_tol_m=0.06))
    # Headings wrap: -pi + 0.01 against pi - 0.01 is 0.02 apart.
    wrap = stance_errors([_pose(0, 0, np.pi - 0.01)] * 2, [_pose(0, 0, -np.pi + 0.01)] * 2)
    np.testing.assert_allclose(np.abs(wrap[:, 1]), 0.02, atol=1e-9)


def _stance_off(plant, h, dy_right_m=0.05, yaw_right_rad=0.1):
    """A context at home with the right foot 5 cm in and turned, and the home foot poses."""
    return right_foot_off(plant, h, HOME_XY_M, 0.0, dy_right_m, yaw_right_rad)


def test_the_plan_steps_the_off_foot_home_and_times_itself(robot):
    plant, h = robot
    ctx, home = _stance_off(plant, h)
    fw, p = FootworkParams(), StanceReturnParams()
    X_P = plant.EvalBodyPoseInWorld(ctx, h.pelvis)  # before the plan's IK overwrites ctx
    plan = plan_stance_return(plant, ctx, h, 1.0, home, fw, p)
    assert plan is not None and plan.kind == "return"
    assert [s.foot for s in plan.steps] == [1]  # only the right foot is off
    np.testing.assert_allclose(plan.steps[0].p_to_W[:2], home[1].translation()[:2], atol=1e-12)
    assert plan.end_s == pytest.approx(1.0 + return_duration_s(1, fw), abs=fw.dt_s)
    assert plan.events["ik_residual"] < 1e-3
    # The legs' joints at the end put both feet at home on the plan's final pelvis.
    q_idx = h.joint_position_indices(plant)
    end = plant.CreateDefaultContext()
    set_home_state(plant, end, h, HOME_XY_M)
    shift = plan.com_p_W[-1] - plan.com_p_W[0]
    plant.SetFreeBodyPose(end, h.pelvis, RigidTransform(
        RollPitchYaw(0.0, 0.0, RollPitchYaw(X_P.rotation()).yaw_angle()).ToRotationMatrix(),
        X_P.translation() + shift))  # fmt: skip
    q = plant.GetPositions(end)
    q[q_idx[:12]] = plan.q_legs[-1]
    plant.SetPositions(end, q)
    e = stance_errors(foot_poses(plant, end, h), home)
    assert np.all(e[:, 0] < 0.005) and np.all(np.abs(e[:, 1]) < 0.005), e
    # The swing foot is unloaded while it moves; the plan starts from the CoM at rest.
    mid = plan.index(0.5 * (plan.steps[0].t_lift_s + plan.steps[0].t_land_s))
    assert plan.support[mid, 1] == 0.0 and plan.support[mid, 0] > 0.0
    np.testing.assert_allclose(plan.com_v_W[0, :2], 0.0, atol=1e-3)


def test_a_return_is_planned_only_when_it_ends_before_the_next_hit(robot):
    plant, h = robot
    fw, p = FootworkParams(), StanceReturnParams()
    ctx, home = _stance_off(plant, h)
    one = return_duration_s(1, fw)
    assert planned_return(plant, ctx, h, 0.0, home, fw, p, one + p.settle_before_hit_s) is not None
    assert planned_return(plant, ctx, h, 0.0, home, fw, p, one) is None  # no time to settle
    at_home = plant.CreateDefaultContext()
    set_home_state(plant, at_home, h, HOME_XY_M)
    assert planned_return(plant, at_home, h, 0.0, home, fw, p) is None  # nothing is off


def test_jumps_are_refused_from_a_stance_off_home_or_with_a_missed_leg_plan(robot):
    plant, h = robot
    p = StanceReturnParams()
    ctx, home = _stance_off(plant, h, dy_right_m=0.05)
    assert jump_refusal(plant, ctx, h, home, p) == "stance"
    ctx_ok, _ = _stance_off(plant, h, dy_right_m=0.01, yaw_right_rad=0.0)
    assert jump_refusal(plant, ctx_ok, h, home, p) is None

    class Plan:
        events = {"ik_residual": 0.05}

    assert jump_refusal(plant, ctx_ok, h, home, p, Plan()) == "ik"
    Plan.events = {"ik_residual": 0.002}
    assert jump_refusal(plant, ctx_ok, h, home, p, Plan()) is None


@pytest.mark.slow
@pytest.mark.parametrize("offset_m", [0.03, -0.03])
def test_simulated_return_brings_both_feet_home(offset_m):
    """On the 1x-gain bench: a side step leaves one foot 6 cm off home; the return steps it
    back, and both feet end within 2 cm and 0.05 rad of home, the robot standing."""
    from benchmarks.legwork import run_stance_return
    from hb_drake.config import load_config

    r = run_stance_return(load_config(), offset_m)
    assert not r["fell"]
    assert r["before"][:, 0].max() > 0.04  # the side step left a foot off
    assert r["after"][:, 0].max() < 0.02, r["after"]
    assert np.abs(r["after"][:, 1]).max() < 0.05, r["after"]


def test_the_strikers_stance_check_agrees_with_the_legs_gate(robot):
    """The striker plans no jump return from a stance the legs' gate refuses
    (``FeetStance.jump_allowed``, the same tolerances)."""
    from hb_drake.control.hit_choice import FeetStance

    plant, h = robot
    p = StanceReturnParams()
    stance = FeetStance(plant, h, HOME_XY_M, 0.0)
    at_home = plant.CreateDefaultContext()
    set_home_state(plant, at_home, h, HOME_XY_M)
    assert stance.jump_allowed(at_home, p)
    for dy, allowed in ((0.05, False), (0.01, True)):
        ctx, home = _stance_off(plant, h, dy_right_m=dy, yaw_right_rad=0.0)
        assert stance.jump_allowed(ctx, p) is allowed
        assert (jump_refusal(plant, ctx, h, home, p) is None) is allowed
