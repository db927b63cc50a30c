"""A jump return's racket aim corrected in flight (pure kinematics on a scratch context).

The arm plan of a jump return is made on the standing body before the crouch, for a pelvis
risen by the expected rise (``JumpHit.rise_m``) and turned as it stood. The body that flies is
another: its rise varies from jump to jump and the arm's swing turns it (0.05-0.1 rad of pitch
and yaw in flight on the rally's jumps), and the racket centre passed 1-5 cm outside the 0.1 m
string bed on most missed jump returns. Once both feet are off the floor the body's path to the
hit is ballistic: its CoM moves as v t + g t^2 / 2. So on each command tick of the last
``window_s`` before the hit, the planned hit posture is placed on the measured body moved by
that path, and the racket centre's miss of the shuttle's planned point is taken out by a
damped least-squares step of the swing joints (waist yaw and right arm) on the racket centre's
translational Jacobian there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from hb_drake.kinematics.racket_arm_ik import SWING_JOINT_NAMES
from hb_drake.models.robot_table import JOINT_NAMES

GRAVITY_W_MPS2 = np.array([0.0, 0.0, -9.81])


@dataclass(frozen=True)
class AerialAimParams:
    """``window_s``: the correction acts this long before the shuttle's hit time (0: off);
    ``max_miss_m``: a predicted miss beyond this is left alone (the prediction is off, not the
    aim); ``damping_m``: the least-squares damping; ``airborne_foot_z_m``: both foot bodies
    above this height (m, W) count as off the floor."""

    window_s: float = 0.0
    max_miss_m: float = 0.2
    damping_m: float = 0.05
    airborne_foot_z_m: float = 0.05


class AerialAim:
    """The swing joints' correction (29,) rad for a jump return's hit (module docstring)."""

    def __init__(self, plant, handles, params: AerialAimParams):
        self._plant, self._h, self.params = plant, handles, params
        self._ctx = plant.CreateDefaultContext()  # overwritten on every use
        self._q_idx = handles.joint_position_indices(plant)
        self._cols = np.array([JOINT_NAMES.index(n) for n in SWING_JOINT_NAMES])
        v_idx = handles.joint_velocity_indices(plant)
        self._v_cols = v_idx[self._cols]

    def correction(self, x_robot, q_hit: np.ndarray, p_shuttle_W_m: np.ndarray,
                   dt_to_hit_s: float) -> np.ndarray | None:
        """dq (29,) rad on the swing joints that moves the racket centre of the hit posture
        ``q_hit`` (29,) onto ``p_shuttle_W_m`` at the hit ``dt_to_hit_s`` from now, on the body
        of state ``x_robot`` (the instance's q, v) flying ballistically until then; None while
        a foot is on the floor or when the predicted miss exceeds ``max_miss_m``."""
        plant, h, ctx, p = self._plant, self._h, self._ctx, self.params
        plant.SetPositionsAndVelocities(ctx, h.model_instance, np.asarray(x_robot, float))
        if min(plant.EvalBodyPoseInWorld(ctx, f).translation()[2] for f in h.feet) <= (
                p.airborne_foot_z_m):
            return None
        v_com = plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx, [h.model_instance])
        dt = max(float(dt_to_hit_s), 0.0)
        shift = v_com * dt + 0.5 * GRAVITY_W_MPS2 * dt * dt
        q = plant.GetPositions(ctx)
        q[self._q_idx] = q_hit
        plant.SetPositions(ctx, q)
        frame = h.racket.body_frame()
        p_racket = plant.EvalBodyPoseInWorld(ctx, h.racket).translation() + shift
        miss = np.asarray(p_shuttle_W_m, float) - p_racket
        if not np.all(np.isfinite(miss)) or np.linalg.norm(miss) > p.max_miss_m:
            return None
        world = plant.world_frame()
        J = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, frame,
                                                    np.zeros(3), world, world)[:, self._v_cols]
        step = J.T @ np.linalg.solve(J @ J.T + p.damping_m**2 * np.eye(3), miss)
        dq = np.zeros(len(JOINT_NAMES))
        dq[self._cols] = step
        return dq


__all__ = ["AerialAim", "AerialAimParams"]
