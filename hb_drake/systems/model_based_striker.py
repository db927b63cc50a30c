"""ModelBasedStriker: the no-checkpoint default player as a Drake LeafSystem.

The decisions live in ``hb_drake.control.striker_controller.StrikerController`` (plain arrays in
and out, also driven by the MuJoCo side); this system declares the ports, keeps the controller's
state in the Context and calls it on two periodic events:

  - a periodic unrestricted update at ``striker.planning_rate_hz`` (50 Hz): the plan (abstract
    state, an immutable ``StrikePlan``) from the predicted crossing, the robot state and the
    shuttle estimate. IK runs only when the plan changes (a new serve, or the predicted crossing
    moved by more than ``replan_position_m`` / ``replan_time_s``; none in the last
    ``commit_before_hit_s`` before the hit); each re-plan starts from the command at that
    instant, so the targets stay C1 across re-plans.
  - a periodic discrete update at ``striker.command_rate_hz`` (200 Hz): the ankle balance loop
    (discrete state: the ankle pitch offset) and the held command (discrete state), sampled from
    the plan at the mean start time of the plant steps it is held for. Why not the trajectory
    evaluated at every 1 kHz plant step: that is a Python call per step (~100 us with a cold
    cache inside the simulation, measured by ``benchmarks.rally_rtf``), the largest single cost
    of the rally diagram; held at 200 Hz it is a copy in C++.

Balance: the legs hold a stiff stance (``hb_drake.control.stance_gains.apply_stance_gains``,
called by the diagram builder before ``plant.Finalize()``) at the home leg posture; the IK never
moves the legs, waist roll/pitch or the left arm.

Ports:
  inputs  "predicted_crossing" (5: t_s [absolute sim time, s], p_C_m (3), valid (>0.5)),
          "robot_state" (plant.get_state_output_port(model_instance): q, v of the instance),
          "shuttle_estimate" (7: p_C_m (3), v_C_mps (3), valid) — optional, may stay unconnected,
          "return_target" (3: x_m, y_m on the floor in C, valid) — optional; unconnected or
          invalid: the config's target (``striker.return_target_mode``),
          "estimator_status" (``MocapEstimator``'s, 7) — optional: its fitted drag k plans the
          flights (unconnected or no fit yet: the nominal k),
          "legs_free_s" (1: the time s from which the legs can start a jump's crouch;
          Legwork's) — optional: unconnected, any time.
  outputs "desired_state" (58: q_d (29, JOINT_NAMES order) rad, v_d (29) rad/s)
          -> plant.get_desired_state_input_port(model_instance);
          "feedforward_torque" (29, N·m, held with the command; zeros unless
          ``striker.feedforward``) -> plant.get_actuation_input_port(model_instance), which
          Drake adds to the PD actuators' output before clipping at the effort limits;
          "arm_plan" (87: q (29) rad, v (29) rad/s, vdot (29) rad/s^2 of the plan at the
          context's time; the legs' entries are the stance) for a whole-body controller;
          "jump_request" (2: the apex time s of the jump the current swing is planned for,
          valid (>0.5); with ``legwork.jump_enabled`` a high ball hit from the air) ->
          Legwork's input of the same name;
          "decisions" (abstract tuple of read-only mappings, one per serve planned for: the
          chosen hit point and time, the return target, the face, the planned racket speed).
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from hb_drake.control.strike_plan import StrikePlan
from hb_drake.control.striker_controller import (CROSSING_SIZE, SHUTTLE_ESTIMATE_SIZE,
                                                 StrikerController)  # fmt: skip
from hb_drake.models.drake_plant import G1PlantHandles
from hb_drake.models.robot_table import NUM_JOINTS
from hb_drake.models.string_bed import StringBedParams
from hb_drake.systems.mocap_estimator import EstimatorStatusView

ESTIMATOR_STATUS_SIZE = len(EstimatorStatusView.get_fields())


def _no_aim() -> np.ndarray:
    """The in-flight aim's state with none made: [hit time NaN, offsets 0 (29)]."""
    return np.concatenate([[np.nan], np.zeros(NUM_JOINTS)])


