"""Lean: the body shifted sideways over one foot, both feet planted, for a crossing near the
body's centre line.

Why: the standing striker's success rate rises with the crossing's lateral offset from the
pelvis. On the evaluator's paper protocol (seeds 0-4, Drake, the serves without a jump) it is
0.38-0.46 within 0.15 m of the centre line, 0.74-0.80 at 0.15-0.25 m and 0.78-0.94 beyond:
near the line neither face reaches the wanted normal, the wind-up is too fast or the arm does
not reach. A side step (hb_drake.control.footwork) moves the body as far (5 cm, one foot
move) but takes 0.9 s, which under half the serves' 0.9-1.3 s flights leave it; a lean takes
``hold_s`` + ``shift_s`` (0.5 s).
Measured in the rally it wins backhands near the line and costs as many jump returns (the legs
are busy), so ``legwork.lean_enabled`` is off by default (docs/whole-body-striker.md).

When (:func:`lean_offset`), with the crossing's lateral offset y_B from the pelvis (robot frame
B, +y left): for y_B from ``split_y_m`` up to ``band_m`` the body moves right (the crossing
farther left of it: a backhand), for y_B from -``forehand_band_m`` up to ``split_y_m`` it moves
left (a forehand; 0: never), until the crossing would be ``target_abs_y_m`` off the centre line,
at most ``max_m``; none below ``min_m``. Crossings above the standing striker's height range
(the jump band) get none (``Legwork``).

How (:func:`plan_lean`): the support held, a weight shift onto the foot on the side of the move
(the other foot keeps the weight that puts the support's centroid ``offset_m`` from the middle),
held through the hit; ``return_after_hit_s`` after it the shift back to the middle. The plan is
the footwork's (:func:`hb_drake.control.footwork.build_leg_plan`: the CoM path of the
footwork's ``com_model``, the legs from the leg IK on the pelvis moved with the CoM), with kind
"lean", no foot move and the wanted move in its events (``offset_m``). The body's
displacement still to come at the hit is :func:`body_shift_W` of the plan.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from hb_drake.control.footwork import (FootworkParams, build_leg_plan, plan_side_step,
                                       plan_start, side_step_offset, sole_centroid_F)  # fmt: skip
from hb_drake.control.leg_plan import LegPlan, lateral_offset


# A lean not begun is planned again when the estimate moves its wanted offset by more (m).
LEAN_REPLAN_M = 0.02
# The largest lean, as a share of the feet's half width (the light foot keeps >= 1/19 of the
# CoM target's weight).
MAX_SHARE_OF_HALF_WIDTH = 0.9


@dataclass(frozen=True)
class LeanParams:
    """When and how far to lean (SI units)."""

    band_m: float = 0.25
    split_y_m: float = -0.05
    forehand_band_m: float = 0.0
    target_abs_y_m: float = 0.3
    max_m: float = 0.05
    min_m: float = 0.02
    shift_s: float = 0.4
    hold_s: float = 0.1
    crouch_m: float = 0.0
    settle_before_hit_s: float = 0.1
    return_after_hit_s: float = 0.4
    return_shift_s: float = 0.6  # the shift back to the middle (0.4: the light foot slid 5 mm)
    # A jump's crouch starts no sooner after a lean's end: a jump begun 0.04 s after the shift
    # back came to rest fell (the evaluator, paper seed 0).
    jump_after_s: float = 0.4

    def validate(self) -> None:
        if not 0.0 < self.min_m <= self.max_m:
            raise ValueError(f"lean needs 0 < min_m <= max_m, got {self.min_m}, {self.max_m}")
        if self.target_abs_y_m < self.band_m:
            raise ValueError("lean target_abs_y_m must be at least band_m")


def lean_offset(y_B_m: float, p: LeanParams) -> float:
    """The body's lateral move (m, +y_B left) for a crossing at lateral offset ``y_B_m``; 0.0 for
    none."""
    if p.split_y_m <= y_B_m < p.band_m:
        s = -1.0  # the body's direction, away from the crossing: right, for a backhand
    elif -p.forehand_band_m < y_B_m < p.split_y_m:
        s = 1.0  # left, for a forehand
    else:
        return 0.0  # (NaN included)
    d = min(p.max_m, p.target_abs_y_m + s * y_B_m)
    return float(s * d) if d >= p.min_m else 0.0


def lean_weights(offset_m: float, half_width_m: float) -> np.ndarray:
    """Support weights (left, right) whose centroid of two feet ``2 half_width_m`` apart lies
    ``offset_m`` (+ = left) from their middle: the loaded foot 1, the other (h - |d|) / (h + |d|).
    """
    if not 0.0 < abs(offset_m) < half_width_m:
        raise ValueError(f"a lean of {offset_m:+.3f} m must lie inside the feet's half width "
                         f"{half_width_m:.3f} m")  # fmt: skip
    light = (half_width_m - abs(offset_m)) / (half_width_m + abs(offset_m))
    return np.array([1.0, light]) if offset_m > 0 else np.array([light, 1.0])


def _feet_half_width_m(handles, X_feet, y_W) -> float:
    """Half the distance (m) between the soles' centroids along ``y_W``."""
    c = [X.translation() + X.rotation().matrix() @ sole_centroid_F(b.name())
         for X, b in zip(X_feet, handles.feet)]
    return 0.5 * abs(float((c[0] - c[1]) @ y_W))


