"""A standing robot whose right foot is off its home pose, for the stance-return and jump-gate
tests (the legs' and Legwork's)."""

from __future__ import annotations

from pydrake.math import RigidTransform, RollPitchYaw

from hb_drake.control.leg_plan import foot_poses, leg_ik
from hb_drake.models.drake_plant import set_home_state


def right_foot_off(plant, h, base_xy_m, base_yaw_rad: float, dy_m: float, yaw_rad: float = 0.0):
    """(a plant context at home with the right leg's joints moved, by the leg IK on the home
    pelvis, so its foot stands ``dy_m`` to the left (+: inward) and turned ``yaw_rad``; the home
    foot poses)."""
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, h, base_xy_m, base_yaw_rad)
    home = foot_poses(plant, ctx, h)
    target = RigidTransform(RollPitchYaw(0.0, 0.0, yaw_rad).ToRotationMatrix() @ home[1].rotation(),
                            home[1].translation() + [0.0, dy_m, 0.0])  # fmt: skip
    q_idx = h.joint_position_indices(plant)
    q_legs, res = leg_ik(plant, ctx, h, plant.EvalBodyPoseInWorld(ctx, h.pelvis),
                         [home[0], target], plant.GetPositions(ctx)[q_idx[:12]])  # fmt: skip
    assert res < 1e-4, f"the right foot's IK missed by {res}"
    q = plant.GetPositions(ctx)
    q[q_idx[:12]] = q_legs
    plant.SetPositions(ctx, q)
    return ctx, home
