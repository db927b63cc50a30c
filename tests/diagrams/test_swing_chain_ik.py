"""The striker's held-stance racket IK (hb_drake.kinematics.racket_arm_ik) on the racket's chain
(hb_drake.kinematics.swing_chain), checked against the full plant's forward kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.kinematics.racket_arm_ik import SWING_JOINT_NAMES, solve_arm_pose
from hb_drake.kinematics.swing_chain import (
    CHAIN_JOINT_NAMES, build_swing_chain, check_against,
)  # fmt: skip
from hb_drake.models.drake_plant import set_home_state
from hb_drake.models.robot_table import JOINT_NAMES, robot_table


@pytest.fixture(scope="module")
def standing(drake_plant):
    """The home stance at (-2, 0.3), yawed 0.4 rad, waist rolled and pitched off zero: a pose
    where a chain that ignored the base pose or the held waist joints would be caught."""
    plant, _, handles, diagram = drake_plant
    ctx = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    set_home_state(plant, pc, handles, base_xy_m=(-2.0, 0.3), base_yaw_rad=0.4)
    q = plant.GetPositions(pc).copy()
    idx = handles.joint_position_indices(plant)
    q[idx[JOINT_NAMES.index("waist_roll_joint")]] = 0.05
    q[idx[JOINT_NAMES.index("waist_pitch_joint")]] = -0.08
    plant.SetPositions(pc, q)
    return plant, handles, pc


def test_the_chain_has_the_waist_and_right_arm_only():
    chain = build_swing_chain()
    assert chain.plant.num_positions() == len(CHAIN_JOINT_NAMES) == 10
    assert set(SWING_JOINT_NAMES) <= set(CHAIN_JOINT_NAMES)


def test_chain_forward_kinematics_matches_the_plant(standing):
    plant, handles, pc = standing
    chain = build_swing_chain()
    assert check_against(chain, plant, pc, handles) < 1e-9
    # A chain missing a joint is caught: the racket pose depends on every chain joint.
    ctx = plant.CreateDefaultContext()
    q = plant.GetPositions(pc).copy()
    idx = handles.joint_position_indices(plant)
    q[idx[JOINT_NAMES.index("right_elbow_joint")]] += 0.5
    plant.SetPositions(ctx, q)
    broken = build_swing_chain()
    broken.joint_pos = broken.joint_pos.copy()
    broken.joint_pos[CHAIN_JOINT_NAMES.index("right_elbow_joint")] = JOINT_NAMES.index(
        "left_elbow_joint")
    with pytest.raises(RuntimeError, match="racket pose differs"):
        check_against(broken, plant, ctx, handles)


def _moved_arm_target(plant, handles, pc):
    """A racket pose the held stance reaches: the current pose with the right arm moved."""
    q = plant.GetPositions(pc).copy()
    idx = handles.joint_position_indices(plant)
    for name, val in {"right_shoulder_pitch_joint": -1.0, "right_shoulder_roll_joint": -0.4,
                      "right_elbow_joint": 0.5, "waist_yaw_joint": 0.2}.items():  # fmt: skip
        q[idx[JOINT_NAMES.index(name)]] = val
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    X_WR = plant.EvalBodyPoseInWorld(ctx, handles.racket)
    return X_WR.translation(), X_WR.rotation().matrix()[:, 2]


def test_arm_ik_reaches_the_target_and_holds_everything_else(standing):
    plant, handles, pc = standing
    p, n = _moved_arm_target(plant, handles, pc)
    home = robot_table().home_q_rad()
    r = solve_arm_pose(plant, pc, handles, p, n, "forehand", q_nominal_joints=home,
                       joint_weights=np.ones(29), position_tol_m=0.005, normal_tol_deg=3.0)
    assert r.success, r.info
    # By the caller's plant: the racket where asked, the face as asked.
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, r.q)
    X_WR = plant.EvalBodyPoseInWorld(ctx, handles.racket)
    assert np.linalg.norm(X_WR.translation() - p) < 0.006
    assert np.rad2deg(np.arccos(np.clip(X_WR.rotation().matrix()[:, 2] @ n, -1, 1))) < 3.5
    # Everything but the swing joints exactly as it was: base, legs, waist roll/pitch, shuttle.
    q0 = plant.GetPositions(pc)
    idx = handles.joint_position_indices(plant)
    moved = {int(idx[JOINT_NAMES.index(nm)]) for nm in SWING_JOINT_NAMES}
    held = [i for i in range(plant.num_positions()) if i not in moved]
    np.testing.assert_array_equal(r.q[held], q0[held])


def test_arm_ik_fails_out_of_reach(standing):
    plant, handles, pc = standing
    p_far = plant.EvalBodyPoseInWorld(pc, handles.pelvis).translation() + [0.0, 0.0, 2.5]
    r = solve_arm_pose(plant, pc, handles, p_far, np.array([1.0, 0.0, 0.0]), "forehand",
                       q_nominal_joints=robot_table().home_q_rad(), joint_weights=np.ones(29))
    assert not r.success
    assert r.info["position_error_m"] > 0.5
