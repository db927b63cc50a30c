"""ModelBasedStriker: the no-checkpoint default player (issue 4.3, INTERFACES contract 6).

From the estimator's predicted crossing it plans a stroke and streams PD joint targets:

  1. hit point = the predicted crossing point; incoming shuttle velocity there = the shuttle
     estimate flown to the crossing time with the nominal drag (``hb_drake.physics.drag``), or a
     configured nominal velocity when no estimate is wired;
  2. exit velocity landing at the configured return target over the net
     (:func:`hb_drake.control.strike_planning.return_velocity`), inverted through the string-bed
     model (``hb_drake.physics.impact``) into a face normal and a racket speed along it;
  3. hit posture by Drake ``InverseKinematics`` over the waist yaw and the right arm, the stance
     held (``hb_drake.control.arm_ik``: joint limits, feet planted exactly, posture cost toward
     the ready posture with the waist 20x stiffer); forehand for crossings right of
     ``backhand_y_offset_m``, backhand left of it; fallbacks: the other face, a looser position
     (4 cm), then a looser normal; no swing when the best posture misses the point by more than
     ``max_ik_error_m`` or the wanted normal by more than ``max_normal_error_deg``, or when the
     crossing is outside ``hit_height_range_m`` (the jump branch's 2.0-2.3 m balls);
  4. hit joint velocity q̇_h = weighted pseudo-inverse of the racket-centre Jacobian (waist and
     right arm) times the racket velocity; the swing is one C1 cubic Hermite segment from rest
     at the ready posture to (q_h, q̇_h) at the hit time over ``swing_duration_s`` (it winds up
     by itself), then a follow-through to rest (``follow_through_s``) and back to the ready
     posture (``recover_s``); no swing if the approach needs joint speeds above
     ``max_prep_speed_radps``.

Timing: the plan (abstract state) is updated by a periodic unrestricted update at
``striker.planning_rate_hz`` (50 Hz); IK runs only when the plan changes (a new serve, or the
predicted crossing moved by more than ``replan_position_m`` / ``replan_time_s``; none in the last
``commit_before_hit_s`` before the hit). Each re-plan starts from the commanded state at that
instant, so the targets stay C1 across re-plans. The output ``desired_state`` is a state output
port: a periodic discrete update at ``striker.command_rate_hz`` (200 Hz) samples the plan's
trajectory and holds it. Why not the trajectory evaluated at every 1 kHz plant step: that is a
Python call per step (~100 us with a cold cache inside the simulation, measured by
``benchmarks.rally_rtf``), the largest single cost of the rally diagram; held at 200 Hz it is a
copy in C++. The sample is taken at the mean start time of the plant steps it is held for, so
the held target neither leads nor lags the trajectory on average.

Balance: the legs hold a stiff stance (``hb_drake.control.stance_gains.apply_stance_gains``,
called by the diagram builder before ``plant.Finalize()``) at the home leg posture, the IK never
moves the legs, waist roll/pitch or the left arm, and an ankle-strategy loop
(``hb_drake.control.balance``, ``command_rate_hz``, discrete state) leans the body with the
ankle pitch joints to keep the capture point over the feet (in the same update as the command).

Ports:
  inputs  "predicted_crossing" (5: t_s [absolute sim time, s], p_C_m (3), valid (>0.5)),
          "robot_state" (plant.get_state_output_port(model_instance): q, v of the instance),
          "shuttle_estimate" (7: p_C_m (3), v_C_mps (3), valid) — optional, may stay unconnected.
  output  "desired_state" (58: q_d (29, JOINT_NAMES order) rad, v_d (29) rad/s)
          -> plant.get_desired_state_input_port(model_instance).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem
from pydrake.trajectories import PiecewisePolynomial

from hb_drake.control import balance
from hb_drake.control import strike_planning as sp
from hb_drake.control.arm_ik import solve_arm_pose
from hb_drake.models.drake_plant import G1PlantHandles, set_home_state
from hb_drake.models.robot_table import JOINT_NAMES, NUM_JOINTS, robot_table
from hb_drake.models.string_bed import StringBedParams

CROSSING_SIZE = 5  # t_s, p_C (3), valid
SHUTTLE_ESTIMATE_SIZE = 7  # p (3), v (3), valid
_SAME_SERVE_S = 0.3  # crossing-time change below which a prediction is the same serve's
_LIMIT_MARGIN_RAD = 0.02  # keep targets this far inside the joint limits
# Swing joints (JOINT_NAMES positions) and their pseudo-inverse weights (larger = used less):
# waist yaw and the right arm; the wrist pitch/yaw motors have only 5 N·m, so they are used least.
_SWING_JOINTS = {"waist_yaw_joint": 10.0, "right_shoulder_pitch_joint": 1.0,
                 "right_shoulder_roll_joint": 1.0, "right_shoulder_yaw_joint": 1.0,
                 "right_elbow_joint": 1.0, "right_wrist_roll_joint": 2.0,
                 "right_wrist_pitch_joint": 8.0, "right_wrist_yaw_joint": 8.0}  # fmt: skip


@dataclass(frozen=True)
class _CommandTable:
    """A plan's command sampled at t0_s + k period_s (k = 0 .. N-1): q (N, 29), v (N, 29)."""

    t0_s: float = 0.0
    period_s: float = 1.0
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, NUM_JOINTS)))
    v: np.ndarray = field(default_factory=lambda: np.zeros((0, NUM_JOINTS)))

    def lookup(self, t_s: float):
        """(q, v) at a tick time ``t_s`` (within 1 ns), else (None, None)."""
        k = (t_s - self.t0_s) / self.period_s
        i = int(round(k))
        if 0 <= i < len(self.q) and abs(k - i) * self.period_s < 1e-9:
            return self.q[i], self.v[i]
        return None, None


