"""Footwork: when and how far to step, and a plan whose legs put the foot where it planned."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform

from hb_drake.control.footwork import (FootworkParams, moves_duration_s, plan_side_step,
                                       side_step_offset, step_moves)  # fmt: skip
from hb_drake.control.lipm import lipm_zmp
from hb_drake.control.zmp_com_plan import support_polygon
from hb_drake.models.drake_plant import set_home_state


@pytest.fixture(scope="module")
def robot(drake_plant):
    plant, _, h, _ = drake_plant
    return plant, h


def test_when_to_step():
    p = FootworkParams(max_step_m=0.3, max_moves=2)
    # In front of the body centre: move left until the crossing is at the forehand position.
    assert side_step_offset(0.05, FootworkParams(max_step_m=0.5, max_moves=2)) == pytest.approx(
        0.05 - p.forehand_y_m)
    # With a split: a centre crossing at or left of it moves the body right (a backhand).
    away = FootworkParams(max_step_m=0.5, max_moves=2, split_y_m=-0.05)
    assert side_step_offset(0.05, away) == pytest.approx(0.05 - away.backhand_y_m)
    assert side_step_offset(-0.1, away) == pytest.approx(-0.1 - away.forehand_y_m)
    assert side_step_offset(0.05, p) == pytest.approx(p.max_step_m)  # at most two full steps
    # Inside the standing reach: stay.
    assert side_step_offset(0.3, p) == 0.0 and side_step_offset(-0.4, p) == 0.0
    # Out of reach: toward it, by what brings it back inside with the margin.
    assert side_step_offset(-0.8, p) == pytest.approx(-0.8 + p.reach_y_m - p.reach_margin_m)
    assert side_step_offset(3.0, p) == pytest.approx(p.max_step_m)
    assert side_step_offset(-3.0, p) == pytest.approx(-p.max_step_m)


def test_one_move_steps_at_most_half_the_limit():
    """With max_moves 1 the body moves at most half of max_step_m: one lead-foot move."""
    p = FootworkParams(max_step_m=0.1, max_moves=1)
    assert side_step_offset(0.05, p) == pytest.approx(0.05)  # in front: left, clipped
    assert side_step_offset(-3.0, p) == pytest.approx(-0.05)
    assert len(step_moves(side_step_offset(0.05, p), p)) == 1
    with pytest.raises(ValueError, match="max_moves"):
        side_step_offset(0.05, FootworkParams(max_moves=3))


def test_one_or_two_steps_and_their_length():
    p = FootworkParams(max_step_m=0.3)
    assert step_moves(0.1, p) == [(0, pytest.approx(0.2))]  # left foot leads a move left
    two = step_moves(-0.25, p)
    assert [f for f, _ in two] == [1, 0]  # right foot leads a move right, then the left
    assert sum(d for _, d in two) == pytest.approx(-0.5)  # each foot ends 0.25 m over
    assert all(abs(d) <= p.max_step_m + 1e-12 for _, d in two)
    with pytest.raises(ValueError, match="max_step_m"):
        step_moves(0.31, p)


def test_no_step_is_longer_than_the_limit_and_the_feet_never_cross():
    """Every body move the offset rule can ask for (the whole lateral range, both signs): each
    foot move within max_step_m, the body moved by the offset, the stance never narrower."""
    p = FootworkParams(max_step_m=0.3)
    for y_B in np.linspace(-1.5, 1.5, 301):
        d = side_step_offset(float(y_B), p)
        feet = np.array([0.119, -0.119])  # left, right (m, lateral)
        for foot, dy in step_moves(d, p):
            assert abs(dy) <= p.max_step_m + 1e-12
            feet[foot] += dy
            assert feet[0] - feet[1] >= 0.238 - 1e-9  # left stays left of right, as wide
        assert feet.mean() == pytest.approx(d)


def _foot_at(plant, h, plan, t_s, side):
    """Foot body origin (W) with the plan's leg joints and its pelvis at t_s."""
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, h, (-2.5, 0.0))
    X0 = plant.EvalBodyPoseInWorld(ctx, h.pelvis)
    i = plan.index(t_s)
    q = plant.GetPositions(ctx)
    q[h.joint_position_indices(plant)[:12]] = plan.q_legs[i]
    plant.SetPositions(ctx, q)
    dc = plan.com_p_W[i] - plan.com_p_W[0]
    plant.SetFreeBodyPose(ctx, h.pelvis, RigidTransform(X0.rotation(), X0.translation() + dc))
    return plant.EvalBodyPoseInWorld(ctx, h.feet[side]).translation()


