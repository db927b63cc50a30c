"""One stroke of the model-based striker: from a hit point, its time and the incoming shuttle
velocity to a joint trajectory (a ``StrikePlan``).

  1. exit velocity landing at the return target over the net
     (:func:`hb_drake.control.strike_planning.return_velocity`), inverted through the string-bed
     model (``hb_drake.physics.impact``) into a face normal and a racket speed along it;
  2. hit posture by Drake ``InverseKinematics`` over the waist yaw and the right arm, the stance
     held (``hb_drake.kinematics.racket_arm_ik``); forehand for hit points right of
     ``backhand_y_offset_m``, backhand left of it; fallbacks: the other face, a looser position
     (4 cm), then a looser normal; no swing when the best posture misses the point by more than
     ``max_ik_error_m`` or the wanted normal by more than ``max_normal_error_deg``;
  3. hit joint velocity q̇_h = weighted pseudo-inverse of the racket-centre Jacobian (waist and
     right arm) times the racket velocity; the swing is one C1 cubic Hermite segment from rest
     at the ready posture to (q_h, q̇_h) at the hit time over ``swing_duration_s`` (it winds up
     by itself; from the command now where getting to the ready posture first is too fast or
     there is no time for it: ``hb_drake.control.stroke_path``), then a follow-through to rest
     (``follow_through_s``) and back to the ready posture (``recover_s``); in the strokes
     ``hit_velocity_in_limits`` names ("backhand", "both" or "none"), a joint whose wind-up
     would pass its limit gets only the share of q̇_h it can reach within the limit, the other
     joints giving the racket the rest where that asks none of them for more than
     ``max_prep_speed_radps`` (its command stops at the limit, and the joint met the hit at
     rest); no swing if the approach needs joint speeds above ``max_prep_speed_radps``.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from hb_drake.control import strike_planning as sp
from hb_drake.control.racket_inversion import racket_for_exit
from hb_drake.control.strike_plan import (JointTrajectory, StrikePlan, hermite_range,
                                          wind_up_bound)
from hb_drake.control.stroke_aim import StrokeAim, face_normal_W
from hb_drake.control.stroke_path import approach_speed, stroke_path
from hb_drake.control.swing_balance import SwingSupportCheck
from hb_drake.kinematics.racket_arm_ik import solve_arm_pose
from hb_drake.models.robot_table import JOINT_NAMES, NUM_JOINTS

# Swing joints (JOINT_NAMES positions) and their pseudo-inverse weights (larger = used less):
# waist yaw and the right arm; the wrist pitch/yaw motors have only 5 N·m, so they are used least.
_SWING_JOINTS = {"waist_yaw_joint": 10.0, "right_shoulder_pitch_joint": 1.0,
                 "right_shoulder_roll_joint": 1.0, "right_shoulder_yaw_joint": 1.0,
                 "right_elbow_joint": 1.0, "right_wrist_roll_joint": 2.0,
                 "right_wrist_pitch_joint": 8.0, "right_wrist_yaw_joint": 8.0}  # fmt: skip


def other_face(face: str) -> str:
    return "backhand" if face == "forehand" else "forehand"


class StrokePlanner:
    """Plans one stroke (see the module docstring); kinematics on a scratch plant context."""

    def __init__(self, plant, handles, config, params, q_ready, posture_weights, clip,
                 q_limits):
        """``clip``: q (29,) -> q inside the commanded joint limits; ``q_limits``: those
        limits (lower, upper), (29,) each, rad."""
        self._plant, self._h = plant, handles
        self._cfg = config.striker
        self._net_height_m = config.court.net_height_m
        self.k_nominal = float(np.mean(config.shuttle.drag_k_range_per_m))
        self._params = params
        self._q_ready = q_ready
        self._legs_at_stance = config.legwork.moves_feet
        self._posture_w = posture_weights
        self._clip = clip
        self._q_lo, self._q_hi = (np.asarray(a, float) for a in q_limits)
        self._q_idx = handles.joint_position_indices(plant)
        self._v_idx = handles.joint_velocity_indices(plant)
        self._swing_cols = np.array([JOINT_NAMES.index(n) for n in _SWING_JOINTS])
        self._swing_w = np.array(list(_SWING_JOINTS.values()))
        self._ctx = plant.CreateDefaultContext()  # fully overwritten by every plan
        self._support = SwingSupportCheck(plant, handles)
        self._aim = StrokeAim(plant, self._ctx, handles, params, self._cfg, self._net_height_m)
        # The hit posture's waist yaw stays within ik_waist_yaw_travel_rad of the ready one:
        # the waist twists the 20 kg upper body, and the one fall of 500 BWF serves followed
        # hits whose waist swept 3.7 rad (+1.32 to -2.38) from one stroke to the next.
        wy = JOINT_NAMES.index("waist_yaw_joint")
        travel = float(self._cfg.ik_waist_yaw_travel_rad)
        self._waist_col = wy
        self._waist_range = (float(q_ready[wy]) - travel, float(q_ready[wy]) + travel)

    def incoming_velocity(self, t_s: float, t_cross_s: float, shuttle_estimate,
                          k_per_m: float | None = None) -> np.ndarray:  # fmt: skip
        """The shuttle velocity (3,) at the crossing: the estimate flown there with drag
        ``k_per_m`` (default nominal), or the configured nominal velocity without a valid
        estimate."""
        k = self.k_nominal if k_per_m is None else float(k_per_m)
        if shuttle_estimate is not None:
            est = np.asarray(shuttle_estimate, float)
            if est[6] > 0.5 and np.all(np.isfinite(est[:6])):
                return sp.fly(est[:3], est[3:6], k, max(t_cross_s - t_s, 0.0), 0.025)[1]
        return np.asarray(self._cfg.nominal_incoming_C_mps, float)

    def _rest(self, t, q_now, qd_now, t_hit, common, info) -> StrikePlan:
        """No swing: go (back) to the ready posture and wait for a better prediction."""
        c = self._cfg
        t_end = t + max(c.recover_s, 1e-2)
        traj = JointTrajectory([t, t_end], np.column_stack([q_now, self._q_ready]),
                               np.column_stack([qd_now, np.zeros(NUM_JOINTS)]))  # fmt: skip
        return StrikePlan(traj=traj, t_hit_s=t_hit, ik_info=info, swing=False, **common)

    def make_plan(self, plan: StrikePlan, t: float, t_s: float, p_C: np.ndarray,
                  x: np.ndarray, v_in: np.ndarray, q_now: np.ndarray, qd_now: np.ndarray,
                  q_seed_prev: bool, target_xy_m, crossing: tuple,
                  faces: int = 6, k_per_m: float | None = None,
                  airborne: bool = False) -> StrikePlan:  # fmt: skip
        """The plan made at ``t`` for a hit at ``p_C`` at ``t_s`` (the command at ``t`` is
        (q_now, qd_now): the new trajectory starts there, C1), returning the shuttle to
        ``target_xy_m``; ``crossing`` = (t_cross_s, p_cross_C_m) the prediction it answers;
        ``faces``: how many of the IK fallbacks to try (6 = all); ``k_per_m``: the shuttle's
        drag for the return flight (default nominal); ``airborne``: the hit is in a jump's
        flight (no floor to hold the swing: the support check is skipped)."""
        c = self._cfg
        t_cross_s, p_cross = crossing
        plant, h = self._plant, self._h
        ctx = self._ctx
        plant.SetPositionsAndVelocities(ctx, h.model_instance, x)
        q_full = plant.GetPositions(ctx)

        target = np.array([target_xy_m[0], target_xy_m[1], 0.0])
        same_target = np.array_equal(target, plan.p_target_C_m)
        if q_seed_prev and same_target and np.linalg.norm(p_C - plan.p_hit_C_m) < 0.1:
            v_out = plan.v_out_C_mps  # the return barely changes for a small move: reuse it
        else:
            v_out = sp.return_velocity(p_C, target[:2], c.return_flight_time_s,
                                       self.k_nominal if k_per_m is None else k_per_m,
                                       self._net_height_m,
                                       c.net_clearance_m).v_out_C_mps  # fmt: skip
        strike = racket_for_exit(v_in, v_out, self._params, c.max_racket_speed_mps)

        y_base = plant.EvalBodyPoseInWorld(ctx, h.pelvis).translation()[1]
        first = "backhand" if p_C[1] - y_base > c.backhand_y_offset_m else "forehand"
        seed = None
        if q_seed_prev and plan.ik_success:
            seed = q_full.copy()
            seed[self._q_idx] = plan.traj.value(plan.t_hit_s)
        # Nearest the ready posture: the smallest swing.
        kw = dict(q_seed=seed, joint_weights=self._posture_w, q_nominal_joints=self._q_ready,
                  joint_ranges_rad={"waist_yaw_joint": self._waist_range},
                  optimality_tol=c.ik_optimality_tol)
        best = None
        # Fallbacks: the other face, then a looser position (the string bed is 0.1 m in
        # radius), then a looser normal (the racket velocity makes up for it, see below).
        loose_m = 4 * c.ik_position_tol_m
        attempts = ((first, c.ik_normal_tol_deg, c.ik_position_tol_m),
                    (other_face(first), c.ik_normal_tol_deg, c.ik_position_tol_m),
                    (first, c.ik_normal_tol_deg, loose_m),
                    (other_face(first), c.ik_normal_tol_deg, loose_m),
                    (first, 3 * c.ik_normal_tol_deg, loose_m),
                    (first, 60.0, loose_m))
        for face, tol_deg, tol_m in attempts[:max(1, faces)]:
            r = solve_arm_pose(plant, ctx, h, p_C, strike.n_W, face, normal_tol_deg=tol_deg,
                               position_tol_m=tol_m, max_iterations=c.ik_max_iterations,
                               **kw)  # fmt: skip
            if best is None or r.info["position_error_m"] < best.info["position_error_m"]:
                best = r
            if r.success:
                best = r
                break
        k_ret = self.k_nominal if k_per_m is None else k_per_m
        common = dict(p_cross_C_m=np.asarray(p_cross, float).copy(), t_cross_s=t_cross_s,
                      t_planned_s=t, n_plans=plan.n_plans + 1,
                      v_out_C_mps=np.asarray(v_out, float), p_hit_C_m=p_C.copy(),
                      p_target_C_m=target, serve_number=plan.serve_number)  # fmt: skip
        n_err_deg = np.rad2deg(np.arccos(np.clip(
            face_normal_W(plant, ctx, h, best.q, best.info["face"]) @ strike.n_W, -1.0, 1.0)))
        t_hit_cmd = t_s - c.timing_lead_s
        if best.info["position_error_m"] > c.max_ik_error_m or n_err_deg > c.max_normal_error_deg:
            reason = ("reach" if best.info["position_error_m"] > c.max_ik_error_m
                      else "face_normal")  # fmt: skip
            return self._rest(t, q_now, qd_now, t_hit_cmd, common,
                              dict(best.info, no_swing_reason=reason,
                                   face_normal_error_deg=float(n_err_deg)))  # fmt: skip
        face = best.info["face"]
        if best.success:
            best, n_ik, speed, v_out, _ = self._aim.best(best, face, tol_deg, tol_m, kw, p_C,
                                                         v_in, v_out, target, k_ret)  # fmt: skip
        else:
            n_ik, speed = self._aim.achieved(best.q, face, v_in, v_out)
        q_hit_full = best.q
        common["v_out_C_mps"] = np.asarray(v_out, float)
        # Where the string-bed model puts this stroke (the posture's own face normal): against
        # the landing it separates the planning miss from the execution miss.
        land_pred, net_margin_m, score_m = self._aim.predict(p_C, v_in, n_ik, speed, k_ret,
                                                             target)  # fmt: skip
        plant.SetPositions(ctx, q_hit_full)
        # Commanded above the plan by racket_speed_gain: the PD-tracked arm reaches only a
        # fraction of the planned speed at contact (the bench's measured ratio).
        v_racket = min(speed * c.racket_speed_gain, c.max_racket_speed_mps) * n_ik
        q_hit = q_hit_full[self._q_idx]
        k0, k_h = t, t_hit_cmd
        k_w = k_h - c.swing_duration_s
        if self._legs_at_stance:
            # With Legwork the legs stay at the stance: the IK keeps them where they were
            # measured, and a plan made while Legwork has them crouched (a jump) or stepping
            # would command that posture on top of Legwork's own leg offsets (the legs folded
            # 0.2 m in a jump's flight). Without it the measured legs are kept: commanding the
            # exact stance instead put 2 falls into 1,000 serves that had none.
            q_hit[:12] = self._q_ready[:12]
        # The swing is one cubic from rest at the ready posture (reached first, if there is
        # time) to the hit state (q_hit, qd_hit) over swing_duration_s: it winds up by itself
        # where the hit velocity needs it (a cubic with end slope v over T backs off by up to
        # ~0.15 v T), with no separate wind-up posture far from ready (those preparation sweeps,
        # tried first, spun the robot on its soles). Where reaching the ready posture first
        # would ask a joint for more than max_prep_speed_radps (the arm still on its way back
        # from the last stroke's follow-through), the swing starts from the command now.
        Z = np.zeros(NUM_JOINTS)
        for prepared in ((True, False) if k_w > k0 + c.prepare_min_s else (False,)):
            swing_start = ((self._q_ready, Z, k_h - k_w) if prepared
                           else (q_now, qd_now, max(k_h - k0, 1e-3)))  # fmt: skip
            qd_hit = self._hit_joint_velocity(ctx, v_racket, q_hit, swing_start, face)
            q_f = self._clip(q_hit + qd_hit * c.follow_through_s / 2.0)
            q_f[self._waist_col] = np.clip(q_f[self._waist_col], *self._waist_range)
            traj = stroke_path(k0, k_h, (q_now, qd_now), self._q_ready, (q_hit, qd_hit), q_f,
                               c.swing_duration_s, c.follow_through_s, c.recover_s,
                               prepared)  # fmt: skip
            # Gate: the approach (up to 0.1 s before the hit) stays below max_prep_speed_radps.
            prep_speed, i_j, before_s = approach_speed(traj, k0, k_h)
            if prep_speed <= c.max_prep_speed_radps:
                break
        else:
            return self._rest(t, q_now, qd_now, t_hit_cmd, common,
                              dict(best.info, prep_speed_radps=prep_speed,
                                   prep_speed_joint=JOINT_NAMES[i_j],
                                   prep_speed_before_hit_s=before_s,
                                   no_swing_reason="prep_speed"))  # fmt: skip
        k_f = k_h + c.follow_through_s
        # Gate: the planted soles must hold the swing and its follow-through (standing hits).
        held = None if airborne else self._support(x, traj, max(k0, k_w), k_f)
        support = {} if held is None else dict(swing_zmp_out_m=held.zmp_out_m,
                                               swing_yaw_moment_Nm=held.yaw_moment_Nm)
        if held is not None and held.zmp_out_m > c.max_swing_zmp_out_m:
            return self._rest(t, q_now, qd_now, t_hit_cmd, common,
                              dict(best.info, no_swing_reason="balance", **support))
        return StrikePlan(traj=traj, t_hit_s=t_hit_cmd, face=face, n_hit_W=n_ik,
                          v_racket_W_mps=v_racket, ik_success=bool(best.success),
                          ik_info=dict(best.info, q_plan=q_full, q_hit=q_hit_full,
                                       predicted_landing_xy_m=np.asarray(land_pred[:2], float),
                                       predicted_net_margin_m=net_margin_m, aim_score_m=score_m,
                                       **support),
                          swing=True,
                          **common)  # fmt: skip

    def _hit_joint_velocity(self, ctx, v_racket_W: np.ndarray, q_hit: np.ndarray,
                            swing_start: tuple, face: str) -> np.ndarray:  # fmt: skip
        """Weighted least-norm joint velocities (29,) giving the racket centre ``v_racket_W``
        at the hit posture in ``ctx`` (``q_hit`` (29,), as commanded); for a stroke of a
        ``face`` that ``hit_velocity_in_limits`` names ("backhand"; "both": either face; "none":
        neither), kept inside the limits where that costs little: a joint whose swing segment
        from ``swing_start`` = (q (29,), q̇ (29,), duration s) to (q_hit, q̇) would wind up past
        its commanded limit (further than its end points are) is held at the largest velocity
        that does not (``wind_up_bound``), and the other joints give the racket the rest. That
        solution is kept only when it sends no other joint past its limit and no joint faster
        than ``max_prep_speed_radps`` (the speed the approach may ask of a joint) or than the
        plain one's fastest, whichever is more; otherwise (the rest of the arm near a singular
        posture for the racket's velocity) the plain one stands."""
        plant, cols = self._plant, self._swing_cols
        J = plant.CalcJacobianTranslationalVelocity(
            ctx, JacobianWrtVariable.kV, self._h.racket.body_frame(), np.zeros(3),
            plant.world_frame(), plant.world_frame())  # fmt: skip
        Js = J[:, self._v_idx[cols]]
        Winv = np.diag(1.0 / self._swing_w)
        qd_s = Winv @ Js.T @ np.linalg.solve(Js @ Winv @ Js.T + 1e-6 * np.eye(3), v_racket_W)
        qd = np.zeros(NUM_JOINTS)
        qd[cols] = qd_s
        if self._cfg.hit_velocity_in_limits not in ("both", face):
            return qd
        q0, qd0, duration_s = swing_start
        q0, qd0, q1 = np.asarray(q0)[cols], np.asarray(qd0)[cols], np.asarray(q_hit)[cols]
        lo = np.minimum(self._q_lo[cols], np.minimum(q0, q1)) - 1e-9
        hi = np.maximum(self._q_hi[cols], np.maximum(q0, q1)) + 1e-9

        def passing(qd_try):
            seg_lo, seg_hi = hermite_range(q0, qd0, q1, qd_try, duration_s)
            return (seg_lo < lo) | (seg_hi > hi)

        held = passing(qd_s)
        if held.any() and not held.all():
            qd_b = qd_s.copy()
            qd_b[held] = wind_up_bound(q0[held], qd0[held], q1[held], qd_s[held], duration_s,
                                        lo[held], hi[held])  # fmt: skip
            free = ~held
            W_f = np.diag(1.0 / self._swing_w[free])
            J_f = Js[:, free]
            rest = v_racket_W - Js[:, held] @ qd_b[held]
            qd_b[free] = W_f @ J_f.T @ np.linalg.solve(J_f @ W_f @ J_f.T + 1e-6 * np.eye(3), rest)
            fastest = max(float(np.max(np.abs(qd_s))), self._cfg.max_prep_speed_radps)
            if not passing(qd_b)[free].any() and float(np.max(np.abs(qd_b))) <= fastest:
                qd[cols] = qd_b
        return qd
