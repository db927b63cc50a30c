"""The model-based striker's decisions as plain functions of arrays, for any simulator.

``StrikerController`` plans a stroke from a predicted crossing, samples the plan into joint
targets at a time, and runs the ankle balance loop. It holds no simulation state: everything
that changes over a run (the plan, the ankle offset, the held command) is passed in and handed
back, so the Drake ``ModelBasedStriker`` LeafSystem keeps it in its Context and a MuJoCo loop
keeps it in its own variables. It uses a finalized Drake ``MultibodyPlant`` of the robot for
kinematics only (IK, Jacobians, centre of mass) on scratch contexts it overwrites on every call.

API (all times absolute simulation time in s; vectors in the court frame C = Drake's W):

  ctl = StrikerController(plant, handles, config)
      ``handles`` from ``add_g1_racket``; ``config`` an ``HbConfig`` (sections striker, court,
      shuttle); the string-bed parameters come from the same config
      (``hb_drake.models.string_bed.default_string_bed_params(config)``); with
      ``striker.hit_search_s`` set, pass ``reach_indicator=`` (p_B (N, 3) -> (N,) in [0, 1],
      the standing reachable set).
  plan = ctl.initial_plan(t_s)              the home -> ready move starting at t_s
  plan = ctl.update_plan(plan, t_s, crossing, x_robot, shuttle_estimate=None)
      call every ``ctl.planning_period_s``; returns ``plan`` itself when nothing changes, else
      a new ``StrikePlan`` (``hb_drake.control.strike_plan``: an immutable value).
      crossing (5,): [t_cross_s, p_C_m (3), valid (>0.5)] — the estimator's predicted crossing.
      x_robot: [q, v] of the robot's model instance in Drake's layout (the instance holds every
        dof of the plant, the shuttle's free body included; MuJoCo's qpos/qvel convert with
        ``hb_drake.models.state_mapping.StateMap``).
      shuttle_estimate (7,) or None: [p_C_m (3), v_C_mps (3), valid]; None -> the configured
        nominal incoming velocity (and no search along the flight).
      return_target_xy_m (2,) or None: where the return should land; None -> the config's
        (``striker.return_target_mode``: fixed ``return_target_xy_m`` or drawn per serve).
      Hit point: the predicted crossing (inside ``hit_height_range_m``), then points along the
      flight inside the standing reachable set (``hb_drake.control.hit_point``); the plan
      records ``p_hit_C_m``, ``t_hit_s``, ``p_target_C_m`` and ``serve_number``. With
      ``legwork.jump_enabled``, a high ball's jump candidates come first; a swing at one is a
      jump return (``plan.jump_apex_s``: the legs are asked to jump with their apex at the
      hit), replanned only until its crouch starts. With ``striker.replan_keeps_swing``, a
      replan of the same serve that finds no swing (a gate refused every candidate) keeps the
      swing under way instead of dropping it, as the answer to the new prediction.
  offset, command = ctl.command_tick(plan, t_s, ankle_offset_rad, x_robot)
      call every ``ctl.command_period_s`` (at multiples of it); ``command`` (58,) =
      [q_d (29, JOINT_NAMES order) rad, v_d (29) rad/s] to hold until the next tick, sampled at
      t_s + ``ctl.command_lead_s`` (the mean time of the physics steps that will read it);
      ``offset`` the new ankle-pitch offset (rad) of the balance loop (start from 0.0).
  tau = ctl.feedforward_torque(plan, t_s, command, x_robot)
      (29,) N·m for the plant's actuation input (zeros unless ``striker.feedforward``): the
      commanded state's inverse dynamics (``hb_drake.control.feedforward``); MuJoCo position
      actuators take it as ``mujoco_ctrl_with_feedforward(q_d, v_d, tau, kp, kd)``.
  ctl.command_at(plan, t_s, ankle_offset_rad)      the command at any time (no balance step)
  ctl.reference_at(plan, t_s) -> (q, v, vdot)      the plan's joint reference (29 each)
  ctl.initial_command()                            the command before the first tick (home)

Diagnostics: ``ctl.profile`` counts the IK plans made by this object and their wall time
(s) — a profiler, outside any simulation state.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from hb_drake.control import balance
from hb_drake.control.aerial_aim import AerialAim, AerialAimParams
from hb_drake.control.feedforward import InverseDynamicsFeedforward
from hb_drake.control.hit_choice import (FeetStance, best_swing, jump_hit_from_config,
                                         near_previous_hit, replan_wanted)  # fmt: skip
from hb_drake.control.hit_point import HitPointSearch, hit_candidates, in_height_range
from hb_drake.control.jump_return_aim import JumpReturnAim
from hb_drake.control.placement import return_target_xy
from hb_drake.control.stance_return import StanceReturnParams
from hb_drake.control.strike_plan import CommandTable, JointTrajectory, StrikePlan, frozen_array
from hb_drake.control.stroke_planner import StrokePlanner
from hb_drake.kinematics.racket_arm_ik import solve_arm_pose
from hb_drake.models.drake_plant import G1PlantHandles, set_home_state
from hb_drake.models.robot_table import JOINT_NAMES, NUM_JOINTS, robot_table
from hb_drake.models.string_bed import StringBedParams, default_string_bed_params

CROSSING_SIZE = 5  # t_s, p_C (3), valid
SHUTTLE_ESTIMATE_SIZE = 7  # p (3), v (3), valid
_SAME_SERVE_S = 0.3  # crossing-time change below which a prediction is the same serve's
_LIMIT_MARGIN_RAD = 0.02  # keep targets this far inside the joint limits


@dataclass
class PlanningProfile:
    """Plans made (IK solves) and the wall time spent making them (s)."""

    plans: int = 0
    wall_s: float = 0.0


class StrikerController:
    """The model-based striker's planning, command sampling and ankle loop (module docstring)."""

    def __init__(self, plant, handles: G1PlantHandles, config,
                 string_bed_params: StringBedParams | None = None,
                 reach_indicator=None):  # fmt: skip
        if not plant.is_finalized():
            raise ValueError("StrikerController needs a finalized plant")
        self._plant = plant
        self._handles = handles
        self._cfg = c = config.striker
        self.params = (string_bed_params if string_bed_params is not None
                       else default_string_bed_params(config))  # fmt: skip
        self._q_idx = handles.joint_position_indices(plant)
        self.q_home = robot_table().home_q_rad().astype(float)
        self.q_lo = plant.GetPositionLowerLimits()[self._q_idx] + _LIMIT_MARGIN_RAD
        self.q_hi = plant.GetPositionUpperLimits()[self._q_idx] - _LIMIT_MARGIN_RAD
        self.state_size = plant.num_multibody_states(handles.model_instance)
        self._ankle_pitch_cols = np.array([JOINT_NAMES.index("left_ankle_pitch_joint"),
                                           JOINT_NAMES.index("right_ankle_pitch_joint")])
        # Scratch plant context of the balance loop's kinematics, fully overwritten from x_robot
        # on every use (creating one per 5 ms tick costs more than the kinematics).
        self._scratch = plant.CreateDefaultContext()
        # Per-joint IK posture weights: the waist twists the 20 kg upper body, whose reaction
        # tips the stance, so it moves only where the arm cannot reach.
        self._posture_w = np.full(NUM_JOINTS, c.ik_posture_weight)
        self._posture_w[12:15] *= c.ik_waist_weight_scale
        self.q_ready = self._solve_ready_posture()
        self.planning_period_s = 1.0 / c.planning_rate_hz
        self.command_period_s = period = 1.0 / c.command_rate_hz
        # The plant steps before the command update at the same time t, so the command written
        # at t is read by the steps starting at t + h, ..., t + period: sampled at their mean.
        h = float(plant.time_step()) if plant.time_step() > 0.0 else 0.0
        self.command_lead_s = 0.5 * (period + h) if h > 0.0 else 0.5 * period
        self.profile = PlanningProfile()
        self._seed = int(config.seed)
        self._k_range = tuple(config.shuttle.drag_k_range_per_m)
        self._search = HitPointSearch.from_config(config, reach_indicator)
        self._jump = (jump_hit_from_config(config, self.planning_period_s) if self._search
                      else None)  # fmt: skip
        # With Legwork the feet move (a landing, a step): frame B follows them. With its jump
        # gate, no jump return is planned from a stance the legs would refuse to jump from.
        self._stance = (FeetStance(plant, handles, config.robot.base_xy_m,
                                   config.robot.base_yaw_rad) if config.legwork.moves_feet
                        else None)  # fmt: skip
        lw = config.legwork
        self._gate = (StanceReturnParams(**dataclasses.asdict(lw.stance_return))
                      if lw.jump_gate_enabled and self._stance is not None else None)  # fmt: skip
        self.feedforward = (InverseDynamicsFeedforward(plant, handles) if c.feedforward
                            else None)  # fmt: skip
        self._aim = None  # jump returns re-aimed in flight (hb_drake.control.jump_return_aim)
        if self._jump is not None and c.aerial_aim_window_s > 0.0:
            self._aim = JumpReturnAim(
                AerialAim(plant, handles, AerialAimParams(
                    window_s=c.aerial_aim_window_s, max_miss_m=c.aerial_aim_max_miss_m,
                    fade_out_s=c.aerial_aim_fade_out_s)),
                self._jump.rise_m, c.timing_lead_s, self.command_lead_s,
                c.aerial_aim_from_estimate, self._drag_k)  # fmt: skip
        self._stroke = StrokePlanner(plant, handles, config, self.params, self.q_ready,
                                     self._posture_w, self._clip,
                                     (self.q_lo, self.q_hi))  # fmt: skip

    def _solve_ready_posture(self) -> np.ndarray:
        """Ready posture (29,): racket up in front (``ready_racket_offset_m``), forehand face
        toward the net, by the shared IK on the home stance at the origin."""
        plant, h = self._plant, self._handles
        ctx = plant.CreateDefaultContext()
        set_home_state(plant, ctx, h)
        off = np.asarray(self._cfg.ready_racket_offset_m, float)
        r = solve_arm_pose(plant, ctx, h, np.array([off[0], off[1], off[2]]), [1.0, 0.0, 0.0],
                           "forehand", normal_tol_deg=20.0, q_nominal_joints=self.q_home,
                           joint_weights=self._posture_w, position_tol_m=0.02)  # fmt: skip
        if not r.success:
            raise RuntimeError(f"striker: ready posture unreachable ({r.info})")
        return np.clip(r.q[self._q_idx], self.q_lo, self.q_hi)

    def _clip(self, q: np.ndarray) -> np.ndarray:
        return np.clip(q, self.q_lo, self.q_hi)

    # ---- plans ---------------------------------------------------------------------------
    def initial_plan(self, t_s: float = 0.0) -> StrikePlan:
        """The home -> ready move over ``ready_transition_s`` from ``t_s`` (no swing)."""
        traj = JointTrajectory.rest_to_rest(self.q_home, self.q_ready, t_s,
                                            t_s + self._cfg.ready_transition_s)  # fmt: skip
        return self.with_table(StrikePlan(traj))

    def initial_command(self) -> np.ndarray:
        """[q_home clipped to the limits, 0]: the command held before the first tick."""
        return np.concatenate([np.clip(self.q_home, self.q_lo, self.q_hi), np.zeros(NUM_JOINTS)])

    def with_table(self, plan: StrikePlan) -> StrikePlan:
        """``plan`` with its trajectory sampled on the command ticks (one C++ call per plan
        instead of two trajectory evaluations per tick): from the plan's start (plans are made
        on planning ticks, which are command ticks) to just past its end, each at its lead."""
        period = self.command_period_s
        t0 = np.floor(plan.traj.start_time() / period + 1e-9) * period + self.command_lead_s
        n = int(np.ceil((plan.traj.end_time() - t0) / period)) + 2
        ts = t0 + period * np.arange(max(n, 1))
        q, v = plan.sample(ts)
        return dataclasses.replace(plan, table=CommandTable(t0, period, frozen_array(q),
                                                            frozen_array(v)))  # fmt: skip

    def update_plan(self, plan: StrikePlan, t_s: float, crossing, x_robot,
                    shuttle_estimate=None, return_target_xy_m=None,
                    k_per_m: float | None = None,
                    legs_free_s: float = -np.inf) -> StrikePlan:  # fmt: skip
        """The plan after a planning tick at ``t_s`` (``plan`` itself if it stands).

        ``return_target_xy_m`` (2,) overrides the configured return target (fixed, or drawn
        per serve: :func:`hb_drake.control.placement.return_target_xy`); ``k_per_m`` the
        estimator's fitted drag (1/m; None, or ``striker.plan_with_estimated_drag`` off: the
        nominal k), used for the incoming and the return flight; ``legs_free_s`` the time (s)
        from which the legs can start a jump's crouch (another leg plan ends then)."""
        crossing = np.asarray(crossing, float)
        if crossing.shape != (CROSSING_SIZE,):
            raise ValueError(f"crossing must have shape ({CROSSING_SIZE},), got {crossing.shape}")
        if crossing[4] <= 0.5 or not np.all(np.isfinite(crossing[:4])):
            return plan
        t = float(t_s)
        t_cross, p_C = float(crossing[0]), crossing[1:4].copy()
        c = self._cfg
        if not in_height_range(c, p_C) and self._search is None:
            return plan  # out of the standing reach: do not swing at it
        replan, same_serve = replan_wanted(plan, t, t_cross, p_C, c, _SAME_SERVE_S)
        if not replan:
            return plan
        x = np.asarray(x_robot, float)
        if x.shape != (self.state_size,):
            raise ValueError(f"x_robot must have shape ({self.state_size},), got {x.shape}")
        if (same_serve and np.isfinite(plan.jump_apex_s)
                and t > plan.jump_apex_s - self._jump.lead_s):
            # A jump return is replanned only before the crouch: after it the legs' jump is
            # under way, and the IK plans on the standing body, which the crouch has left.
            return plan
        k = self._drag_k(k_per_m)
        search = self._search
        if search is not None and self._stance is not None:
            search = self._search_at_feet(x)
        prev_apex = plan.last_jump_apex_s  # the last serve's jump return, if any
        if not same_serve and np.isfinite(plan.jump_apex_s):
            prev_apex = plan.jump_apex_s
        jump_cands = []  # (the gate reads the scratch context: _search_at_feet set it to x)
        if (self._jump is not None and shuttle_estimate is not None
                and not in_height_range(c, p_C)
                and (self._gate is None or self._stance.jump_allowed(self._scratch, self._gate))):
            jump_cands = search.jump_candidates(t, t_cross, shuttle_estimate, k,
                                                self._jump.rise_m,
                                                self._jump.min_lead_s(t, prev_apex,
                                                                      legs_free_s))  # fmt: skip
        cands = hit_candidates(c, search, t, t_cross, p_C, shuttle_estimate, k,
                               self._stroke.incoming_velocity)  # fmt: skip
        if same_serve and plan.swing and c.replan_hit_window_s > 0.0:
            t_prev = plan.t_hit_s + c.timing_lead_s
            cands = near_previous_hit(cands, t_prev, c.replan_hit_window_s)
            jump_cands = near_previous_hit(jump_cands, t_prev, c.replan_hit_window_s)
        if not cands and not jump_cands:
            return plan  # nothing along the flight the robot can reach in time
        wall0 = time.perf_counter()
        if not same_serve:
            plan = dataclasses.replace(plan, serve_number=plan.serve_number + 1)
        if return_target_xy_m is not None:
            target = np.asarray(return_target_xy_m, float)
        else:
            target = return_target_xy(c, self._seed, plan.serve_number)
        q_now, qd_now = plan.sample(t)
        args = (plan, t, x, q_now, qd_now, same_serve, target, (t_cross, p_C), k)
        new = best_swing(self._stroke, c, jump_cands, *args, airborne=True) if jump_cands else None
        if new is not None and new.swing:
            new = dataclasses.replace(new, jump_apex_s=new.t_hit_s + c.timing_lead_s)
        else:
            new = best_swing(self._stroke, c, cands, *args) if cands else new
        self.profile.plans += 1
        self.profile.wall_s += time.perf_counter() - wall0
        if same_serve and plan.swing and not new.swing and c.replan_keeps_swing:
            # The swing under way passed every gate when it was planned; a replan from its
            # mid-swing command to a moved prediction can fail the approach-speed gate where
            # the swing itself still meets the shuttle within the string bed's 0.1 m. It now
            # answers this prediction too: the next replan waits for the crossing to move on.
            return dataclasses.replace(plan, p_cross_C_m=new.p_cross_C_m,
                                       t_cross_s=new.t_cross_s, t_planned_s=new.t_planned_s,
                                       n_plans=new.n_plans)  # fmt: skip
        new = dataclasses.replace(new, last_jump_apex_s=prev_apex)
        return self.with_table(new)

    def _search_at_feet(self, x_robot):
        """The hit-point search at the robot's stance: the configured one until the feet have
        moved (:meth:`FeetStance.base`), then frame B re-placed on the feet."""
        self._plant.SetPositionsAndVelocities(self._scratch, self._handles.model_instance,
                                              x_robot)  # fmt: skip
        base, yaw, moved = self._stance.base(self._scratch)
        return self._search.at_stance(base, yaw) if moved else self._search

    def _drag_k(self, k_per_m) -> float:
        """The drag k (1/m) to plan with: the estimate clipped to the shuttle's k range, or the
        nominal one (no estimate, or ``plan_with_estimated_drag`` off)."""
        if k_per_m is None or not self._cfg.plan_with_estimated_drag or not k_per_m > 0.0:
            return self._stroke.k_nominal
        return float(np.clip(k_per_m, *self._k_range))

    # ---- commands ------------------------------------------------------------------------
    def reference_at(self, plan: StrikePlan, t_s: float):
        """(q, v, vdot) (29 each) of the plan's joint reference at ``t_s``
        (:meth:`StrikePlan.reference`)."""
        return plan.reference(t_s)

    def command_at(self, plan: StrikePlan, t_s: float, ankle_offset_rad: float = 0.0) -> np.ndarray:
        """[q_d (29), v_d (29)] of ``plan`` at ``t_s``: the trajectory (the table's row on a
        tick), the ankle offset added when the balance loop is on, clipped to the limits."""
        q, v = plan.table.lookup(t_s) if plan.table is not None else (None, None)
        if q is None:  # off the command ticks: evaluate the trajectory
            q, v = plan.sample(t_s)
        if self._cfg.balance_gain > 0.0:
            q = q.copy()
            q[self._ankle_pitch_cols] += ankle_offset_rad
        q_c = np.minimum(np.maximum(q, self.q_lo), self.q_hi)
        v = v * (q_c == q)  # a clipped target does not keep moving into the limit
        return np.concatenate([q_c, v])

    def balance_step(self, ankle_offset_rad: float, x_robot) -> float:
        """One tick of the ankle loop (``hb_drake.control.balance``): the new offset (rad)."""
        c = self._cfg
        self._plant.SetPositionsAndVelocities(self._scratch, self._handles.model_instance,
                                              x_robot)  # fmt: skip
        err, z_c = balance.capture_point_error_W(self._plant, self._scratch, self._handles)
        return balance.ankle_pitch_update(ankle_offset_rad, err[0], z_c, c.balance_gain,
                                          c.balance_max_rad)  # fmt: skip

    def command_tick(self, plan: StrikePlan, t_s: float, ankle_offset_rad: float, x_robot,
                     shuttle_now=None, aim=None):
        """(new ankle offset rad, command (58,)) of the command tick at ``t_s``. For a jump
        return's in-flight aim: ``shuttle_now`` = (estimate (7,) [p_C, v_C, valid] at ``t_s``,
        drag k 1/m or None; None: the plan's point), ``aim`` the last correction (30,:
        [hit time, dq (29)], updated in place; None: no aim)."""
        delta = ankle_offset_rad
        if self._cfg.balance_gain > 0.0:
            delta = self.balance_step(ankle_offset_rad, x_robot)
        command = self.command_at(plan, t_s + self.command_lead_s, delta)
        if self._aim is not None and aim is not None:
            command = self._aim.command(plan, t_s, command, x_robot, shuttle_now, aim, self.q_lo,
                                        self.q_hi)  # fmt: skip
        return delta, command

    def aims_from_estimate(self, plan: StrikePlan, t_s: float) -> bool:
        """Whether the command tick at ``t_s`` aims a jump return from the shuttle's estimate
        (``striker.aerial_aim_from_estimate``, inside the aim's window)."""
        return self._aim is not None and self._aim.from_estimate_at(plan, t_s)

    def feedforward_torque(self, plan: StrikePlan, t_s: float, command, x_robot) -> np.ndarray:
        """tau_ff (29,) N·m for the command of the tick at ``t_s`` (zeros when
        ``striker.feedforward`` is off): inverse dynamics of the commanded joint state with the
        plan's acceleration at the command's sample time (``hb_drake.control.feedforward``)."""
        if self.feedforward is None:
            return np.zeros(NUM_JOINTS)
        _, _, vdot = plan.reference(t_s + self.command_lead_s)
        return self.feedforward.torque(x_robot, command[:NUM_JOINTS], command[NUM_JOINTS:], vdot)


__all__ = ["CROSSING_SIZE", "SHUTTLE_ESTIMATE_SIZE", "PlanningProfile", "StrikerController"]