class ModelBasedStriker(LeafSystem):
    """Model-based badminton striker for the G1 (see the module docstring)."""

    def __init__(self, plant: MultibodyPlant, handles: G1PlantHandles, config,
                 string_bed_params: StringBedParams | None = None,
                 reach_indicator=None):  # fmt: skip
        """
        Args:
            plant: the finalized plant holding the robot (kinematics on scratch contexts; the
                striker never touches the simulation's plant context).
            handles: from ``add_g1_racket``.
            config: ``HbConfig`` (sections ``striker``, ``court``, ``shuttle`` are read).
            string_bed_params: impact model parameters (default: from ``config``).
            reach_indicator: the standing reachable set for ``striker.hit_search_s``
                (``hb_drake.control.hit_point``).
        """
        super().__init__()
        self.controller = ctl = StrikerController(plant, handles, config, string_bed_params,
                                                  reach_indicator)  # fmt: skip
        self._crossing = self.DeclareVectorInputPort("predicted_crossing", CROSSING_SIZE)
        self._robot_state = self.DeclareVectorInputPort("robot_state", ctl.state_size)
        self._shuttle_estimate = self.DeclareVectorInputPort("shuttle_estimate",
                                                             SHUTTLE_ESTIMATE_SIZE)  # fmt: skip
        self._target = self.DeclareVectorInputPort("return_target", 3)
        self._status = self.DeclareVectorInputPort("estimator_status", ESTIMATOR_STATUS_SIZE)
        self._legs_free = self.DeclareVectorInputPort("legs_free_s", 1)
        self._plan_index = self.DeclareAbstractState(AbstractValue.Make(ctl.initial_plan(0.0)))
        self._decisions_index = self.DeclareAbstractState(AbstractValue.Make(DecisionLog()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(ctl.planning_period_s, 0.0,
                                                    self._update_plan)  # fmt: skip
        self._ankle_index = self.DeclareDiscreteState(1)
        self._command_index = self.DeclareDiscreteState(ctl.initial_command())
        self.DeclarePeriodicDiscreteUpdateEvent(ctl.command_period_s, 0.0, self._update_command)
        self.DeclareStateOutputPort("desired_state", self._command_index)
        self._tau_index = self.DeclareDiscreteState(NUM_JOINTS)
        # A jump return's in-flight aim, the last one made: [shuttle hit time s (NaN: none),
        # swing-joint offsets (29) rad] (hb_drake.control.aerial_aim).
        self._aim_index = self.DeclareDiscreteState(_no_aim())
        self.DeclareStateOutputPort("feedforward_torque", self._tau_index)
        self.DeclareVectorOutputPort("arm_plan", 3 * NUM_JOINTS, self._calc_arm_plan,
                                     prerequisites_of_calc={self.abstract_state_ticket(
                                         self._plan_index), self.time_ticket()})  # fmt: skip
        self.DeclareVectorOutputPort("jump_request", 2, self._calc_jump_request,
                                     prerequisites_of_calc={self.abstract_state_ticket(
                                         self._plan_index)})  # fmt: skip
        self.DeclareAbstractOutputPort(
            "decisions", lambda: AbstractValue.Make(DecisionLog()), self._calc_decisions,
            prerequisites_of_calc={self.abstract_state_ticket(self._decisions_index)})

    @property
    def string_bed_params(self) -> StringBedParams:
        return self.controller.params

    def restart(self, context) -> None:
        """Reset the striker's state in ``context`` as at start-up, from the context's time:
        no plan, balance offset 0, the home -> ready move (for benches that stand a fallen
        robot up again between serves)."""
        t = context.get_time()
        plan = self.controller.initial_plan(t)
        context.SetAbstractState(self._plan_index, plan)
        context.get_mutable_discrete_state(self._ankle_index).SetFromVector([0.0])
        context.get_mutable_discrete_state(self._tau_index).SetFromVector(np.zeros(NUM_JOINTS))
        context.get_mutable_discrete_state(self._aim_index).SetFromVector(_no_aim())
        context.get_mutable_discrete_state(self._command_index).SetFromVector(
            self.controller.command_at(plan, t, 0.0))

    def plan(self, context) -> StrikePlan:
        """The current plan in ``context`` (for tests and logging)."""
        return context.get_abstract_state(self._plan_index).get_value()

    def ankle_offset_rad(self, context) -> float:
        return float(context.get_discrete_state(self._ankle_index)[0])

    def command_at(self, context, t_s: float, ankle_offset_rad: float | None = None) -> np.ndarray:
        """The command [q_d (29), v_d (29)] of the plan in ``context`` at ``t_s`` (the
        context's ankle offset when None)."""
        if ankle_offset_rad is None:
            ankle_offset_rad = self.ankle_offset_rad(context)
        return self.controller.command_at(self.plan(context), t_s, ankle_offset_rad)

    def decisions(self, context) -> tuple:
        """One read-only mapping per serve planned for (see :class:`DecisionLog`)."""
        return context.get_abstract_state(self._decisions_index).get_value().rows

    def _calc_decisions(self, context, output) -> None:
        output.set_value(context.get_abstract_state(self._decisions_index).get_value())

    def _calc_jump_request(self, context, output) -> None:
        plan = self.plan(context)
        want = plan.jump_return
        output.SetFromVector([plan.jump_apex_s if want else 0.0, 1.0 if want else 0.0])

    def _calc_arm_plan(self, context, output) -> None:
        q, v, vdot = self.controller.reference_at(self.plan(context), context.get_time())
        output.SetFromVector(np.concatenate([q, v, vdot]))

    def _update_command(self, context, discrete_state) -> None:
        ctl = self.controller
        plan, t, x = self.plan(context), context.get_time(), self._robot_state.Eval(context)
        aim = np.array(context.get_discrete_state(self._aim_index).get_value())
        delta, command = ctl.command_tick(plan, t, self.ankle_offset_rad(context), x,
                                          self._shuttle_now(context, plan), aim)  # fmt: skip
        discrete_state.get_mutable_vector(self._aim_index).SetFromVector(aim)
        discrete_state.get_mutable_vector(self._ankle_index).SetAtIndex(0, delta)
        discrete_state.get_mutable_vector(self._command_index).SetFromVector(command)
        if ctl.feedforward is not None:
            discrete_state.get_mutable_vector(self._tau_index).SetFromVector(
                ctl.feedforward_torque(plan, t, command, x))

    def _shuttle_now(self, context, plan: StrikePlan):
        """(shuttle estimate (7,), fitted drag k or None) for a jump return's in-flight aim from
        the estimate; None on the other ticks (the ports are read only then)."""
        if not (self.controller.aims_from_estimate(plan, context.get_time())
                and self._shuttle_estimate.HasValue(context)):
            return None
        return self._shuttle_estimate.Eval(context), self._fitted_k(context)

    def _fitted_k(self, context) -> float | None:
        """The estimator's fitted drag k (1/m), None before its fit has two samples or without
        the status input."""
        if not self._status.HasValue(context):
            return None
        status = EstimatorStatusView(self._status.Eval(context))
        return float(status.k_per_m) if status.segment_samples >= 2 else None

    def _update_plan(self, context, state) -> None:
        plan = self.plan(context)
        crossing = self._crossing.Eval(context)
        if crossing[4] <= 0.5:
            return  # nothing predicted: skip reading the other inputs
        est = (self._shuttle_estimate.Eval(context) if self._shuttle_estimate.HasValue(context)
               else None)  # fmt: skip
        target = None
        if self._target.HasValue(context):
            tgt = self._target.Eval(context)
            target = tgt[:2].copy() if tgt[2] > 0.5 else None
        legs_free = (float(self._legs_free.Eval(context)[0])
                     if self._legs_free.HasValue(context) else -np.inf)  # fmt: skip
        new = self.controller.update_plan(plan, context.get_time(), crossing,
                                          self._robot_state.Eval(context), est, target,
                                          self._fitted_k(context), legs_free)  # fmt: skip
        if new is not plan:
            state.get_mutable_abstract_state(self._plan_index).set_value(new)
            log = context.get_abstract_state(self._decisions_index).get_value()
            state.get_mutable_abstract_state(self._decisions_index).set_value(log.with_plan(new))


def _same_value(a, b) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    return np.array_equal(np.asarray(a, float), np.asarray(b, float), equal_nan=True)


class DecisionLog:
    """The striker's per-serve decisions, read-only: ``rows`` is a tuple with one mapping per
    serve planned for (the latest plan of that serve): serve_number, t_planned_s, t_cross_s,
    p_cross_C_m, t_hit_s, p_hit_C_m, p_target_C_m, swing, face, planned_speed_mps,
    no_swing_reason ("reach", "face_normal", "prep_speed", "balance"; "" for a swing),
    predicted_landing_xy_m (the string-bed model's landing of the planned stroke; NaN
    without a swing), predicted_net_margin_m (that stroke's predicted height over the net
    tape, m; NaN without a swing), swing_zmp_out_m / swing_yaw_moment_Nm (the swing's support check,
    ``hb_drake.control.swing_balance``; NaN where none was made)."""

    __slots__ = ("rows",)

    def __init__(self, rows: tuple = ()):
        self.rows = tuple(rows)

    def __deepcopy__(self, memo):
        return self

    def __eq__(self, other) -> bool:
        """The same rows (NaN equal to NaN)."""
        if not isinstance(other, DecisionLog):
            return NotImplemented
        return len(self.rows) == len(other.rows) and all(
            a.keys() == b.keys() and all(_same_value(a[k], b[k]) for k in a)
            for a, b in zip(self.rows, other.rows))

    __hash__ = None

    def with_plan(self, plan: StrikePlan) -> DecisionLog:
        row = MappingProxyType(dict(
            serve_number=int(plan.serve_number), t_planned_s=float(plan.t_planned_s),
            t_cross_s=float(plan.t_cross_s), p_cross_C_m=tuple(map(float, plan.p_cross_C_m)),
            t_hit_s=float(plan.t_hit_s), p_hit_C_m=tuple(map(float, plan.p_hit_C_m)),
            p_target_C_m=tuple(map(float, plan.p_target_C_m)), swing=bool(plan.swing),
            face=plan.face, planned_speed_mps=float(np.linalg.norm(plan.v_racket_W_mps))
            if plan.swing else float("nan"),
            no_swing_reason="" if plan.swing else plan.ik_info.get("no_swing_reason", ""),
            predicted_landing_xy_m=tuple(map(float, plan.ik_info.get(
                "predicted_landing_xy_m", (np.nan, np.nan)))),
            predicted_net_margin_m=float(plan.ik_info.get("predicted_net_margin_m", np.nan)),
            swing_zmp_out_m=float(plan.ik_info.get("swing_zmp_out_m", np.nan)),
            swing_yaw_moment_Nm=float(plan.ik_info.get("swing_yaw_moment_Nm", np.nan))))
        rows = self.rows
        if rows and rows[-1]["serve_number"] == row["serve_number"]:
            rows = rows[:-1]
        return DecisionLog(rows + (row,))


__all__ = ["CROSSING_SIZE", "SHUTTLE_ESTIMATE_SIZE", "DecisionLog", "ModelBasedStriker",
           "StrikePlan"]