def default_string_bed_params() -> StringBedParams:
    """The string-bed parameters: helper B's ``default_string_bed_params`` when it exists, else
    the interim values of INTERFACES contract 2 with the racket geometry from the robot table."""
    from hb_drake.models import string_bed

    if hasattr(string_bed, "default_string_bed_params"):
        return string_bed.default_string_bed_params()
    from hb_drake.config import load_config

    r = robot_table().racket
    return StringBedParams(restitution=0.5, friction=0.3, net_radius_m=r.net.radius_m,
                           net_half_thickness_m=r.net.half_thickness_m,
                           shuttle_radius_m=load_config().shuttle.contact_radius_m)  # fmt: skip


@dataclass(frozen=True)
class StrikePlan:
    """The striker's plan (the abstract state). Times are absolute sim times (s).

    Attributes:
        traj: q_d(t) of the 29 joints (JOINT_NAMES order), C1 cubic Hermite.
        dtraj: its time derivative.
        t_hit_s: planned hit time (nan when resting).
        p_cross_C_m: the predicted crossing the plan was made for (3,).
        t_cross_s: the predicted crossing time the plan was made for.
        face: "forehand" | "backhand" | "" (resting).
        n_hit_W: planned face normal (3,) at the hit.
        v_racket_W_mps: planned racket-centre velocity (3,) at the hit.
        ik_success: whether the IK met every constraint.
        n_plans: plans made so far (IK solves, counted for the cost measurement).
        plan_wall_s: total wall time spent planning, s.
    """

    traj: PiecewisePolynomial
    dtraj: PiecewisePolynomial
    t_hit_s: float = float("nan")
    p_cross_C_m: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    t_cross_s: float = float("nan")
    face: str = ""
    n_hit_W: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    v_racket_W_mps: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    ik_success: bool = False
    n_plans: int = 0
    plan_wall_s: float = 0.0
    v_out_C_mps: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    ik_info: dict = field(default_factory=dict)
    t_planned_s: float = float("-inf")
    table: _CommandTable | None = None  # the command ticks (ModelBasedStriker._with_table)

    def __deepcopy__(self, memo):
        # Immutable: Drake clones abstract state at every unrestricted update (50 Hz here);
        # sharing the value is safe and skips copying the trajectories and the table.
        return self
    swing: bool = False


def _move(q0: np.ndarray, q1: np.ndarray, t0_s: float, t1_s: float):
    """(traj, dtraj): rest at q0 at t0 to rest at q1 at t1 (cubic Hermite)."""
    z = np.zeros((len(q0), 2))
    pp = PiecewisePolynomial.CubicHermite([t0_s, t1_s], np.column_stack([q0, q1]), z)
    return pp, pp.MakeDerivative(1)


