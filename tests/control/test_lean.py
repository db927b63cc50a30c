"""The lean (hb_drake.control.lean): when and which way, the support weights, the plan's CoM
over the loaded foot with the feet planted, and a simulated lean on the legwork bench."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hb_drake.control.lean import (LEAN_REPLAN_M, LeanParams, body_shift_W, lean_moved,
                                   lean_offset, lean_weights, plan_lean)  # fmt: skip

P = LeanParams(band_m=0.25, split_y_m=0.0, forehand_band_m=0.25, target_abs_y_m=0.3, max_m=0.08,
               min_m=0.02)  # fmt: skip


def test_the_body_leans_away_from_a_crossing_near_its_centre_line():
    assert lean_offset(0.10, P) == pytest.approx(-0.08)  # left of the line: the body goes right
    assert lean_offset(-0.10, P) == pytest.approx(0.08)  # right of it: the body goes left
    assert lean_offset(0.0, P) == pytest.approx(-0.08)  # on the split: a backhand
    # Only as far as the crossing's wanted offset, and none for a small move or outside the band.
    assert lean_offset(0.24, P) == pytest.approx(-0.06)
    far = dataclasses.replace(P, target_abs_y_m=0.25)
    assert lean_offset(0.24, far) == 0.0
    assert lean_offset(0.25, P) == 0.0 and lean_offset(-0.3, P) == 0.0
    assert lean_offset(float("nan"), P) == 0.0
    # Backhands only (no forehand band), from a split right of the centre line.
    backhand = dataclasses.replace(P, split_y_m=-0.05, forehand_band_m=0.0)
    assert lean_offset(-0.04, backhand) == pytest.approx(-0.08)
    assert lean_offset(-0.06, backhand) == 0.0 and lean_offset(-0.2, backhand) == 0.0
    assert lean_offset(0.2, backhand) == pytest.approx(-0.08)


def test_the_weights_put_the_support_centroid_at_the_offset():
    h = 0.11
    for d in (0.08, -0.05):
        w = lean_weights(d, h)
        y = (w[0] * h + w[1] * -h) / w.sum()  # left foot at +h, right at -h
        assert y == pytest.approx(d)
        assert w.max() == 1.0 and 0.0 < w.min() < 1.0
    with pytest.raises(ValueError, match="half width"):
        lean_weights(0.12, h)
    with pytest.raises(ValueError):
        LeanParams(min_m=0.1, max_m=0.05).validate()


def test_a_lean_moved_is_planned_again():
    class _Plan:
        events = {"offset_m": -0.08}

    assert not lean_moved(_Plan, -0.08 + 0.5 * LEAN_REPLAN_M)
    assert lean_moved(_Plan, -0.08 + 2 * LEAN_REPLAN_M)
    assert lean_moved(_Plan, 0.08) and lean_moved(_Plan, 0.0)


def _home(drake_plant):
    from hb_drake.config import load_config
    from hb_drake.models.drake_plant import set_home_state

    plant, _, robot, _ = drake_plant
    config = load_config()
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, robot, config.robot.base_xy_m, config.robot.base_yaw_rad)
    return plant, robot, config, ctx


def test_the_plan_holds_the_feet_and_moves_the_com_over_the_loaded_foot(drake_plant):
    from pydrake.math import RigidTransform

    from hb_drake.control.footwork import FootworkParams
    from hb_drake.control.leg_plan import foot_poses

    plant, robot, config, ctx = _home(drake_plant)
    q0 = plant.GetPositions(ctx).copy()
    fw = FootworkParams(**dataclasses.asdict(config.legwork.footwork))
    X_feet = foot_poses(plant, ctx, robot)
    y_W = plant.EvalBodyPoseInWorld(ctx, robot.pelvis).rotation().matrix()[:, 1]
    t_hit = 1.0
    plan = plan_lean(plant, ctx, robot, 0.0, 0.08, t_hit, P, fw)
    assert plan.kind == "lean" and plan.steps == () and plan.events["offset_m"] == 0.08
    # In place settle_before_hit_s before the hit, the shift back return_after_hit_s after it.
    assert plan.t_s[0] == pytest.approx(t_hit - P.settle_before_hit_s - P.hold_s - P.shift_s)
    assert plan.events["t_back_s"] == pytest.approx(t_hit + P.return_after_hit_s)
    w = plan.support[plan.index(t_hit)]
    assert w[0] == 1.0 and 0.1 < w[1] < 0.3  # the left foot loaded, the right one light
    assert np.all(plan.support > 0.0)  # both feet planted throughout
    shift = body_shift_W(plan, 0.0, t_hit)
    assert 0.05 < shift @ y_W < 0.08 and abs(shift[2]) < 1e-6  # toward the left foot
    np.testing.assert_allclose(plan.com_p_W[-1], plan.com_p_W[0], atol=2e-3)  # back home
    assert plan.events["ik_residual"] < 1e-3
    # The leg IK at the hit keeps the feet where they stand.
    q = plant.GetPositions(ctx).copy()
    q_idx = robot.joint_position_indices(plant)
    q[q_idx[:12]] = plan.q_legs[plan.index(t_hit)]
    pelvis = plant.EvalBodyPoseInWorld(ctx, robot.pelvis)
    plant.SetPositions(ctx, q)
    plant.SetFreeBodyPose(ctx, robot.pelvis, RigidTransform(
        pelvis.rotation(), pelvis.translation() + shift))  # fmt: skip
    for X0, X1 in zip(X_feet, foot_poses(plant, ctx, robot)):
        np.testing.assert_allclose(X1.translation(), X0.translation(), atol=2e-3)
    # No time: no plan; none wider than the feet allow (nor from a fallen robot's feet).
    assert plan_lean(plant, ctx, robot, 0.7, 0.08, t_hit, P, fw) is None
    plant.SetPositions(ctx, q0)
    assert plan_lean(plant, ctx, robot, 0.0, 0.115, t_hit, P, fw) is None
    fallen = plant.GetPositions(ctx).copy()
    fallen[:4] = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0]  # rolled 90 deg: feet stacked
    plant.SetPositions(ctx, fallen)
    assert plan_lean(plant, ctx, robot, 0.0, 0.05, t_hit, P, fw) is None


@pytest.mark.slow
def test_a_simulated_lean_moves_the_pelvis_and_leaves_the_feet():
    from benchmarks.legwork import run_lean
    from hb_drake.config import load_config

    config = load_config()
    for d in (0.08, -0.08):
        r = run_lean(config, d)
        assert not r["fell"]
        assert 0.05 < np.sign(d) * r["pelvis_move_at_hit_m"] < 0.1
        assert max(r["foot_slip_m"]) < 3e-3


def test_a_jump_return_waits_for_the_legs_other_plan():
    from hb_drake.control.hit_choice import JumpHit

    jh = JumpHit(rise_m=0.2, lead_s=0.7, after_s=0.9)
    assert jh.min_lead_s(1.0, float("nan")) == pytest.approx(0.7)
    # A lean ending at 1.5 s: the crouch comes after it.
    assert jh.min_lead_s(1.0, float("nan"), 1.5) == pytest.approx(1.2)
    assert jh.min_lead_s(1.0, float("nan"), 0.5) == pytest.approx(0.7)  # ended already
    # The later of the two: a previous jump's landing (apex 0.8 s) and the legs' plan.
    assert jh.min_lead_s(1.0, 0.8, 1.2) == pytest.approx(0.8 + 0.9 + 0.7 - 1.0)
