"""A jump plan's command-tick pieces for :class:`hb_drake.systems.legwork.Legwork`: its phase
(push, flight, landing), the balance QP's momentum gains for that phase, and the in-flight leg
targets that put the feet where the body should land."""

from __future__ import annotations

import numpy as np

from hb_drake.control.jump_landing import landing_leg_joints
from hb_drake.control.leg_plan import LegPlan
from hb_drake.models.robot_table import NUM_JOINTS
from hb_drake.systems.balance_controller import MOMENTUM_GAIN_NAMES
from hb_drake.systems.stance_drive import PHASE_FLIGHT, PHASE_LAND, PHASE_PUSH


class JumpCommands:
    """Args: the plant and handles, the ``DrakeBalanceModel`` (planted feet), the
    ``JumpParams``, and two scratch contexts of the plant (the landing IK's, the planted-feet
    check's), overwritten on every call."""

    def __init__(self, plant, handles, model, jp, ik_ctx, feet_ctx):
        self._plant, self._handles, self._model, self._jp = plant, handles, model, jp
        self._ik_ctx, self._feet_ctx = ik_ctx, feet_ctx
        # The balance QP's momentum gains per jump phase (JumpParams' push_* / land_* values).
        self._phase_gains = {
            phase: np.array([getattr(jp, f"{prefix}_{n}") for n in MOMENTUM_GAIN_NAMES])
            for phase, prefix in ((PHASE_PUSH, "push"), (PHASE_FLIGHT, "land"),
                                  (PHASE_LAND, "land"))}  # fmt: skip
        self._no_gains = np.full(len(MOMENTUM_GAIN_NAMES), np.nan)

    def gains(self, phase: float) -> np.ndarray:
        """[k_ang, kp_rot, kd_rot] for ``phase``; NaN outside a jump (the QP's own)."""
        return self._phase_gains.get(phase, self._no_gains)

    def phase(self, prev: float, plan: LegPlan, t: float, x_robot) -> float:
        """The jump's phase at ``t`` from the last one ``prev``: the push until the planned
        take-off, the flight until a foot is on the floor (after ``unplant_s``), then the
        landing."""
        if t < plan.events["t_takeoff_s"]:
            return PHASE_PUSH
        if prev == PHASE_LAND:
            return PHASE_LAND
        if t < plan.events["t_takeoff_s"] + self._jp.unplant_s:
            return PHASE_FLIGHT
        self._plant.SetPositionsAndVelocities(self._feet_ctx, self._handles.model_instance,
                                              x_robot)  # fmt: skip
        return PHASE_LAND if any(self._model.planted(self._feet_ctx)) else PHASE_FLIGHT

    def command(self, phase: float, plan: LegPlan, t: float, i: int, x_robot, offset, com,
                q_home_legs) -> np.ndarray:  # fmt: skip
        """The command tick's jump part in ``phase``: with ``land_reactive``, in flight after
        ``retract_s``, ``offset`` (58, in place) gets the leg joints that put the feet where the
        flying body should land on the measured pelvis (``landing_leg_joints``; grid sample
        ``i`` seeds them); in the landing the CoM reference is the standing CoM at rest,
        whenever touch-down came. Returns the CoM reference (10)."""
        if (phase == PHASE_FLIGHT and self._jp.land_reactive
                and t >= plan.events["t_takeoff_s"] + self._jp.retract_s):
            self._plant.SetPositionsAndVelocities(self._ik_ctx, self._handles.model_instance,
                                                  x_robot)  # fmt: skip
            offset[:12] = landing_leg_joints(self._plant, self._ik_ctx, self._handles,
                                             self._model, plan, self._jp, plan.q_legs[i])
            offset[:12] -= q_home_legs
            offset[NUM_JOINTS:NUM_JOINTS + 12] = 0.0
        if phase == PHASE_LAND:
            return np.concatenate([plan.com_p_W[-1], np.zeros(7)])
        return com
