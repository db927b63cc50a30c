"""Legwork: the model-based player's legs — side steps (hb_drake.control.footwork) and jumps
(hb_drake.control.jump) — as a LeafSystem between the estimator, the striker and the balance
controller.

Planning (``planning_rate_hz``, an unrestricted update): once per serve, when the predicted
crossing is valid, a crossing in the jump band gets a jump with its apex at the crossing time,
else one that is out of the standing reach or in front of the body centre gets a side step
(none when there is no time for it). While a plan is active, the crossing handed to the striker
is the predicted one less the body's planned displacement at the hit (the jump's rise, the
step's lateral move), so the striker's arm IK, made on the standing body, puts the racket on
the shuttle once the legs have moved the body there. Plans stay in the abstract state until they
end; every plan made is summarized (kind, foot placements, step and jump timing) in the
context's history (:meth:`history`) for the log.

With the jump gate (``enable_jump_gate``) a jump is refused, and its refusal logged, when a foot
stands off its home pose by more than the jump tolerances or the plan's leg IK misses
(hb_drake.control.stance_return). With the stance return (``enable_stance_return``) feet off
their home poses are stepped back when no shuttle is on its way, or when the return ends before
the next hit; a shuttle due while the feet still move is handed to the striker as invalid.

Commands (``command_rate_hz``, a discrete update): the plan sampled at t + half a command
period: leg joint targets as an offset (58: q (29), v (29); zero outside the legs) that a C++
Adder adds to the striker's desired state (whose legs hold the home posture), the support
weights and the CoM reference for the BalanceController. Without a plan: zero offset, support
(-1, -1) (planted when on the floor) and an inactive CoM reference.

Ports:
  inputs  "predicted_crossing" (5), "robot_state" (the instance's q, v), "jump_request" (2:
          the striker's apex time s and valid; optional — connected, jumps come only from it,
          each planned once with its apex at that time, the crossing handed on unchanged)
  outputs "crossing_for_striker" (5), "leg_offset" (58), "support" (2), "com_reference" (10),
          "jump_phase" (1: hb_drake.systems.stance_drive PHASE_*: the crouch and push until the
          planned take-off, then flight until a foot is on the floor again, then the landing
          until the plan ends; in the landing the CoM reference is the standing CoM at rest),
          "pelvis_pitch" (1: the plan's pelvis pitch, rad, + leaning forward),
          "momentum_gains" (3: the balance QP's k_ang, kp_rot, kd_rot for the jump's phase —
          the push regulates the centroidal angular momentum to zero with the pelvis free, the
          flight and landing hold the pelvis upright; NaN outside a jump: the QP's own)
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from hb_drake.control.balance_model import DrakeBalanceModel
from hb_drake.control.footwork import FootworkParams, plan_side_step, side_step_offset
from hb_drake.control.jump import JumpParams, full_rise_crossing_m, striker_shift_m, wants_jump
from hb_drake.control.jump_landing import landing_leg_joints
from hb_drake.control.leg_plan import LegPlan
from hb_drake.control.stance_return import StanceGuard
from hb_drake.models.robot_table import NUM_JOINTS, robot_table
from hb_drake.systems.balance_controller import MOMENTUM_GAIN_NAMES
from hb_drake.systems.legwork_state import (SAME_SERVE_S as _SAME_SERVE_S, LegworkState,
                                            jump_decided, last_dropped)  # fmt: skip
from hb_drake.systems.stance_drive import PHASE_FLIGHT, PHASE_LAND, PHASE_NONE, PHASE_PUSH

class Legwork(LeafSystem):
    """Footwork and jumps for the model-based player (see the module docstring)."""

    def __init__(self, plant, handles, config, footwork: FootworkParams | None = None,
                 jump: JumpParams | None = None, enable_footwork: bool = True,
                 enable_jump: bool = True, planted_height_m: float = 0.025,
                 enable_stance_return: bool = False, enable_jump_gate: bool = False):  # fmt: skip
        super().__init__()
        self._plant, self._handles = plant, handles
        # Unset: the config's legwork.footwork / legwork.jump.
        self._fw = footwork or FootworkParams(**dataclasses.asdict(config.legwork.footwork))
        self._jp = jump or JumpParams(**dataclasses.asdict(config.legwork.jump))
        # The balance QP's momentum gains per jump phase (JumpParams' push_* / land_* values).
        self._phase_gains = {
            phase: np.array([getattr(self._jp, f"{prefix}_{n}") for n in MOMENTUM_GAIN_NAMES])
            for phase, prefix in ((PHASE_PUSH, "push"), (PHASE_FLIGHT, "land"),
                                  (PHASE_LAND, "land"))}  # fmt: skip
        self._no_gains = np.full(len(MOMENTUM_GAIN_NAMES), np.nan)
        self._enable = (enable_footwork, enable_jump)
        self._guard = StanceGuard(plant, handles, config, self._fw, enable_jump_gate,
                                  enable_stance_return)  # fmt: skip
        self._scratch = plant.CreateDefaultContext()  # overwritten on every plan
        self._feet_ctx = plant.CreateDefaultContext()  # overwritten on every landing check
        self._model = DrakeBalanceModel(plant, handles, planted_height_m=planted_height_m)
        self._q_home_legs = robot_table().home_q_rad()[:12].astype(float)
        c = config.striker
        self._z_swing_max_m = float(c.hit_height_range_m[1])
        self._crossing = self.DeclareVectorInputPort("predicted_crossing", 5)
        self._jump_request = self.DeclareVectorInputPort("jump_request", 2)
        self._robot_state = self.DeclareVectorInputPort(
            "robot_state", plant.num_multibody_states(handles.model_instance))
        self._state_index = self.DeclareAbstractState(AbstractValue.Make(LegworkState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(1.0 / c.planning_rate_hz, 0.0, self._plan)
        self._period_s = 1.0 / c.command_rate_hz
        self._offset_index = self.DeclareDiscreteState(2 * NUM_JOINTS)
        self._support_index = self.DeclareDiscreteState([-1.0, -1.0])
        self._com_index = self.DeclareDiscreteState(10)
        self._phase_index = self.DeclareDiscreteState([PHASE_NONE])
        self._pitch_index = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period_s, 0.0, self._command)
        self.DeclareVectorOutputPort("crossing_for_striker", 5, self._calc_crossing,
                                     {self.input_port_ticket(self._crossing.get_index()),
                                      self.abstract_state_ticket(self._state_index)})  # fmt: skip
        self.DeclareStateOutputPort("leg_offset", self._offset_index)
        self.DeclareStateOutputPort("support", self._support_index)
        self.DeclareStateOutputPort("com_reference", self._com_index)
        self.DeclareStateOutputPort("jump_phase", self._phase_index)
        self.DeclareStateOutputPort("pelvis_pitch", self._pitch_index)
        self.DeclareVectorOutputPort("momentum_gains", len(MOMENTUM_GAIN_NAMES), self._calc_gains,
                                     {self.discrete_state_ticket(self._phase_index)})

    # ---- state access ------------------------------------------------------------------
    def state(self, context) -> LegworkState:
        return context.get_abstract_state(self._state_index).get_value()

    def history(self, context) -> list[dict]:
        """Every plan made so far (kind, times, foot placements, jump numbers)."""
        return list(self.state(context).history)

    def restart(self, context) -> None:
        """Back to start-up (after a fall): no plan, the default commands; the plans made so far
        stay in the history."""
        history = self.state(context).history
        self.SetDefaultContext(context)
        context.SetAbstractState(self._state_index, LegworkState(history=history))

    def set_plan(self, context, plan: LegPlan, shift_W=(0.0, 0.0, 0.0)) -> None:
        """Make ``plan`` the active one (benches)."""
        st = self.state(context)
        context.SetAbstractState(self._state_index, LegworkState(
            plan, tuple(shift_W), plan.t_contact_s, st.history + (plan.summary(shift_W),)))

    # ---- planning ----------------------------------------------------------------------
    def _plan(self, context, state) -> None:
        st = self.state(context)
        t = context.get_time()
        if st.plan is not None and t > st.plan.end_s:
            st = LegworkState(None, (0.0, 0.0, 0.0), st.t_cross_s, st.history)
            state.get_mutable_abstract_state(self._state_index).set_value(st)
        crossing = self._crossing.Eval(context)
        valid = crossing[4] > 0.5 and np.all(np.isfinite(crossing[:4]))
        by_request = self._jump_request.HasValue(context)
        if by_request and self._plan_requested_jump(context, state, st, t):
            return
        if (st.plan is not None and st.plan.kind == "jump" and not st.on_request and valid
                and t < st.plan.events["t_start_s"] and not self._wants_jump(crossing[3])
                and abs(crossing[0] - st.t_cross_s) < _SAME_SERVE_S):
            # The estimate has left the jump band before the crouch: the plan is dropped (an
            # early, noisy prediction must not crouch the robot under a low ball); a later
            # estimate back in the band plans again.
            dropped = last_dropped(st.history)
            state.get_mutable_abstract_state(self._state_index).set_value(
                LegworkState(None, (0.0, 0.0, 0.0), st.t_cross_s, dropped))
            return
        if st.plan is not None:
            return
        if not valid:  # no shuttle on its way: the feet may go home
            ret = self._return_plan(context, st, t, np.inf)
            if ret is not None:
                state.get_mutable_abstract_state(self._state_index).set_value(LegworkState(
                    ret[0], ret[1], st.t_cross_s, st.history + (ret[0].summary(ret[1]),)))
            return
        t_c, p_C = float(crossing[0]), np.asarray(crossing[1:4], float)
        if (np.isfinite(st.t_cross_s) and abs(t_c - st.t_cross_s) < _SAME_SERVE_S
                and not (self._enable[1] and self._wants_jump(p_C[2])
                         and not jump_decided(st.history, t_c))):
            return  # this serve was decided already (a jump is decided until one is kept)
        plant, h, ctx = self._plant, self._handles, self._scratch
        plant.SetPositionsAndVelocities(ctx, h.model_instance, self._robot_state.Eval(context))
        plan, shift = None, np.zeros(3)
        if self._wants_jump(p_C[2]) and not by_request:
            if self._enable[1]:
                plan, refused = self._guard.jump(ctx, p_C[2], t_c, self._jp, t)
                if refused is not None:
                    st = dataclasses.replace(st, history=st.history + (refused,))
                if plan is not None:
                    shift[2] = striker_shift_m(p_C[2], self._jp)
        elif self._enable[0]:
            X_WP = plant.EvalBodyPoseInWorld(ctx, h.pelvis)
            y_W = X_WP.rotation().matrix()[:, 1].copy()
            y_W[2] = 0.0
            y_W /= np.linalg.norm(y_W)
            d = side_step_offset(float((p_C - X_WP.translation()) @ y_W), self._fw)
            if d != 0.0:
                plan = plan_side_step(plant, ctx, h, t, d, t_c, self._fw)
                if plan is not None:
                    shift = d * y_W
        if plan is None and not self._wants_jump(p_C[2]):
            ret = self._return_plan(context, st, t, t_c)
            if ret is not None:
                plan, shift = ret[0], np.asarray(ret[1])
        history = st.history + ((plan.summary(shift),) if plan is not None else ())
        state.get_mutable_abstract_state(self._state_index).set_value(
            LegworkState(plan, tuple(shift) if plan is not None else (0.0, 0.0, 0.0), t_c,
                         history))  # fmt: skip

    def _plan_requested_jump(self, context, state, st: LegworkState, t: float) -> bool:
        """A jump for the striker's request (apex time, valid), once per apex; True when a
        requested jump is active. A request that changes or ends before the crouch starts drops
        the jump planned for it. The striker has planned its swing for the risen body, so the
        crossing it is handed is not moved."""
        req = self._jump_request.Eval(context)
        if (st.on_request and st.plan is not None and t < st.plan.events["t_start_s"]
                and (req[1] <= 0.5 or abs(req[0] - st.plan.events["t_apex_s"]) > 1e-3)):
            # The striker replanned before the crouch: drop this jump (and plan the new one).
            dropped = last_dropped(st.history)
            st = LegworkState(None, (0.0, 0.0, 0.0), st.t_cross_s, dropped)
            state.get_mutable_abstract_state(self._state_index).set_value(st)
        if not self._enable[1] or req[1] <= 0.5 or st.plan is not None:
            return st.plan is not None and st.on_request
        t_apex = float(req[0])
        if jump_decided(st.history, t_apex):
            return False
        plant, h, ctx = self._plant, self._handles, self._scratch
        plant.SetPositionsAndVelocities(ctx, h.model_instance, self._robot_state.Eval(context))
        plan, refused = self._guard.jump(ctx, full_rise_crossing_m(self._jp), t_apex, self._jp, t)
        if refused is not None:  # recorded: the apex is decided, this tick's planning is done
            state.get_mutable_abstract_state(self._state_index).set_value(
                dataclasses.replace(st, history=st.history + (refused,)))
            return True
        if plan is None:
            return False  # no time left for the crouch
        state.get_mutable_abstract_state(self._state_index).set_value(LegworkState(
            plan, (0.0, 0.0, 0.0), t_apex, st.history + (plan.summary((0.0, 0.0, 0.0)),),
            True))
        return True

    # ---- outputs -----------------------------------------------------------------------
    def _calc_crossing(self, context, output) -> None:
        c = np.array(self._crossing.Eval(context), float)
        st = self.state(context)
        if st.plan is not None and abs(c[0] - st.t_cross_s) < _SAME_SERVE_S:
            c[1:4] -= np.asarray(st.shift_W)
        if self._guard.hides(st.plan, c[0]):
            c[4] = 0.0  # the feet are moving when this shuttle arrives: no swing at it
        output.SetFromVector(c)

    def _command(self, context, discrete_state) -> None:
        st = self.state(context)
        t = context.get_time() + 0.5 * self._period_s
        offset = np.zeros(2 * NUM_JOINTS)
        support = np.array([-1.0, -1.0])
        com = np.zeros(10)
        phase, pitch = PHASE_NONE, 0.0
        plan = st.plan
        if plan is not None and plan.t_s[0] <= t <= plan.end_s:
            i = plan.index(t)
            offset[:12] = plan.q_legs[i] - self._q_home_legs
            offset[NUM_JOINTS:NUM_JOINTS + 12] = plan.v_legs[i]
            support = plan.support[i]
            com = plan.com_reference(t)
            pitch = plan.pelvis_pitch(t)
            if plan.kind == "jump":
                phase = self._jump_phase(context, plan, t)
                if (phase == PHASE_FLIGHT and self._jp.land_reactive
                        and t >= plan.events["t_takeoff_s"] + self._jp.retract_s):
                    offset[:12] = self._landing_legs(context, plan, plan.q_legs[i])
                    offset[:12] -= self._q_home_legs
                    offset[NUM_JOINTS:NUM_JOINTS + 12] = 0.0
                if phase == PHASE_LAND:  # the standing CoM at rest, whenever touch-down came
                    com = np.concatenate([plan.com_p_W[-1], np.zeros(7)])
        discrete_state.get_mutable_vector(self._offset_index).SetFromVector(offset)
        discrete_state.get_mutable_vector(self._support_index).SetFromVector(support)
        discrete_state.get_mutable_vector(self._com_index).SetFromVector(com)
        discrete_state.get_mutable_vector(self._phase_index).SetFromVector([phase])
        discrete_state.get_mutable_vector(self._pitch_index).SetFromVector([pitch])

    def _return_plan(self, context, st: LegworkState, t: float, t_hit_s: float):
        """``StanceGuard.stance_return`` from the measured robot (None when it is off)."""
        if not self._guard.return_on:
            return None
        plant, h, ctx = self._plant, self._handles, self._scratch
        plant.SetPositionsAndVelocities(ctx, h.model_instance, self._robot_state.Eval(context))
        return self._guard.stance_return(ctx, t, t_hit_s, st.t_cross_s)

    def _wants_jump(self, z_cross_m: float) -> bool:
        # Only where the striker swings from the risen body (its hit_height_range_m): a hop
        # under a ball it will not play only moves the feet.
        return wants_jump(z_cross_m, self._jp, self._z_swing_max_m)

    def _calc_gains(self, context, output) -> None:
        phase = float(context.get_discrete_state(self._phase_index).get_value()[0])
        output.SetFromVector(self._phase_gains.get(phase, self._no_gains))

    def _landing_legs(self, context, plan: LegPlan, q_seed_legs) -> np.ndarray:
        """Leg joints (12,) that put the feet where the flying body should land, on the measured
        pelvis pose (:func:`hb_drake.control.jump_landing.landing_leg_joints`)."""
        plant, h, ctx = self._plant, self._handles, self._scratch
        plant.SetPositionsAndVelocities(ctx, h.model_instance, self._robot_state.Eval(context))
        return landing_leg_joints(plant, ctx, h, self._model, plan, self._jp, q_seed_legs)

    def _jump_phase(self, context, plan: LegPlan, t: float) -> float:
        """The jump's phase at ``t`` from the last one: the push until the planned take-off,
        the flight until a foot is on the floor (after ``unplant_s``), then the landing."""
        prev = float(context.get_discrete_state(self._phase_index).get_value()[0])
        if t < plan.events["t_takeoff_s"]:
            return PHASE_PUSH
        if prev == PHASE_LAND:
            return PHASE_LAND
        if t < plan.events["t_takeoff_s"] + self._jp.unplant_s:
            return PHASE_FLIGHT
        self._plant.SetPositionsAndVelocities(self._feet_ctx, self._handles.model_instance,
                                              self._robot_state.Eval(context))  # fmt: skip
        return PHASE_LAND if any(self._model.planted(self._feet_ctx)) else PHASE_FLIGHT
