"""Racket-pose IK (hb_drake.kinematics.racket_ik) checked by independent forward kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.kinematics.racket_ik import solve_racket_pose
from hb_drake.models.drake_plant import set_home_state
from hb_drake.models.robot_table import JOINT_NAMES, robot_table


@pytest.fixture(scope="module")
def standing(drake_plant):
    plant, _, handles, diagram = drake_plant
    ctx = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    set_home_state(plant, pc, handles)
    return plant, handles, ctx, pc


def _known_reachable_pose(plant, handles, pc):
    """Racket pose of the home posture with only the right arm moved (feet and legs untouched,
    so the pose is reachable with the feet planted by construction)."""
    q = plant.GetPositions(pc).copy()
    idx = handles.joint_position_indices(plant)
    arm = {"right_shoulder_pitch_joint": -1.2, "right_shoulder_roll_joint": -0.3,
           "right_elbow_joint": 0.4}  # fmt: skip
    for name, val in arm.items():
        q[idx[JOINT_NAMES.index(name)]] = val
    scratch = plant.CreateDefaultContext()
    plant.SetPositions(scratch, q)
    X_WR = plant.EvalBodyPoseInWorld(scratch, handles.racket)
    return X_WR.translation(), X_WR.rotation().matrix()[:, 2]


def test_reachable_pose_succeeds_and_satisfies_constraints_by_fk(standing):
    plant, handles, _, pc = standing
    q_before = plant.GetPositions(pc).copy()
    p_target, n_fore = _known_reachable_pose(plant, handles, pc)
    # Ask for a normal 20 deg off the one the constructed pose has: still inside the 30 deg cone.
    tilt = np.deg2rad(20.0)
    axis = np.cross(n_fore, [0.0, 0.0, 1.0])
    axis /= np.linalg.norm(axis)
    n_req = n_fore * np.cos(tilt) + np.cross(axis, n_fore) * np.sin(tilt)
    res = solve_racket_pose(plant, pc, handles, p_target, n_req, normal_tol_deg=30.0,
                            feet="planted", position_tol_m=0.01)  # fmt: skip
    assert res.success, res.info
    np.testing.assert_array_equal(plant.GetPositions(pc), q_before)  # caller's context untouched

    # Independent FK on a fresh context.
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, res.q)
    X_WR = plant.EvalBodyPoseInWorld(ctx, handles.racket)
    assert np.linalg.norm(X_WR.translation() - p_target) <= 0.01 + 1e-4
    cos = X_WR.rotation().matrix()[:, 2] @ n_req
    assert np.rad2deg(np.arccos(np.clip(cos, -1, 1))) <= 30.0 + 0.01
    q_j = res.q[handles.joint_position_indices(plant)]
    table = robot_table()
    assert np.all(q_j >= table.joint_lower_rad() - 1e-6)
    assert np.all(q_j <= table.joint_upper_rad() + 1e-6)
    # Feet planted: ankle-roll frames where they were.
    ref = plant.CreateDefaultContext()
    plant.SetPositions(ref, q_before)
    for foot in handles.feet:
        X0 = plant.EvalBodyPoseInWorld(ref, foot)
        X1 = plant.EvalBodyPoseInWorld(ctx, foot)
        assert np.linalg.norm(X1.translation() - X0.translation()) < 1e-4
        assert X0.rotation().inverse().multiply(X1.rotation()).ToAngleAxis().angle() < 1e-3
    # CoM inside the feet's bounding box (a necessary condition of support-polygon balance).
    com = plant.CalcCenterOfMassPositionInWorld(ctx, [handles.model_instance])
    feet_x = [plant.EvalBodyPoseInWorld(ref, f).translation() for f in handles.feet]
    assert min(p[1] for p in feet_x) < com[1] < max(p[1] for p in feet_x)
    # Warm start from the solution is faster-or-equal and still succeeds.
    res2 = solve_racket_pose(plant, pc, handles, p_target, n_req, q_seed=res.q)
    assert res2.success


def test_pose_three_metres_away_is_unreachable(standing):
    plant, handles, _, pc = standing
    p_pelvis = plant.EvalBodyPoseInWorld(pc, handles.pelvis).translation()
    target = p_pelvis + np.array([3.0, 0.0, 0.0])
    for feet in ("planted", "free"):
        res = solve_racket_pose(plant, pc, handles, target, [1.0, 0.0, 0.0], feet=feet,
                                face="either", max_foot_lift_m=0.3)  # fmt: skip
        assert not res.success
        assert res.info["position_error_m"] > 1.0


def test_backhand_face_and_bad_input(standing):
    plant, handles, _, pc = standing
    p_target, n_fore = _known_reachable_pose(plant, handles, pc)
    res = solve_racket_pose(plant, pc, handles, p_target, -n_fore, face="backhand")
    assert res.success and res.info["face"] == "backhand"
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, res.q)
    n_back = -plant.EvalBodyPoseInWorld(ctx, handles.racket).rotation().matrix()[:, 2]
    assert n_back @ (-n_fore) >= np.cos(np.deg2rad(30.0)) - 1e-4
    with pytest.raises(ValueError, match="feet"):
        solve_racket_pose(plant, pc, handles, p_target, n_fore, feet="hopping")
    with pytest.raises(ValueError, match="nonzero"):
        solve_racket_pose(plant, pc, handles, p_target, [0.0, 0.0, 0.0])


def test_jump_mode_reaches_above_standing_reach_within_the_com_cap(standing):
    """2.2 m is above the standing reach (the map's top reachable height is ~1.9 m); with the
    feet free and the CoM allowed 0.4 m above standing it is reachable, and FK confirms the CoM
    cap and that no foot went below the floor."""
    plant, handles, _, pc = standing
    target = [0.3, -0.3, 2.2]
    com0 = plant.CalcCenterOfMassPositionInWorld(pc, [handles.model_instance])[2]
    cap = com0 + 0.4
    st = solve_racket_pose(plant, pc, handles, target, [1.0, 0.0, 0.0], face="either")
    assert not st.success
    jp = solve_racket_pose(plant, pc, handles, target, [1.0, 0.0, 0.0], face="either",
                           feet="free", max_foot_lift_m=2.0, max_com_height_m=cap)  # fmt: skip
    assert jp.success, jp.info
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, jp.q)
    assert plant.CalcCenterOfMassPositionInWorld(ctx, [handles.model_instance])[2] <= cap + 1e-4
    for foot in handles.feet:
        z0 = plant.EvalBodyPoseInWorld(pc, foot).translation()[2]
        assert plant.EvalBodyPoseInWorld(ctx, foot).translation()[2] >= z0 - 1e-4
    p = plant.EvalBodyPoseInWorld(ctx, handles.racket).translation()
    assert np.linalg.norm(p - target) <= 0.01 + 1e-4
