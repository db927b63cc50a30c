"""The striker's choice among hit candidates: whether a tick replans at all, the best swing of a
candidate list, the jump return's numbers, the aim's miss, the replan window, and frame B placed
on the feet.

Pure functions and one small kinematic helper (:class:`FeetStance`, a finalized Drake plant on
a scratch context), so ``StrikerController`` keeps to planning and command sampling.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from hb_drake.control.leg_plan import feet_heading_rad, foot_poses
from hb_drake.control.stance_return import home_foot_poses, jump_allowed, stance_errors

# Feet farther than this from the configured stance re-place the hit-point search's frame B.
STANCE_MOVED_M = 0.01
STANCE_TURNED_RAD = 0.02


@dataclass(frozen=True)
class JumpHit:
    """A jump return's numbers for the hit-point search: the rise (m) the arm plan assumes at
    the apex (the jump's expected pelvis rise) and the least time (s) from planning to the
    apex (the crouch and push, plus two planning periods for the legs to take the request)."""

    rise_m: float
    lead_s: float
    after_s: float = 0.0  # from a jump's apex to the end of its landing (the legs are busy)

    def min_lead_s(self, t_s: float, previous_apex_s: float,
                   legs_free_s: float = -np.inf) -> float:  # fmt: skip
        """The least time (s) from ``t_s`` to a jump return's apex: ``lead_s``, no crouch
        before the previous jump (apex ``previous_apex_s``, nan: none) has landed and stood up,
        nor before the legs' other plan (a lean, a step) ends at ``legs_free_s``."""
        lead = self.lead_s
        if np.isfinite(previous_apex_s):
            lead = max(lead, previous_apex_s + self.after_s + self.lead_s - t_s)
        if np.isfinite(legs_free_s):
            lead = max(lead, legs_free_s + self.lead_s - t_s)
        return lead


def jump_hit_from_config(config, planning_period_s: float) -> JumpHit | None:
    """The jump return's numbers from ``legwork.jump``, None when ``legwork.jump_enabled`` is
    off."""
    if not config.legwork.jump_enabled:
        return None
    from hb_drake.control.jump import (JumpParams, full_rise_crossing_m, jump_timing,
                                       striker_shift_m)  # fmt: skip

    jp = JumpParams(**dataclasses.asdict(config.legwork.jump))
    z = full_rise_crossing_m(jp)
    tm = jump_timing(z, 0.0, jp)
    return JumpHit(striker_shift_m(z, jp), -tm.t_start_s + 2.0 * planning_period_s,
                   tm.t_end_s - tm.t_apex_s)


def aim_score_m(plan) -> float:
    """The planner's aim score of a swing (``strike_planning.aim_score_m``: its predicted landing
    miss, or more than any landing miss when it is predicted into the net; inf: unknown)."""
    score = float(plan.ik_info.get("aim_score_m", np.inf))
    return score if np.isfinite(score) else float("inf")


def replan_wanted(plan, t_s: float, t_cross_s: float, p_cross_C_m, striker_cfg,
                  same_serve_s: float) -> tuple[bool, bool]:  # fmt: skip
    """(replan, same serve) for a planning tick at ``t_s`` with the crossing (``t_cross_s``,
    ``p_cross_C_m``): the same serve's crossing (within ``same_serve_s`` of the plan's) is
    replanned only before ``commit_before_hit_s``, at most every ``replan_min_interval_s``, and
    only once the crossing has moved (``replan_position_m``) or been retimed
    (``replan_time_s``); another serve's waits for this stroke's follow-through."""
    c = striker_cfg
    same = bool(np.isfinite(plan.t_hit_s) and abs(t_cross_s - plan.t_cross_s) < same_serve_s)
    if same:
        if plan.t_hit_s - t_s < c.commit_before_hit_s:
            return False, same  # committed: the swing is under way
        if t_s - plan.t_planned_s < c.replan_min_interval_s - 1e-9:
            return False, same  # bounds the IK solves per serve (the estimate converges meanwhile)
        moved = np.linalg.norm(np.asarray(p_cross_C_m) - plan.p_cross_C_m) > c.replan_position_m
        retimed = abs(t_cross_s - plan.t_cross_s) > c.replan_time_s
        return bool(moved or retimed), same
    if np.isfinite(plan.t_hit_s) and t_s < plan.t_hit_s + c.follow_through_s:
        return False, same  # finish this stroke's swing before planning the next
    return True, same


def near_previous_hit(cands: list, t_prev_s: float, window_s: float) -> list:
    """The candidates within ``window_s`` of the previous swing's hit time (the shuttle's time
    ``t_prev_s``), nearest first; all of them when none is that near. A replan that jumps to a
    point far along the flight re-targets the swing to a posture far from the one under way
    (the waist swept 0.7 rad in one replan 0.4 s before a hit, and the robot fell)."""
    near = [x for x in cands if abs(x[0] - t_prev_s) <= window_s]
    return sorted(near, key=lambda x: abs(x[0] - t_prev_s)) if near else cands


def best_swing(stroke, striker_cfg, cands, plan, t, x, q_now, qd_now, same_serve, target,
               crossing, k, airborne: bool = False):  # fmt: skip
    """The plan for the first candidate (t_hit, p_hit, v_in) that swings — or, with
    ``hit_choose_by_aim``, the swing with the best aim score (:func:`aim_score_m`: predicted to
    cross the net, then landing nearest its target), trying later candidates while its score is
    above ``aim_tolerance_m`` — else the first no-swing plan (None: no candidates).
    ``stroke`` is the striker's ``StrokePlanner``; the other arguments are its ``make_plan``'s
    (``airborne``: jump returns)."""
    c = striker_cfg
    new = None
    for i, (t_hit, p_hit, v_in) in enumerate(cands):
        cand = stroke.make_plan(plan, t, t_hit, p_hit, x, v_in, q_now, qd_now,
                                q_seed_prev=same_serve, target_xy_m=target, crossing=crossing,
                                faces=6 if i == 0 else 2, k_per_m=k,
                                airborne=airborne)  # fmt: skip
        if not cand.swing:
            new = new if new is not None else cand
            continue
        if new is None or not new.swing or aim_score_m(cand) < aim_score_m(new):
            new = cand
        if not c.hit_choose_by_aim or aim_score_m(new) <= c.aim_tolerance_m:
            break
    return new


def _mid_and_heading(X_feet) -> tuple[np.ndarray, float]:
    """The feet's midpoint (2,) m and mean heading (rad) from their poses (left, right) W."""
    mid = 0.5 * (X_feet[0].translation()[:2] + X_feet[1].translation()[:2])
    return mid, feet_heading_rad(X_feet)


def _rot2(yaw: float, d) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])