class ModelBasedStriker(LeafSystem):
    """Model-based badminton striker for the G1 (see the module docstring)."""

    def __init__(self, plant: MultibodyPlant, handles: G1PlantHandles, config,
                 string_bed_params: StringBedParams | None = None):  # fmt: skip
        """
        Args:
            plant: the finalized plant holding the robot (used for IK and Jacobians on scratch
                contexts; the striker never touches the simulation's plant context).
            handles: from ``add_g1_racket``.
            config: ``HbConfig`` (sections ``striker``, ``court``, ``shuttle`` are read).
            string_bed_params: impact model parameters (default :func:`default_string_bed_params`).
        """
        super().__init__()
        if not plant.is_finalized():
            raise ValueError("ModelBasedStriker needs a finalized plant")
        self._plant = plant
        self._handles = handles
        self._cfg = config.striker
        self._net_height_m = config.court.net_height_m
        self._k_nominal = float(np.mean(config.shuttle.drag_k_range_per_m))
        self._params = string_bed_params or default_string_bed_params()
        mi = handles.model_instance
        self._q_idx = handles.joint_position_indices(plant)
        self._v_idx = handles.joint_velocity_indices(plant)
        # q/v indices of this instance's state within the plant's full q/v (for robot_state).
        self._q_home = robot_table().home_q_rad().astype(float)
        lo = plant.GetPositionLowerLimits()[self._q_idx] + _LIMIT_MARGIN_RAD
        hi = plant.GetPositionUpperLimits()[self._q_idx] - _LIMIT_MARGIN_RAD
        self._q_lo, self._q_hi = lo, hi
        self._swing_cols = np.array([JOINT_NAMES.index(n) for n in _SWING_JOINTS])
        self._swing_w = np.array(list(_SWING_JOINTS.values()))
        self._n_state = plant.num_multibody_states(mi)
        self._ankle_pitch_cols = np.array([JOINT_NAMES.index("left_ankle_pitch_joint"),
                                           JOINT_NAMES.index("right_ankle_pitch_joint")])
        # Scratch plant context for the balance loop's forward kinematics (CoM, feet). It holds
        # no state between ticks (fully overwritten from robot_state on every use); kept as a
        # member because creating a plant context per 5 ms tick costs more than the kinematics
        # (the pattern of Drake's own MultibodyPositionToGeometryPose).
        self._scratch = plant.CreateDefaultContext()
        self._plan_scratch = plant.CreateDefaultContext()  # the same, for the planner's IK
        # Per-joint posture weights of the IK (JOINT_NAMES order): the waist is what twists the
        # 20 kg upper body, whose reaction torque tips the stance, so it moves only where the arm
        # cannot reach.
        self._posture_w = np.full(NUM_JOINTS, self._cfg.ik_posture_weight)
        self._posture_w[12:15] *= self._cfg.ik_waist_weight_scale
        self._q_ready = self._solve_ready_posture()

        self._crossing = self.DeclareVectorInputPort("predicted_crossing", CROSSING_SIZE)
        self._robot_state = self.DeclareVectorInputPort("robot_state", self._n_state)
        self._shuttle_estimate = self.DeclareVectorInputPort("shuttle_estimate",
                                                             SHUTTLE_ESTIMATE_SIZE)  # fmt: skip
        period_s = 1.0 / self._cfg.command_rate_hz
        # The plant steps in an unrestricted update, before the command's discrete one at the
        # same time t: the command written at t is read by the steps starting at t + h, ...,
        # t + period; the sample is at the mean of those times, so the held target has no mean
        # lag.
        h = float(plant.time_step()) if plant.time_step() > 0.0 else 0.0
        self._command_lead_s = 0.5 * (period_s + h) if h > 0.0 else 0.5 * period_s
        self._command_period_s = period_s
        traj, dtraj = _move(self._q_home, self._q_ready, 0.0, self._cfg.ready_transition_s)
        self._plan_index = self.DeclareAbstractState(AbstractValue.Make(
            self._with_table(StrikePlan(traj, dtraj))))  # fmt: skip
        self.DeclarePeriodicUnrestrictedUpdateEvent(1.0 / self._cfg.planning_rate_hz, 0.0,
                                                    self._update_plan)  # fmt: skip
        # Balance: the ankle pitch offset (rad) of the ankle strategy (hb_drake.control.balance).
        self._ankle_index = self.DeclareDiscreteState(1)
        # The held command [q_d, v_d], from the home posture at rest.
        self._command_index = self.DeclareDiscreteState(
            np.concatenate([np.clip(self._q_home, self._q_lo, self._q_hi), np.zeros(NUM_JOINTS)]))
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._update_command)
        self._desired = self.DeclareStateOutputPort("desired_state", self._command_index)

    def _solve_ready_posture(self) -> np.ndarray:
        """Ready posture (29,): racket up in front (``ready_racket_offset_m``), forehand face
        toward the net, by the shared IK on the home stance at the origin."""
        plant, h = self._plant, self._handles
        ctx = plant.CreateDefaultContext()
        set_home_state(plant, ctx, h)
        off = np.asarray(self._cfg.ready_racket_offset_m, float)
        p_W = np.array([off[0], off[1], off[2]])
        r = solve_arm_pose(plant, ctx, h, p_W, [1.0, 0.0, 0.0], "forehand", normal_tol_deg=20.0,
                           q_nominal_joints=self._q_home, joint_weights=self._posture_w,
                           position_tol_m=0.02)  # fmt: skip
        if not r.success:
            raise RuntimeError(f"striker: ready posture unreachable ({r.info})")
        return np.clip(r.q[self._q_idx], self._q_lo, self._q_hi)

    def restart(self, context) -> None:
        """Reset the striker's state in ``context`` as at start-up, from the context's time:
        no plan, balance offset 0, the home -> ready move (for benches that stand a fallen
        robot up again between serves; the rally diagram never does)."""
        t = context.get_time()
        traj, dtraj = _move(self._q_home, self._q_ready, t, t + self._cfg.ready_transition_s)
        context.SetAbstractState(self._plan_index, self._with_table(StrikePlan(traj, dtraj)))
        context.get_mutable_discrete_state(self._ankle_index).SetFromVector([0.0])
        context.get_mutable_discrete_state(self._command_index).SetFromVector(
            self.command_at(context, t, 0.0))

    # ---- outputs -------------------------------------------------------------------------
    def plan(self, context) -> StrikePlan:
        """The current plan in ``context`` (for tests and logging)."""
        return context.get_abstract_state(self._plan_index).get_value()

    def _with_table(self, plan: StrikePlan) -> StrikePlan:
        """``plan`` with its trajectory sampled on the command ticks (one C++ call per plan
        instead of two trajectory evaluations per 200 Hz tick): from the plan's start (plans are
        made on planning ticks, which are command ticks) to just past the trajectory's end, each
        at its sampling lead."""
        period = self._command_period_s
        t0 = np.floor(plan.traj.start_time() / period + 1e-9) * period + self._command_lead_s
        n = int(np.ceil((plan.traj.end_time() - t0) / period)) + 2
        ts = t0 + period * np.arange(max(n, 1))
        q, v = self._command_at(plan, ts)
        return dataclasses.replace(plan, table=_CommandTable(t0, period, q, v))

    def _command_at(self, plan: StrikePlan, t):
        """(q (29,), v (29,)) of ``plan`` at time ``t``, or (q (N, 29), v (N, 29)) at times
        ``t`` (N,)."""
        if np.ndim(t) == 1:
            tt = np.clip(t, plan.traj.start_time(), plan.traj.end_time())
            q, v = plan.traj.vector_values(tt).T, plan.dtraj.vector_values(tt).T
            v[np.asarray(t) >= plan.traj.end_time()] = 0.0
            return q, v
        t_end = plan.traj.end_time()
        if t >= t_end:
            return plan.traj.value(t_end)[:, 0], np.zeros(NUM_JOINTS)
        t = max(t, plan.traj.start_time())
        return plan.traj.value(t)[:, 0], plan.dtraj.value(t)[:, 0]

    def command_at(self, context, t_s: float, ankle_offset_rad: float | None = None) -> np.ndarray:
        """The command [q_d (29), v_d (29)] of the plan in ``context`` at time ``t_s``: the
        trajectory, the ankle offset added (the context's when None), clipped to the limits."""
        plan = self.plan(context)
        q, v = plan.table.lookup(t_s) if plan.table is not None else (None, None)
        if q is None:  # off the command ticks (tests, other callers): evaluate the trajectory
            q, v = self._command_at(plan, t_s)
        if self._cfg.balance_gain > 0.0:
            if ankle_offset_rad is None:
                ankle_offset_rad = context.get_discrete_state(self._ankle_index)[0]
            q = q.copy()
            q[self._ankle_pitch_cols] += ankle_offset_rad
        q_c = np.minimum(np.maximum(q, self._q_lo), self._q_hi)
        v = v * (q_c == q)  # a clipped target does not keep moving into the limit
        return np.concatenate([q_c, v])

    # ---- command and balance -------------------------------------------------------------
    def _update_command(self, context, discrete_state) -> None:
        delta = None
        if self._cfg.balance_gain > 0.0:
            c = self._cfg
            self._plant.SetPositionsAndVelocities(self._scratch, self._handles.model_instance,
                                                  self._robot_state.Eval(context))  # fmt: skip
            err, z_c = balance.capture_point_error_W(self._plant, self._scratch, self._handles)
            delta = balance.ankle_pitch_update(context.get_discrete_state(self._ankle_index)[0],
                                               err[0], z_c, c.balance_gain, c.balance_max_rad)
            discrete_state.get_mutable_vector(self._ankle_index).SetAtIndex(0, delta)
        command = self.command_at(context, context.get_time() + self._command_lead_s, delta)
        discrete_state.get_mutable_vector(self._command_index).SetFromVector(command)

    # ---- planning ------------------------------------------------------------------------
    def _update_plan(self, context, state) -> None:
        t = context.get_time()
        plan = self.plan(context)
        crossing = self._crossing.Eval(context)
        if crossing[4] <= 0.5:
            return
        t_s, p_C = float(crossing[0]), np.asarray(crossing[1:4], float)
        if not np.all(np.isfinite(crossing[:4])):
            return
        c = self._cfg
        if not c.hit_height_range_m[0] <= p_C[2] <= c.hit_height_range_m[1]:
            return  # out of the standing reach: do not swing at it
        same_serve = np.isfinite(plan.t_hit_s) and abs(t_s - plan.t_cross_s) < _SAME_SERVE_S
        if same_serve:
            if plan.t_hit_s - t < c.commit_before_hit_s:
                return  # committed: the swing is under way
            if t - plan.t_planned_s < c.replan_min_interval_s - 1e-9:
                return  # bounds the IK solves per serve (the estimate converges meanwhile)
            moved = np.linalg.norm(p_C - plan.p_cross_C_m) > c.replan_position_m
            retimed = abs(t_s - plan.t_cross_s) > c.replan_time_s
            if not (moved or retimed):
                return
        elif np.isfinite(plan.t_hit_s) and t < plan.t_hit_s + c.follow_through_s:
            return  # finish this stroke's swing before planning the next
        if t_s - c.timing_lead_s - t < c.swing_duration_s / 3.0 + 1e-3:
            return  # too late to swing at it
        x = self._robot_state.Eval(context)
        v_in = self._incoming_velocity(context, t, t_s)
        new = self._make_plan(plan, t, t_s, p_C, x, v_in, q_seed_prev=same_serve)
        state.get_mutable_abstract_state(self._plan_index).set_value(self._with_table(new))

    def _incoming_velocity(self, context, t: float, t_s: float) -> np.ndarray:
        if self._shuttle_estimate.HasValue(context):
            est = self._shuttle_estimate.Eval(context)
            if est[6] > 0.5 and np.all(np.isfinite(est[:6])):
                return sp.fly(est[:3], est[3:6], self._k_nominal, max(t_s - t, 0.0), 0.025)[1]
        return np.asarray(self._cfg.nominal_incoming_C_mps, float)

    def _make_plan(self, plan: StrikePlan, t: float, t_s: float, p_C: np.ndarray,
                   x: np.ndarray, v_in: np.ndarray, q_seed_prev: bool) -> StrikePlan:  # fmt: skip
        wall0 = time.perf_counter()
        c = self._cfg
        plant, h = self._plant, self._handles
        ctx = self._plan_scratch  # fully overwritten here; no state carried between plans
        plant.SetPositionsAndVelocities(ctx, h.model_instance, x)
        q_full = plant.GetPositions(ctx)

        if q_seed_prev and np.linalg.norm(p_C - plan.p_cross_C_m) < 0.1:
            v_out = plan.v_out_C_mps  # the return barely changes for a small move: reuse it
        else:
            v_out = sp.return_velocity(p_C, c.return_target_xy_m, c.return_flight_time_s,
                                       self._k_nominal, self._net_height_m,
                                       c.net_clearance_m).v_out_C_mps  # fmt: skip
        strike = sp.racket_for_exit(v_in, v_out, self._params, c.max_racket_speed_mps)

        y_base = plant.EvalBodyPoseInWorld(ctx, h.pelvis).translation()[1]
        first = "backhand" if p_C[1] - y_base > c.backhand_y_offset_m else "forehand"
        seed = None
        if q_seed_prev and plan.ik_success:
            seed = q_full.copy()
            seed[self._q_idx] = plan.traj.value(plan.t_hit_s)[:, 0]
        # Nearest the ready posture: the smallest swing.
        kw = dict(q_seed=seed, joint_weights=self._posture_w, q_nominal_joints=self._q_ready)
        best = None
        # Fallbacks: the other face, then a looser position (the string bed is 0.1 m in
        # radius), then a looser normal (the racket velocity makes up for it, see below).
        loose_m = 4 * c.ik_position_tol_m
        for face, tol_deg, tol_m in ((first, c.ik_normal_tol_deg, c.ik_position_tol_m),
                                     (_other(first), c.ik_normal_tol_deg, c.ik_position_tol_m),
                                     (first, c.ik_normal_tol_deg, loose_m),
                                     (_other(first), c.ik_normal_tol_deg, loose_m),
                                     (first, 3 * c.ik_normal_tol_deg, loose_m),
                                     (first, 60.0, loose_m)):
            r = solve_arm_pose(plant, ctx, h, p_C, strike.n_W, face, normal_tol_deg=tol_deg,
                               position_tol_m=tol_m, max_iterations=c.ik_max_iterations,
                               **kw)  # fmt: skip
            if best is None or r.info["position_error_m"] < best.info["position_error_m"]:
                best = r
            if r.success:
                best = r
                break
        q_now, qd_now = self._command_at(plan, t)
        common = dict(p_cross_C_m=p_C.copy(), t_cross_s=t_s, t_planned_s=t,
                      n_plans=plan.n_plans + 1, v_out_C_mps=np.asarray(v_out, float),
                      plan_wall_s=plan.plan_wall_s)  # fmt: skip
        n_err_deg = np.rad2deg(np.arccos(np.clip(
            _face_normal(plant, ctx, h, best.q, best.info["face"]) @ strike.n_W, -1.0, 1.0)))
        if best.info["position_error_m"] > c.max_ik_error_m or n_err_deg > c.max_normal_error_deg:
            # Unreachable: no swing; go (back) to the ready posture and wait for a better
            # prediction (re-planned after replan_min_interval_s if it moves).
            t_end = t + max(c.recover_s, 1e-2)
            traj = PiecewisePolynomial.CubicHermite(
                [t, t_end], np.column_stack([q_now, self._q_ready]),
                np.column_stack([qd_now, np.zeros(NUM_JOINTS)]))  # fmt: skip
            common["plan_wall_s"] += time.perf_counter() - wall0
            return StrikePlan(traj=traj, dtraj=traj.MakeDerivative(1), t_hit_s=t_s - c.timing_lead_s,
                              ik_info=dict(best.info), swing=False, **common)  # fmt: skip
        face = best.info["face"]
        q_hit_full = best.q
        # Achieved face normal and the racket speed along it for the wanted exit velocity.
        plant.SetPositions(ctx, q_hit_full)
        X_WR = plant.EvalBodyPoseInWorld(ctx, h.racket)
        n_ik = X_WR.rotation().matrix()[:, 2] * (1.0 if face == "forehand" else -1.0)
        # Racket moving along its achieved normal (a swing "through" the face). A velocity with
        # a large tangential part can fit a poor normal's exit better (sticking contact), but on
        # the bench those sideways swings missed more and tipped the stance.
        speed = sp.speed_along(n_ik, v_in, v_out, self._params, c.max_racket_speed_mps)
        v_racket = speed * n_ik
        qd_hit = self._hit_joint_velocity(ctx, v_racket)
        q_hit = q_hit_full[self._q_idx]

        t_hit_cmd = t_s - c.timing_lead_s
        # The swing is one cubic from rest at the ready posture (reached first, if there is
        # time) to the hit state (q_hit, qd_hit) over swing_duration_s: it winds up by itself
        # where the hit velocity needs it (a cubic with end slope v over T backs off by up to
        # ~0.15 v T), with no separate wind-up posture far from ready (those preparation sweeps,
        # tried first, spun the robot on its soles).
        k0, k_h = t, t_hit_cmd
        k_f, k_r = k_h + c.follow_through_s, k_h + c.follow_through_s + c.recover_s
        k_w = k_h - c.swing_duration_s
        q_f = self._clip(q_hit + qd_hit * c.follow_through_s / 2.0)
        Z = np.zeros(NUM_JOINTS)
        if k_w > k0 + c.prepare_min_s:
            breaks = [k0, k_w, k_h, k_f, k_r]
            Q = np.column_stack([q_now, self._q_ready, q_hit, q_f, self._q_ready])
            Qd = np.column_stack([qd_now, Z, qd_hit, Z, Z])
        else:
            breaks = [k0, k_h, k_f, k_r]
            Q = np.column_stack([q_now, q_hit, q_f, self._q_ready])
            Qd = np.column_stack([qd_now, qd_hit, Z, Z])
        traj = PiecewisePolynomial.CubicHermite(breaks, Q, Qd)
        # Gate: the approach (up to 0.1 s before the hit) must stay below max_prep_speed_radps.
        dtraj = traj.MakeDerivative(1)
        ts = np.linspace(k0, max(k0, k_h - 0.1), 16)
        prep_speed = float(max(np.max(np.abs(dtraj.value(tt))) for tt in ts))
        if prep_speed > c.max_prep_speed_radps:
            t_end = t + max(c.recover_s, 1e-2)
            traj = PiecewisePolynomial.CubicHermite(
                [t, t_end], np.column_stack([q_now, self._q_ready]),
                np.column_stack([qd_now, np.zeros(NUM_JOINTS)]))  # fmt: skip
            common["plan_wall_s"] += time.perf_counter() - wall0
            return StrikePlan(traj=traj, dtraj=traj.MakeDerivative(1), t_hit_s=t_hit_cmd,
                              ik_info=dict(best.info, prep_speed_radps=prep_speed), swing=False,
                              **common)  # fmt: skip
        common["plan_wall_s"] += time.perf_counter() - wall0
        return StrikePlan(traj=traj, dtraj=traj.MakeDerivative(1), t_hit_s=t_hit_cmd, face=face,
                          n_hit_W=n_ik, v_racket_W_mps=v_racket, ik_success=bool(best.success),
                          ik_info=dict(best.info, q_plan=q_full, q_hit=q_hit_full), swing=True,
                          **common)  # fmt: skip

    def _hit_joint_velocity(self, ctx, v_racket_W: np.ndarray) -> np.ndarray:
        """Weighted least-norm joint velocities (29,) giving the racket centre ``v_racket_W``."""
        plant = self._plant
        J = plant.CalcJacobianTranslationalVelocity(
            ctx, JacobianWrtVariable.kV, self._handles.racket.body_frame(), np.zeros(3),
            plant.world_frame(), plant.world_frame())  # fmt: skip
        Js = J[:, self._v_idx[self._swing_cols]]
        Winv = np.diag(1.0 / self._swing_w)
        qd_s = Winv @ Js.T @ np.linalg.solve(Js @ Winv @ Js.T + 1e-6 * np.eye(3), v_racket_W)
        qd = np.zeros(NUM_JOINTS)
        qd[self._swing_cols] = qd_s
        return qd

    def _clip(self, q: np.ndarray) -> np.ndarray:
        return np.clip(q, self._q_lo, self._q_hi)


def _face_normal(plant, ctx, handles, q, face: str) -> np.ndarray:
    """The chosen face's unit normal in W at plant q (sets q in ``ctx``)."""
    plant.SetPositions(ctx, q)
    z_R = plant.EvalBodyPoseInWorld(ctx, handles.racket).rotation().matrix()[:, 2]
    return z_R * (1.0 if face == "forehand" else -1.0)


def _other(face: str) -> str:
    return "backhand" if face == "forehand" else "forehand"


__all__ = [
    "CROSSING_SIZE",
    "SHUTTLE_ESTIMATE_SIZE",
    "ModelBasedStriker",
    "StrikePlan",
    "default_string_bed_params",
]  # fmt: skip
