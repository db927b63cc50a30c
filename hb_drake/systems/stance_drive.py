"""StanceDrive: the jump's push and landing on the legs (hb_drake.control.stance_drive) as a
LeafSystem between the balance controller and the plant's actuation input.

Each tick (``rate_hz``) it reads the jump phase from Legwork. With ``DriveGains.push_by_drive``
/ ``land_by_drive`` (off by default: the balance QP pushes and lands) in the push (PHASE_PUSH: the
crouch and the push) and the landing (PHASE_LAND) the leg torques are the stance drive's,
pushing the feet (both in the push, those on the floor in the landing) so the CoM follows the com_reference (p, v, a; its active flag is for
the balance QP and is not read here); the waist and arm torques, and every torque in any other
phase or while no foot is on the floor (flight), are the balance controller's, passed through.

Ports:
  inputs  "robot_state" (the instance's q, v), "balance_actuation" (29, N m),
          "jump_phase" (1: PHASE_*), "com_reference" (10: p, v, a, active; W),
          "pelvis_pitch" (1: the planned pelvis pitch, rad, + leaning forward)
  outputs "actuation" (29, N m) -> the plant's actuation input
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from hb_drake.control.balance_model import DrakeBalanceModel
from hb_drake.control.stance_drive import DriveGains, stance_torques, wanted_wrench
from hb_drake.models.robot_table import NUM_JOINTS

PHASE_NONE, PHASE_PUSH, PHASE_FLIGHT, PHASE_LAND = 0.0, 1.0, 2.0, 3.0


class StanceDrive(LeafSystem):
    """Jump push and landing torques on the legs (see the module docstring)."""

    def __init__(self, plant, handles, rate_hz: float, planted_height_m: float,
                 gains: DriveGains | None = None):  # fmt: skip
        super().__init__()
        self._plant, self._gains = plant, gains or DriveGains()
        # The landing holds the pelvis upright in pitch too (no flight follows it).
        g = self._gains
        self._land_gains = dataclasses.replace(g, kp_pitch_per_s2=g.kp_rot_per_s2,
                                               kd_pitch_per_s=g.kd_rot_per_s,
                                               kp_z_per_s2=g.land_kp_z_per_s2,
                                               kd_z_per_s=g.land_kd_z_per_s)  # fmt: skip
        self._model = DrakeBalanceModel(plant, handles, planted_height_m=planted_height_m)
        self._scratch = plant.CreateDefaultContext()  # overwritten every tick
        self._mi = handles.model_instance
        self._robot_state = self.DeclareVectorInputPort(
            "robot_state", plant.num_multibody_states(handles.model_instance))
        self._balance = self.DeclareVectorInputPort("balance_actuation", NUM_JOINTS)
        self._phase = self.DeclareVectorInputPort("jump_phase", 1)
        self._com_ref = self.DeclareVectorInputPort("com_reference", 10)
        self._pitch = self.DeclareVectorInputPort("pelvis_pitch", 1)
        self._legs_index = self.DeclareDiscreteState(12)
        self._on_index = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / rate_hz, 0.0, self._update)
        self.DeclareForcedDiscreteUpdateEvent(self._update)  # one tick on demand (tests)
        self.DeclareVectorOutputPort(
            "actuation", NUM_JOINTS, self._calc_actuation,
            {self.input_port_ticket(self._balance.get_index()),
             self.discrete_state_ticket(self._legs_index),
             self.discrete_state_ticket(self._on_index)})  # fmt: skip

    def _update(self, context, discrete_state) -> None:
        phase = float(self._phase.Eval(context)[0])
        on, tau = 0.0, np.zeros(12)
        if phase == PHASE_FLIGHT:
            # Past the planned take-off with a foot still down: the legs push no more (their
            # gravity only), so no torque meant for a body in the air acts through the floor.
            ctx = self._scratch
            self._plant.SetPositionsAndVelocities(ctx, self._mi, self._robot_state.Eval(context))
            planted = self._model.planted(ctx)
            if any(planted):
                tau = stance_torques(self._model, ctx, (False, False), np.zeros(3), np.zeros(3),
                                     self._gains)  # fmt: skip
                on = 1.0
        elif (phase == PHASE_PUSH and self._gains.push_by_drive) or (
                phase == PHASE_LAND and self._gains.land_by_drive):
            ctx = self._scratch
            self._plant.SetPositionsAndVelocities(ctx, self._mi, self._robot_state.Eval(context))
            # The push keeps both feet planted (a sole corner lifting a few mm must not move the
            # load onto the other foot); the landing loads the feet that are down.
            planted = (True, True) if phase == PHASE_PUSH else self._model.planted(ctx)
            if any(planted):
                r = self._com_ref.Eval(context)
                g = self._gains if phase == PHASE_PUSH else self._land_gains
                F, M = wanted_wrench(self._model, ctx, r[0:3], r[3:6], r[6:9], g,
                                     float(self._pitch.Eval(context)[0]))  # fmt: skip
                tau = stance_torques(self._model, ctx, planted, F, M, g)
                on = 1.0
        discrete_state.get_mutable_vector(self._legs_index).SetFromVector(tau)
        discrete_state.get_mutable_vector(self._on_index).SetFromVector([on])

    def _calc_actuation(self, context, output) -> None:
        u = np.array(self._balance.Eval(context), float)
        if context.get_discrete_state(self._on_index).get_value()[0] > 0.5:
            u[:12] = context.get_discrete_state(self._legs_index).get_value()
        output.SetFromVector(u)