def test_plan_lands_the_foot_at_its_placement_and_ends_before_the_hit(robot):
    plant, h = robot
    p = FootworkParams(crouch_m=0.04)
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, h, (-2.5, 0.0))
    t_hit = 0.2 + moves_duration_s(1, p) + p.settle_before_hit_s + 0.3
    plan = plan_side_step(plant, ctx, h, 0.2, 0.03, t_hit, p, with_return=False)
    assert plan is not None and len(plan.steps) == 1
    step = plan.steps[0]
    assert step.p_to_W[1] - step.p_from_W[1] == pytest.approx(0.06)
    assert plan.end_s <= t_hit - p.settle_before_hit_s + 1e-9
    # The leg joints the plan holds after landing put the foot at its planned placement.
    np.testing.assert_allclose(_foot_at(plant, h, plan, step.t_land_s + 0.05, step.foot),
                               step.p_to_W, atol=0.02)  # fmt: skip
    # The swing foot is unplanted between lift and land, both are planted before and after.
    mid = plan.index(0.5 * (step.t_lift_s + step.t_land_s))
    assert plan.support[mid, step.foot] == 0.0 and plan.support[mid, 1 - step.foot] > 0.0
    assert np.all(plan.support[0] > 0) and np.all(plan.support[-1] > 0)


def test_no_plan_without_time(robot):
    plant, h = robot
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, h, (-2.5, 0.0))
    p = FootworkParams()
    assert plan_side_step(plant, ctx, h, 1.0, 0.1, 1.2, p) is None
    with pytest.raises(ValueError, match="com_model"):
        plan_side_step(plant, ctx, h, 0.2, 0.03, 3.0, FootworkParams(com_model="walk"))


def _worst_zmp_outside_m(plant, h, plan) -> float:
    """How far (m) the plan's pendulum ZMP (its CoM and CoM acceleration) leaves the support
    polygon of the planted feet (the plan's foot poses) at its worst grid time (< 0: inside)."""
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, h, (-2.5, 0.0))
    X_feet = [plant.EvalBodyPoseInWorld(ctx, f) for f in h.feet]
    z_c = float(plan.com_p_W[0, 2])
    zmp = lipm_zmp(plan.com_p_W[:, :2], plan.com_a_W[:, :2], z_c)
    worst = -np.inf
    for i, t in enumerate(plan.t_s):
        feet = [RigidTransform(X.rotation(), X.translation()) for X in X_feet]
        for s in plan.steps:  # a foot that has landed stands at its placement
            if t >= s.t_land_s:
                feet[s.foot] = RigidTransform(X_feet[s.foot].rotation(), s.p_to_W)
        A, b = support_polygon(feet, plan.support[i], h, 0.0)
        worst = max(worst, float((A @ zmp[i] - b).max()))
    return worst


@pytest.mark.parametrize("offset_m", [0.03, -0.05])
def test_fast_zmp_step_keeps_its_zmp_in_the_support(robot, offset_m):
    """A 0.9 s foot move (hold 0.05, shift 0.25, swing 0.3 s): with com_model "zmp" the plan's
    pendulum ZMP stays inside the planted feet (within the grid's finite differences); the
    pendulum's bounded response ("lipm", blended from rest) asks for one centimetres outside."""
    plant, h = robot
    worst = {}
    for model in ("zmp", "lipm"):
        p = FootworkParams(hold_s=0.05, shift_s=0.25, swing_s=0.3, com_model=model)
        ctx = plant.CreateDefaultContext()
        set_home_state(plant, ctx, h, (-2.5, 0.0))
        t_hit = 0.2 + moves_duration_s(1, p) + p.settle_before_hit_s
        plan = plan_side_step(plant, ctx, h, 0.2, offset_m, t_hit, p, with_return=False)
        assert plan is not None
        worst[model] = _worst_zmp_outside_m(plant, h, plan)
    assert worst["zmp"] < 0.005, worst
    assert worst["lipm"] > 0.02, worst


@pytest.mark.slow
@pytest.mark.parametrize("offset_m", [0.03, -0.03])
def test_simulated_side_step_ends_at_its_placement(offset_m):
    """On the 1x-gain bench (balance QP, arms at the ready posture, the configured footwork), a
    6 cm step of the left foot (body 3 cm left) and of the right foot (3 cm right) lands within
    2 cm of its planned placement, the other foot stays within 1 cm of where it stood (at
    shift_s 0.25 it slid 1.6-2.3 cm as it took the weight), and the robot stands."""
    from benchmarks.legwork import run_side_step
    from hb_drake.config import load_config

    r = run_side_step(load_config(), offset_m, 1.0)
    assert not r["fell"]
    assert len(r["placement_error_m"]) == 1
    assert max(r["placement_error_m"]) < 0.02, r["placement_error_m"]
    assert max(r["support_slip_m"]) < 0.01, r["support_slip_m"]