class FeetStance:
    """Frame B (the hit-point search's robot frame) from where the feet are: the configured
    base placement held in the feet's frame (their midpoint, x along their mean heading) at the
    home posture, carried to the measured feet.

    Args:
        plant, handles: the striker's finalized plant and ``G1PlantHandles``.
        base_xy_m, base_yaw_rad: the configured stance (``config.robot``).
    """

    def __init__(self, plant, handles, base_xy_m, base_yaw_rad: float):
        self._plant, self._handles = plant, handles
        self.home_xy_m = np.asarray(base_xy_m, float)
        self.home_yaw_rad = float(base_yaw_rad)
        # (left, right) W at the home stance
        self.X_home_feet = home_foot_poses(plant, handles, base_xy_m, base_yaw_rad)
        mid, yaw = _mid_and_heading(self.X_home_feet)
        self._base_in_feet = _rot2(-yaw, self.home_xy_m - mid)
        self._yaw_in_feet = self.home_yaw_rad - yaw

    def feet(self, ctx) -> tuple[np.ndarray, float]:
        """The feet's midpoint (2,) m and mean heading (rad) in the plant context ``ctx``."""
        return _mid_and_heading(foot_poses(self._plant, ctx, self._handles))

    def base(self, ctx) -> tuple[np.ndarray, float, bool]:
        """(base xy (2,) m, yaw rad, moved): frame B on the feet in ``ctx``; ``moved`` when it is
        ``STANCE_MOVED_M`` / ``STANCE_TURNED_RAD`` or more from the configured stance (a jump's
        landing moves the feet 1-5 cm and turns them up to ~0.2 rad)."""
        mid, yaw = self.feet(ctx)
        base = mid + _rot2(yaw, self._base_in_feet)
        yaw_b = yaw + self._yaw_in_feet
        turned = abs((yaw_b - self.home_yaw_rad + np.pi) % (2 * np.pi) - np.pi)
        moved = bool(np.linalg.norm(base - self.home_xy_m) >= STANCE_MOVED_M
                     or turned >= STANCE_TURNED_RAD)  # fmt: skip
        return base, yaw_b, moved

    def jump_allowed(self, ctx, gate) -> bool:
        """Whether the legs' jump gate (``StanceReturnParams`` ``gate``) lets a jump start from
        the feet in ``ctx`` (each within its jump tolerances of its home pose)."""
        X = foot_poses(self._plant, ctx, self._handles)
        return jump_allowed(stance_errors(X, self.X_home_feet), gate)
