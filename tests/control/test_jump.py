"""Jumps: timing from the crossing (apex at the hit), the CoM profile's consistency, and the
jump on the bench (apex and landing)."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.control.jump import (AUTO_SUPPORT, GRAVITY_MPS2, JumpParams, com_height_profile,
                                   jump_timing, striker_shift_m, wants_jump)  # fmt: skip


def test_band_and_rise():
    p = JumpParams()
    assert wants_jump(2.1, p) and not wants_jump(1.8, p) and not wants_jump(2.4, p)
    z = p.standing_reach_m + 0.5 * (p.min_rise_m + p.max_rise_m)
    assert jump_timing(z, 1.0, p).rise_m == pytest.approx(z - p.standing_reach_m)
    assert jump_timing(p.band_m[0], 1.0, p).rise_m == pytest.approx(p.min_rise_m)  # clipped
    # Only under a ball the striker swings at from the risen body.
    z = p.band_m[0] + 0.05
    assert wants_jump(z, p, z_swing_max_m=z - striker_shift_m(z, p) + 1e-6)
    assert not wants_jump(z, p, z_swing_max_m=z - striker_shift_m(z, p) - 1e-3)
    assert 0.0 < striker_shift_m(z, p) < jump_timing(z, 1.0, p).rise_m
    assert jump_timing(2.3, 1.0, p).rise_m == pytest.approx(p.max_rise_m)  # clipped


def test_timing_puts_the_apex_at_the_hit():
    p = JumpParams()
    tm = jump_timing(2.1, 5.0, p)
    v = tm.takeoff_speed_mps
    assert v == pytest.approx(np.sqrt(2 * GRAVITY_MPS2 * tm.rise_m))
    assert tm.t_apex_s == 5.0 and tm.t_apex_s - tm.t_takeoff_s == pytest.approx(v / GRAVITY_MPS2)
    assert tm.t_start_s < tm.t_push_s < tm.t_takeoff_s < tm.t_apex_s < tm.t_land_s < tm.t_end_s
    # The push reaches the take-off speed over the stroke.
    assert tm.push_accel_mps2 * (tm.t_takeoff_s - tm.t_push_s) == pytest.approx(v)


def test_com_profile_is_continuous_and_peaks_at_the_apex():
    p = JumpParams()
    z0 = 0.69
    tm = jump_timing(2.15, 3.0, p)
    ts = np.arange(tm.t_start_s - 0.1, tm.t_end_s, 5e-4)
    z, v, a, sup = com_height_profile(ts, z0, tm, p)
    assert np.max(np.abs(np.diff(z))) < 2e-3  # no jumps in the path (v <= ~3 m/s)
    assert np.max(np.abs(np.diff(v))) < 2e-2
    i = int(np.argmax(z))
    assert ts[i] == pytest.approx(tm.t_apex_s, abs=5e-4)
    assert z[i] == pytest.approx(z0 + p.extension_m + tm.rise_m, abs=1e-5 + 0.5 * 9.81 * 5e-4**2)
    np.testing.assert_allclose(np.gradient(z, ts)[5:-5], v[5:-5], atol=0.01)
    # Planted through the push, off in early flight, then following the feet.
    assert np.all(sup[ts < tm.t_takeoff_s] == 1.0)
    assert np.all(sup[(ts > tm.t_takeoff_s) & (ts < tm.t_takeoff_s + p.unplant_s)] == 0.0)
    assert np.all(sup[ts > tm.t_land_s] == AUTO_SUPPORT)


def test_planned_legs_put_the_com_on_its_path():
    """The plan's leg joints, played kinematically, put the CoM (not just the pelvis) at the
    planned height through the crouch and the push, the feet staying on the floor."""
    from hb_drake.config import load_config
    from hb_drake.control.balance_model import DrakeBalanceModel
    from hb_drake.control.jump import plan_jump
    from hb_drake.models.drake_plant import add_runtime_plant, set_home_state
    from pydrake.systems.framework import DiagramBuilder

    config = load_config()
    plant, _, robot = add_runtime_plant(DiagramBuilder(), config)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, robot, config.robot.base_xy_m, config.robot.base_yaw_rad)
    plan = plan_jump(plant, ctx, robot, 2.05, 2.0, JumpParams(), 0.0)
    assert plan.events["ik_residual"] < 0.02
    model = DrakeBalanceModel(plant, robot)
    set_home_state(plant, ctx, robot, config.robot.base_xy_m, config.robot.base_yaw_rad)
    i_bottom = plan.index(plan.events["t_start_s"] + JumpParams().crouch_s)
    q_idx = robot.joint_position_indices(plant)
    from hb_drake.control.jump import legs_for_com

    X_WP = plant.EvalBodyPoseInWorld(ctx, robot.pelvis)
    feet = [plant.EvalBodyPoseInWorld(ctx, b) for b in robot.feet]
    q_legs, err = legs_for_com(plant, ctx, robot, model, X_WP, feet, plan.com_p_W[i_bottom],
                               plan.q_legs[i_bottom])  # fmt: skip
    assert err < 5e-3
    np.testing.assert_allclose(q_legs, plan.q_legs[i_bottom], atol=0.05)
    c = model.com_state(ctx)[0]
    assert c[2] == pytest.approx(plan.com_p_W[i_bottom, 2], abs=5e-3)
    assert c[2] < plan.com_p_W[0, 2] - 0.9 * JumpParams().crouch_m
    assert plant.GetPositions(ctx)[q_idx[3]] > 1.0  # the knee folds for the crouch


@pytest.mark.slow
@pytest.mark.parametrize("z_cross_m", [1.95, 2.15, 2.3])
def test_hop_on_the_bench_reaches_its_apex_and_lands(z_cross_m):
    """The jump on the 1x-gain bench at the rally's balance settings: both feet off the
    floor at the planned apex, the CoM up and the apex on time, ~no spin at take-off, and a
    landing that ends standing."""
    import dataclasses

    from benchmarks.legwork import run_jump
    from hb_drake.config import load_config

    config = load_config()
    config = dataclasses.replace(config, balance=dataclasses.replace(config.balance, enabled=True))
    r = run_jump(config, z_cross_m)
    planned = r["planned_apex_com_z_m"] - r["standing_com_z_m"]
    assert r["apex_com_z_m"] - r["standing_com_z_m"] > 0.4 * planned, r
    assert r["apex_com_z_m"] - r["standing_com_z_m"] > 0.08, r  # a jump, not a 3 cm hop
    assert abs(r["apex_t_s"] - r["planned_apex_t_s"]) < 0.05, r
    assert r["lowest_corner_at_apex_m"] > 0.02, r  # both feet off the floor at the apex
    assert r["pelvis_rise_at_apex_m"] > 0.01, r
    assert r["takeoff_L_kgm2ps"] < 2.5, r
    assert not r["fell"], r
    assert r["final_pelvis_z_m"] > r["plan"].com_p_W[0, 2], r  # standing again


def test_landing_targets_follow_the_flying_com_to_touch_down():
    """The feet's landing poses move with the CoM's predicted touch-down point: at rest over
    the planned CoM they are the planned poses; drifting back at 0.2 m/s, falling 0.1 m from
    rest, they land 0.2 * sqrt(2 * 0.1 / g) further back (plus the capture offset at gain 1)."""
    from pydrake.math import RigidTransform

    from hb_drake.control.jump_landing import landing_foot_targets, touchdown_time_s

    assert touchdown_time_s(0.8, 0.0, 0.7) == pytest.approx(np.sqrt(2 * 0.1 / GRAVITY_MPS2))
    assert touchdown_time_s(0.8, 1.0, 0.8) == pytest.approx(2 * 1.0 / GRAVITY_MPS2)
    assert touchdown_time_s(0.6, -1.0, 0.7) == 0.0
    planned = [RigidTransform([-2.5, 0.1, 0.03]), RigidTransform([-2.5, -0.1, 0.03])]
    c0 = np.array([-2.45, 0.0, 0.7])
    still = landing_foot_targets(c0, np.zeros(3), planned, c0, 0.66, 1.0)
    for X, Y in zip(still, planned):
        np.testing.assert_allclose(X.translation(), Y.translation(), atol=1e-12)
    c = c0 + [0.0, 0.0, 0.1]
    v = np.array([-0.2, 0.0, 0.0])
    T = np.sqrt(2 * 0.1 / GRAVITY_MPS2)
    for gain, extra in ((0.0, 0.0), (1.0, np.sqrt(0.7 / GRAVITY_MPS2))):
        out = landing_foot_targets(c, v, planned, c0, 0.7, gain)
        for X, Y in zip(out, planned):
            np.testing.assert_allclose(X.translation(),
                                       Y.translation() + [-0.2 * (T + extra), 0.0, 0.0],
                                       atol=1e-12)  # fmt: skip
            np.testing.assert_allclose(X.rotation().matrix(), Y.rotation().matrix())
    # Not following the CoM (the rally's setting): the planned poses, hanging from the pelvis
    # (feet_z_m) until they reach the floor.
    held = landing_foot_targets(c, v, planned, c0, 0.7, 0.0, follow_gain=0.0, feet_z_m=0.2)
    for X, Y in zip(held, planned):
        np.testing.assert_allclose(X.translation(), Y.translation() * [1, 1, 0] + [0, 0, 0.2])
    low = landing_foot_targets(c, v, planned, c0, 0.7, 0.0, follow_gain=0.0, feet_z_m=-0.1)
    for X, Y in zip(low, planned):
        np.testing.assert_allclose(X.translation(), Y.translation())


def test_landing_leg_ik_keeps_the_knees_bent_and_the_soles_flat():
    """With ``knee_min_rad`` (the in-flight landing IK's ``JumpParams.land_knee_min_rad``) a
    pelvis too high for the feet's targets leaves both knees at the bound, not straightened
    toward their limit, and each sole flat at its target's orientation, short of it only in
    height (the foot then meets the floor a little later)."""
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import MultibodyPlant

    from hb_drake.control.leg_plan import KNEE, LEG_COLS, foot_poses, leg_ik
    from hb_drake.models.drake_plant import add_g1_racket, set_home_state

    plant = MultibodyPlant(1e-3)
    h = add_g1_racket(plant)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, h)
    home = foot_poses(plant, ctx, h)
    X_P = plant.EvalBodyPoseInWorld(ctx, h.pelvis)
    raised = RigidTransform(X_P.rotation(), X_P.translation() + [0.0, 0.0, 0.03])
    q_idx = h.joint_position_indices(plant)
    seed = plant.GetPositions(ctx)[q_idx[:12]]
    knees = [LEG_COLS[0][KNEE], LEG_COLS[1][KNEE]]
    free, _ = leg_ik(plant, ctx, h, raised, home, seed)
    assert free[knees].max() < 0.25  # the targets want straighter knees
    bent, _ = leg_ik(plant, ctx, h, raised, home, seed, knee_min_rad=0.25)
    np.testing.assert_allclose(bent[knees], 0.25, atol=1e-9)
    q = plant.GetPositions(ctx)
    q[q_idx[:12]] = bent
    plant.SetPositions(ctx, q)
    for body, X_t in zip(h.feet, home):
        X = plant.EvalBodyPoseInWorld(ctx, body)
        tilt = AngleAxis((X_t.rotation() @ X.rotation().inverse()).matrix()).angle()
        assert np.degrees(tilt) < 0.5
        short = X_t.translation() - X.translation()
        assert np.abs(short[:2]).max() < 0.005 and -0.04 < short[2] < -0.01, short