def plan_lean(plant, ctx, handles, t0_s: float, offset_m: float, t_hit_s: float,
              p: LeanParams, fw: FootworkParams) -> LegPlan | None:  # fmt: skip
    """The lean moving the body ``offset_m`` sideways (robot +y, + = left) from the robot's
    state in ``ctx`` (a scratch plant context, overwritten by the IK), starting at ``t0_s`` (or
    later) and in place ``settle_before_hit_s`` before ``t_hit_s``; ``fw`` gives the plan grid,
    the leg IK stride and the CoM model. None when there is no time for it, or when the feet
    stand too close along the pelvis' left axis for it (``MAX_SHARE_OF_HALF_WIDTH``)."""
    t_in = p.hold_s + p.shift_s
    t_start = max(t0_s, t_hit_s - p.settle_before_hit_s - t_in)
    if t_start + t_in > t_hit_s - p.settle_before_hit_s + 1e-9 or offset_m == 0.0:
        return None
    X_WP0, X_feet0, q_legs0, y_W = plan_start(plant, ctx, handles)
    half_width = _feet_half_width_m(handles, X_feet0, y_W)
    if abs(offset_m) > MAX_SHARE_OF_HALF_WIDTH * half_width:
        return None  # feet too close along the pelvis' left axis (a falling robot: none)
    w = lean_weights(offset_m, half_width)
    feet = np.array([X.translation() for X in X_feet0])
    both = np.ones(2)
    t_back = max(t_start + t_in, t_hit_s + p.return_after_hit_s)
    keys = [(t_start, feet, both, -1), (t_start + p.hold_s, feet, both, -1),
            (t_start + t_in, feet, w, -1), (t_back, feet, w, -1),
            (t_back + p.return_shift_s, feet, both, -1),
            (t_back + p.return_shift_s + p.hold_s, feet, both, -1)]
    grid = dataclasses.replace(fw, shift_s=p.shift_s, hold_s=p.hold_s, crouch_m=p.crouch_m)
    plan = build_leg_plan(plant, ctx, handles, keys, (), X_WP0, X_feet0, q_legs0, grid, t_hit_s,
                          t_back, kind="lean")  # fmt: skip
    if plan is None:  # com_model "zmp" found no CoM path inside the feet in the time
        return None
    return dataclasses.replace(plan, events={**plan.events, "offset_m": float(offset_m)})


def lean_moved(plan: LegPlan, offset_m: float) -> bool:
    """Whether a lean of ``offset_m`` (0.0: none) differs from ``plan``'s: the other way, none,
    or more than ``LEAN_REPLAN_M`` farther or nearer."""
    d0 = float(plan.events["offset_m"])
    return offset_m * d0 <= 0.0 or abs(offset_m - d0) > LEAN_REPLAN_M


def body_shift_W(plan: LegPlan, t_from_s: float, t_to_s: float) -> np.ndarray:
    """The planned CoM's move (W, m) from ``t_from_s`` to ``t_to_s`` (both clamped to the plan):
    the body displacement still to come, which the striker's arm plan on the measured body
    must make up."""
    return plan.com_p_W[plan.index(t_to_s)] - plan.com_p_W[plan.index(t_from_s)]


def step_or_lean(plant, ctx, handles, t_s: float, t_hit_s: float, p_hit_W,
                 step: FootworkParams | None, lean: LeanParams | None,
                 grid: FootworkParams) -> tuple[LegPlan | None, np.ndarray]:  # fmt: skip
    """(plan, the body's planned move at the hit W m) for a standing hit at ``p_hit_W`` at
    ``t_hit_s``, planned at ``t_s`` from the robot in ``ctx`` (a scratch plant context): a side
    step when ``step`` (footwork on) wants one and there is time for it, else a lean when
    ``lean`` (leans on) wants one and there is time (``grid``: the plan grid); (None, zeros)
    otherwise."""
    y_B, y_W = lateral_offset(plant, ctx, handles, p_hit_W)
    if step is not None:
        d = side_step_offset(y_B, step)
        plan = plan_side_step(plant, ctx, handles, t_s, d, t_hit_s, step) if d else None
        if plan is not None:
            return plan, d * y_W
    if lean is not None:
        d = lean_offset(y_B, lean)
        plan = plan_lean(plant, ctx, handles, t_s, d, t_hit_s, lean, grid) if d else None
        if plan is not None:
            return plan, body_shift_W(plan, t_s, t_hit_s)
    return None, np.zeros(3)
