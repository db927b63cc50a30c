"""Legwork: the model-based player's legs — side steps (hb_drake.control.footwork), leans
(hb_drake.control.lean) and jumps (hb_drake.control.jump) — as a LeafSystem between the
estimator, the striker and the balance controller.

Planning (``planning_rate_hz``, an unrestricted update), once per serve on a valid crossing: in
the jump band a jump with its apex at the crossing time; else, out of the standing reach or in
front of the body centre, a side step (when there is time); else, near the centre line, a lean
(the body over one foot, both feet planted; planned again while it has not begun if the estimate
moves its offset). The crossing and the shuttle estimate handed to the striker are the predicted
ones less the body's planned move at the hit (a jump's rise, a step's lateral move, a lean's
move still to come: the striker's arm IK, on the measured body, then meets the shuttle from
the moved body). Plans stay in the abstract state until they end; every plan made is summarized
in the context's history (:meth:`history`) for the log.

With the jump gate (``enable_jump_gate``) a jump is refused, and logged, when a foot stands off
its home pose by more than the jump tolerances or the jump's leg IK misses; with the stance
return (``enable_stance_return``) feet off home are stepped back when no shuttle is on its way or
the return ends before the next hit, and a shuttle due while they move is handed on invalid
(hb_drake.control.stance_return).

Commands (``command_rate_hz``, a discrete update): the plan sampled at t + half a command
period: leg joint targets as an offset (58: q (29), v (29); zero outside the legs) that a C++
Adder adds to the striker's desired state (whose legs hold the home posture), the support
weights and the CoM reference for the BalanceController. Without a plan: zero offset, support
(-1, -1) (planted when on the floor) and an inactive CoM reference.

Ports:
  inputs  "predicted_crossing" (5), "robot_state" (the instance's q, v), "jump_request" (2:
          the striker's apex time s and valid; optional — connected, jumps come only from it,
          each planned once with its apex at that time, the crossing handed on unchanged),
          "shuttle_estimate" (7: p_C (3), v_C (3), valid; optional)
  outputs "crossing_for_striker" (5), "estimate_for_striker" (7; NaN with the input
          unconnected), "leg_offset" (58), "support" (2), "com_reference" (10),
          "jump_phase" (1: hb_drake.systems.stance_drive PHASE_*: the crouch and push until the
          planned take-off, then flight until a foot is on the floor again, then the landing
          until the plan ends; in the landing the CoM reference is the standing CoM at rest),
          "pelvis_pitch" (1: the plan's pelvis pitch, rad, + leaning forward),
          "legs_free_s" (1: when a jump's crouch may start: the end s of the active step or
          return, a lean's end plus its ``jump_after_s``; -inf: none),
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
from hb_drake.control.footwork import FootworkParams
from hb_drake.control.jump import JumpParams, full_rise_crossing_m, striker_shift_m, wants_jump
from hb_drake.control.lean import LeanParams, lean_moved, lean_offset, step_or_lean
from hb_drake.control.leg_plan import LegPlan, lateral_offset
from hb_drake.control.stance_return import StanceGuard
from hb_drake.models.robot_table import NUM_JOINTS, robot_table
from hb_drake.systems.balance_controller import MOMENTUM_GAIN_NAMES
from hb_drake.systems.legwork_state import (SAME_SERVE_S as _SAME_SERVE_S, LegworkState,
                                            jump_decided, last_dropped,
                                            shift_to_come_W)  # fmt: skip
from hb_drake.systems.legwork_jump import JumpCommands
from hb_drake.systems.stance_drive import PHASE_NONE


class Legwork(LeafSystem):
    """Footwork and jumps for the model-based player (see the module docstring)."""

    def __init__(self, plant, handles, config, footwork: FootworkParams | None = None,
                 jump: JumpParams | None = None, enable_footwork: bool = True,
                 enable_jump: bool = True, planted_height_m: float = 0.025,
                 enable_stance_return: bool = False, enable_jump_gate: bool = False,
                 lean: LeanParams | None = None, enable_lean: bool = False):  # fmt: skip
        super().__init__()
        self._plant, self._handles = plant, handles
        # Unset: the config's legwork.footwork / legwork.jump.
        self._fw = footwork or FootworkParams(**dataclasses.asdict(config.legwork.footwork))
        self._jp = jump or JumpParams(**dataclasses.asdict(config.legwork.jump))
        self._enable = (enable_footwork, enable_jump)
        self._lean = None  # LeanParams when leans are on (unset: the config's legwork.lean)
        if enable_lean:
            self._lean = lean or LeanParams(**dataclasses.asdict(config.legwork.lean))
            self._lean.validate()
        self._guard = StanceGuard(plant, handles, config, self._fw, enable_jump_gate,
                                  enable_stance_return)  # fmt: skip
        self._scratch = plant.CreateDefaultContext()  # overwritten on every plan
        self._model = DrakeBalanceModel(plant, handles, planted_height_m=planted_height_m)
        self._jumps = JumpCommands(plant, handles, self._model, self._jp, self._scratch,
                                   plant.CreateDefaultContext())  # fmt: skip
        self._q_home_legs = robot_table().home_q_rad()[:12].astype(float)
        c = config.striker
        self._z_swing_max_m = float(c.hit_height_range_m[1])
        self._crossing = self.DeclareVectorInputPort("predicted_crossing", 5)
        self._jump_request = self.DeclareVectorInputPort("jump_request", 2)
        self._estimate = self.DeclareVectorInputPort("shuttle_estimate", 7)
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
        moved_by = {self.input_port_ticket(self._crossing.get_index()), self.time_ticket(),
                    self.abstract_state_ticket(self._state_index)}  # fmt: skip
        self.DeclareVectorOutputPort("crossing_for_striker", 5, self._calc_crossing, moved_by)
        estimate_in = self.input_port_ticket(self._estimate.get_index())
        self.DeclareVectorOutputPort("estimate_for_striker", 7, self._calc_estimate,
                                     moved_by | {estimate_in})
        self.DeclareVectorOutputPort("legs_free_s", 1, self._calc_legs_free,
                                     {self.abstract_state_ticket(self._state_index)})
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
        if (st.plan is not None and st.plan.kind == "lean" and valid and t < st.plan.t_s[0]
                and abs(crossing[0] - st.t_cross_s) < _SAME_SERVE_S
                and self._lean_moved(context, st.plan, crossing[1:4])):
            # The estimate moved before the lean began: drop it and decide this serve again.
            st = LegworkState(None, (0.0, 0.0, 0.0), float("nan"), last_dropped(st.history))
            state.get_mutable_abstract_state(self._state_index).set_value(st)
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
        elif (self._enable[0] or self._lean is not None) and p_C[2] <= self._z_swing_max_m:
            plan, shift = step_or_lean(plant, ctx, h, t, t_c, p_C,
                                       self._fw if self._enable[0] else None, self._lean,
                                       self._fw)  # fmt: skip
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

    def _lean_moved(self, context, plan: LegPlan, p_C) -> bool:
        """Whether the crossing ``p_C`` now wants another lean than ``plan``'s."""
        ctx = self._scratch
        self._plant.SetPositionsAndVelocities(ctx, self._handles.model_instance,
                                              self._robot_state.Eval(context))  # fmt: skip
        y_B = lateral_offset(self._plant, ctx, self._handles, p_C)[0]
        return lean_moved(plan, lean_offset(y_B, self._lean))

    # ---- outputs -----------------------------------------------------------------------
    def _calc_crossing(self, context, output) -> None:
        c = np.array(self._crossing.Eval(context), float)
        st = self.state(context)
        if np.isfinite(c[0]):
            c[1:4] -= shift_to_come_W(st, context.get_time(), c[0])
        if self._guard.hides(st.plan, c[0]):
            c[4] = 0.0  # the feet are moving when this shuttle arrives: no swing at it
        output.SetFromVector(c)

    def _calc_estimate(self, context, output) -> None:
        if not self._estimate.HasValue(context):
            output.SetFromVector(np.full(7, np.nan))
            return
        e = np.array(self._estimate.Eval(context), float)
        st = self.state(context)
        t_cross = self._crossing.Eval(context)[0]
        if np.isfinite(t_cross):
            e[:3] -= shift_to_come_W(st, context.get_time(), t_cross)
        output.SetFromVector(e)

    def _calc_legs_free(self, context, output) -> None:
        plan = self.state(context).plan
        if plan is None or plan.kind == "jump":
            output.SetAtIndex(0, -np.inf)
            return
        after = self._lean.jump_after_s if plan.kind == "lean" else 0.0
        output.SetAtIndex(0, plan.end_s + after)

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
                x = self._robot_state.Eval(context)
                prev = float(context.get_discrete_state(self._phase_index).get_value()[0])
                phase = self._jumps.phase(prev, plan, t, x)
                com = self._jumps.command(phase, plan, t, i, x, offset, com, self._q_home_legs)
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
        output.SetFromVector(self._jumps.gains(phase))
