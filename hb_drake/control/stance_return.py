"""Back to the ready stance: when the feet have left their home placements (a jump's landing
slides and turns them, and nothing else brings them back), one foot move per foot that is off,
and a jump only from a stance close to home.

Why: a landing leaves the feet a few centimetres and up to ~0.15 rad off where they took off,
and the drift adds up over a rally; a jump planned from a narrowed stance has no leg posture
that lands it (the plan's leg IK misses its targets by centimetres) and falls.

The plan (:func:`plan_stance_return`) is the footwork's (hb_drake.control.footwork): for each
foot that is off, the worse first, a weight shift onto the other foot, the swing to its home
pose (position and heading), then the shift back to the middle of the home stance, with the
footwork's timing (``FootworkParams``: shift_s, swing_s, hold_s, clearance_m, crouch_m).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform

from hb_drake.control.footwork import (FootworkParams, build_leg_plan, moves_duration_s,
                                       upright_pelvis)  # fmt: skip
from hb_drake.control.jump import plan_jump
from hb_drake.control.leg_plan import LegPlan, Step, foot_poses
from hb_drake.models.drake_plant import set_home_state

KIND = "return"  # LegPlan.kind of a stance return


@dataclass(frozen=True)
class StanceReturnParams:
    """When the feet go back home and when a jump is refused (SI units)."""

    pos_tol_m: float = 0.04  # a foot this far (xy) from its home placement is moved back
    yaw_tol_rad: float = 0.15  # or turned this far from its home heading
    after_hit_s: float = 0.3  # earliest start after the last crossing the legs planned for
    settle_before_hit_s: float = 0.1  # a return must end this long before the next hit
    jump_pos_tol_m: float = 0.04  # no jump from a stance with a foot farther off than this
    jump_yaw_tol_rad: float = 0.15  # or turned farther than this
    max_jump_ik_residual_m: float = 0.01  # no jump whose leg IK misses its targets by more


def _yaw(X: RigidTransform) -> float:
    R = X.rotation().matrix()
    return float(np.arctan2(R[1, 0], R[0, 0]))


def home_foot_poses(plant, handles, base_xy_m, base_yaw_rad: float) -> list[RigidTransform]:
    """The feet's poses (W; left, right) at the home posture with the base at ``base_xy_m`` (m)
    and ``base_yaw_rad``: the stance a return steps back to."""
    home = plant.CreateDefaultContext()
    set_home_state(plant, home, handles, base_xy_m, base_yaw_rad)
    return foot_poses(plant, home, handles)


def stance_errors(X_feet, X_home) -> np.ndarray:
    """(2, 2): per foot (left, right) its xy distance (m) from its home pose and its heading's
    difference (rad, wrapped to [-pi, pi]) from the home heading."""
    out = np.zeros((2, 2))
    for j, (X, H) in enumerate(zip(X_feet, X_home)):
        out[j, 0] = float(np.linalg.norm(X.translation()[:2] - H.translation()[:2]))
        out[j, 1] = float(np.angle(np.exp(1j * (_yaw(X) - _yaw(H)))))
    return out


def feet_off(errors: np.ndarray, pos_tol_m: float, yaw_tol_rad: float) -> list[int]:
    """The feet (0 left, 1 right) off their home poses by more than the tolerances, the worse
    first (by position error over ``pos_tol_m`` or heading error over ``yaw_tol_rad``)."""
    score = np.maximum(errors[:, 0] / pos_tol_m, np.abs(errors[:, 1]) / yaw_tol_rad)
    return [int(j) for j in np.argsort(-score, kind="stable") if score[j] > 1.0]


def jump_allowed(errors: np.ndarray, p: StanceReturnParams) -> bool:
    """A jump may start from this stance (no foot off by more than the jump tolerances)."""
    return not feet_off(errors, p.jump_pos_tol_m, p.jump_yaw_tol_rad)


def return_duration_s(n_feet: int, fw: FootworkParams) -> float:
    """The time a return moving ``n_feet`` feet takes (s)."""
    return moves_duration_s(n_feet, fw)


def plan_stance_return(plant, ctx, handles, t0_s: float, X_home, fw: FootworkParams,
                       p: StanceReturnParams, max_feet: int = 2) -> LegPlan | None:  # fmt: skip
    """The plan moving the feet that are off (at most ``max_feet`` of them, the worse first)
    back to their home poses ``X_home`` (W, left and right), from the robot's state in ``ctx``
    (a scratch context, overwritten by the IK), starting at ``t0_s``; None when no foot is
    off (or, with ``fw.com_model`` "zmp", no CoM path keeps the ZMP inside the feet)."""
    X_feet0 = foot_poses(plant, ctx, handles)
    order = feet_off(stance_errors(X_feet0, X_home), p.pos_tol_m, p.yaw_tol_rad)[:max_feet]
    if not order:
        return None
    X_WP0 = upright_pelvis(plant.EvalBodyPoseInWorld(ctx, handles.pelvis))
    q_idx = handles.joint_position_indices(plant)
    q_legs0 = plant.GetPositions(ctx)[q_idx[:12]].copy()
    feet = np.array([X.translation() for X in X_feet0])
    dyaw = np.zeros(2)
    t = t0_s + fw.hold_s
    keys = [(t0_s, feet.copy(), np.ones(2), -1, dyaw.copy()),
            (t, feet.copy(), np.ones(2), -1, dyaw.copy())]
    steps = []
    for foot in order:
        w = np.ones(2)
        w[foot] = fw.light_weight
        t += fw.shift_s
        keys.append((t, feet.copy(), w, -1, dyaw.copy()))
        new, new_yaw = feet.copy(), dyaw.copy()
        # The home placement at the floor height the foot stands at now.
        new[foot, :2] = X_home[foot].translation()[:2]
        new_yaw[foot] = np.angle(np.exp(1j * (_yaw(X_home[foot]) - _yaw(X_feet0[foot]))))
        steps.append(Step(foot, t, t + fw.swing_s, feet[foot].copy(), new[foot].copy()))
        t += fw.swing_s
        keys.append((t, new.copy(), w, foot, new_yaw.copy()))
        feet, dyaw = new, new_yaw
    t += fw.shift_s
    keys.append((t, feet.copy(), np.ones(2), -1, dyaw.copy()))
    t += fw.hold_s
    keys.append((t, feet.copy(), np.ones(2), -1, dyaw.copy()))
    return build_leg_plan(plant, ctx, handles, keys, steps, X_WP0, X_feet0, q_legs0, fw,
                          float("nan"), None, kind=KIND)  # fmt: skip


def planned_return(plant, ctx, handles, t_s: float, X_home, fw: FootworkParams,
                   p: StanceReturnParams, deadline_s: float = np.inf) -> LegPlan | None:
    """The return to start now (``t_s``) from the robot in ``ctx``: of the feet that are off,
    as many (the worse first) as end ``p.settle_before_hit_s`` before ``deadline_s`` (the next
    hit; inf: no shuttle on its way); None when no foot is off or not one fits."""
    errors = stance_errors(foot_poses(plant, ctx, handles), X_home)
    n = len(feet_off(errors, p.pos_tol_m, p.yaw_tol_rad))
    while n > 0 and t_s + return_duration_s(n, fw) > deadline_s - p.settle_before_hit_s:
        n -= 1
    if n == 0:
        return None
    return plan_stance_return(plant, ctx, handles, t_s, X_home, fw, p, max_feet=n)


def jump_refusal(plant, ctx, handles, X_home, p: StanceReturnParams,
                 plan: LegPlan | None = None) -> str | None:  # fmt: skip
    """Why a jump must not start from the robot in ``ctx`` (or with ``plan``): "stance" (a foot
    off its home pose by more than the jump tolerances), "ik" (the plan's leg IK misses its
    targets by more than ``max_jump_ik_residual_m``); None when it may."""
    if plan is None:
        errors = stance_errors(foot_poses(plant, ctx, handles), X_home)
        return None if jump_allowed(errors, p) else "stance"
    residual = float(plan.events.get("ik_residual", 0.0))
    return "ik" if residual > p.max_jump_ik_residual_m else None


def refusal_record(reason: str, t_apex_s: float, t_s: float) -> dict:
    """The legs' log record of a jump refused at ``t_s`` for the apex ``t_apex_s`` (a dropped
    jump with its reason, see ``hb_drake.diagrams.legwork_log``)."""
    return {"kind": "jump", "t_contact_s": t_apex_s, "t_start_s": t_s, "t_end_s": t_s,
            "shift_W_m": [0.0, 0.0, 0.0], "steps": [], "dropped": 1.0, "refused": reason}


class StanceGuard:
    """The jump gate and the stance return for one robot, as ``Legwork`` asks them: the home
    foot poses (the configured stance), the tolerances (``config.legwork.stance_return``), the
    footwork timing a return steps with, and which of the two is on. It keeps no state."""

    def __init__(self, plant, handles, config, footwork: FootworkParams, gate_on: bool,
                 return_on: bool):  # fmt: skip
        self._plant, self._handles, self._fw = plant, handles, footwork
        self.params = StanceReturnParams(**dataclasses.asdict(config.legwork.stance_return))
        self.gate_on, self.return_on = bool(gate_on), bool(return_on)
        self.X_home = home_foot_poses(plant, handles, config.robot.base_xy_m,
                                      config.robot.base_yaw_rad)  # fmt: skip

    def jump(self, ctx, z_cross_m: float, t_apex_s: float, jp, t_s: float):
        """(``plan_jump`` from the robot in ``ctx`` with ``jp``, None), or (None, the refusal's
        record) when the gate refuses it (a stance off home, a leg plan missing its IK)."""
        plant, h, p = self._plant, self._handles, self.params
        reason = jump_refusal(plant, ctx, h, self.X_home, p) if self.gate_on else None
        plan = None if reason else plan_jump(plant, ctx, h, z_cross_m, t_apex_s, jp, t_s)
        if plan is not None and self.gate_on:
            reason = jump_refusal(plant, ctx, h, self.X_home, p, plan)
        return (plan, None) if reason is None else (None, refusal_record(reason, t_apex_s, t_s))

    def stance_return(self, ctx, t_s: float, t_hit_s: float, t_last_cross_s: float):
        """(a return starting at ``t_s`` from the robot in ``ctx``, the body's move at its end
        (3,) m W) when the return is on, the last crossing the legs planned for is
        ``after_hit_s`` behind, a foot is off and the return ends before ``t_hit_s``; else
        None."""
        if not self.return_on or t_s < t_last_cross_s + self.params.after_hit_s:
            return None  # (a nan crossing time compares False: no hit planned yet)
        plan = planned_return(self._plant, ctx, self._handles, t_s, self.X_home, self._fw,
                              self.params, t_hit_s)  # fmt: skip
        if plan is None:
            return None
        return plan, (*(plan.com_p_W[-1, :2] - plan.com_p_W[0, :2]), 0.0)

    def hides(self, plan: LegPlan | None, t_cross_s: float) -> bool:
        """A shuttle due at ``t_cross_s`` comes while the return ``plan`` still moves the feet."""
        return (plan is not None and plan.kind == KIND
                and t_cross_s < plan.end_s + self.params.settle_before_hit_s)
