"""Joint torque feedforward of a planned joint trajectory, by Drake's inverse dynamics.

tau_ff = M(q_d) q̈_d + C(q_d, q̇_d) q̇_d - tau_g(q_d) on the upper body (waist and both arms),
from ``MultibodyPlant.CalcInverseDynamics`` with the gravity force element's contribution
(``CalcForceElementsContribution``) as the applied forces, evaluated at the commanded state with
the floating base held where it is and at rest (zero base velocity and acceleration).

Why the upper body only: with the pelvis held still, the torque each waist/arm joint must supply
depends only on the motion of the links outboard of it, so the feet's contact forces (unknown
here) do not enter; the leg torques do depend on them, and the stiff stance PD (or a balance
controller that knows the contact forces) supplies those.

How it reaches the robot: the plant's PD-controlled actuators add the actuation input to the PD
law and clip the sum at the effort limit, u = clamp(-Kp (q - q_d) - Kd (v - v_d) + u_ff, -e, e)
(Drake ``JointActuator::set_controller_gains`` documentation, drake/multibody/tree/
joint_actuator.h, and the "Actuation" section of MultibodyPlant's documentation), so tau_ff goes
to ``plant.get_actuation_input_port(model_instance)``. MuJoCo's position actuators give the same
law with u_ff folded into the control: ctrl = q_d + u_ff / Kp for force = Kp (ctrl - q) - Kd q̇,
clipped by the actuator's force range (:func:`mujoco_ctrl_with_feedforward`).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import MultibodyForces

from hb_drake.models.robot_table import JOINT_NAMES, NUM_JOINTS

UPPER_BODY = slice(12, 29)  # waist (3) and both arms (14), JOINT_NAMES order


class InverseDynamicsFeedforward:
    """tau_ff (29,) N·m, JOINT_NAMES order, zero outside ``joints`` (see the module docstring).

    Args:
        plant: a finalized plant holding the robot (a scratch context is used, fully
            overwritten on every call).
        handles: ``G1PlantHandles``.
        joints: the joints that get feedforward (a slice or index array over JOINT_NAMES).
    """

    def __init__(self, plant, handles, joints=UPPER_BODY):
        if not plant.is_finalized():
            raise ValueError("InverseDynamicsFeedforward needs a finalized plant")
        self._plant, self._h = plant, handles
        self._ctx = plant.CreateDefaultContext()
        self._forces = MultibodyForces(plant)
        self._q_idx = handles.joint_position_indices(plant)
        self._v_idx = handles.joint_velocity_indices(plant)
        self._mask = np.zeros(NUM_JOINTS, bool)
        self._mask[joints] = True
        self._nv = plant.num_velocities()
        self._effort = np.array([a.effort_limit() for a in handles.actuators])
        if [a.joint().name() for a in handles.actuators] != list(JOINT_NAMES):
            raise ValueError("actuators are not in JOINT_NAMES order")

    @property
    def effort_limit_Nm(self) -> np.ndarray:
        return self._effort.copy()

    def torque(self, x_robot, q_d, v_d, vdot_d) -> np.ndarray:
        """tau_ff (29,) for the commanded joint state (q_d, v_d, vdot_d) (29 each), the base
        pose from ``x_robot`` ([q, v] of the robot's instance)."""
        plant, ctx = self._plant, self._ctx
        plant.SetPositionsAndVelocities(ctx, self._h.model_instance, x_robot)
        q = plant.GetPositions(ctx)
        q[self._q_idx] = q_d
        v = np.zeros(self._nv)
        v[self._v_idx] = v_d
        plant.SetPositions(ctx, q)
        plant.SetVelocities(ctx, v)
        vdot = np.zeros(self._nv)
        vdot[self._v_idx] = vdot_d
        self._forces.SetZero()
        plant.CalcForceElementsContribution(ctx, self._forces)  # gravity
        tau = plant.CalcInverseDynamics(ctx, vdot, self._forces)[self._v_idx]
        return np.where(self._mask, tau, 0.0)


def mujoco_ctrl_with_feedforward(q_d, v_d, tau_ff, kp, kd) -> np.ndarray:
    """The position-actuator control (29,) that makes MuJoCo's force Kp (ctrl - q) - Kd q̇ equal
    Drake's -Kp (q - q_d) - Kd (q̇ - v_d) + u_ff: ctrl = q_d + (Kd v_d + u_ff) / Kp."""
    kp = np.asarray(kp, float)
    return np.asarray(q_d, float) + (np.asarray(kd, float) * np.asarray(v_d, float)
                                     + np.asarray(tau_ff, float)) / kp  # fmt: skip
