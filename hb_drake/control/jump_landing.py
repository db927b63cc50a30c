"""A jump's landing in flight: when the body comes down and where its feet should meet the floor
(pure functions of the CoM state; ``Legwork`` re-aims the feet with them when
``JumpParams.land_reactive`` is on)."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform

from hb_drake.control.jump import GRAVITY_MPS2
from hb_drake.control.leg_plan import leg_ik


def touchdown_time_s(c_z_m: float, v_z_mps: float, z_touch_m: float) -> float:
    """Time (s, >= 0) until a ballistic CoM at height ``c_z_m`` rising at ``v_z_mps`` comes down
    through ``z_touch_m`` (0 when it is below and falling)."""
    disc = v_z_mps**2 + 2.0 * GRAVITY_MPS2 * (c_z_m - z_touch_m)
    if disc < 0.0:
        return 0.0  # below that height and not rising back to it
    return max(float((v_z_mps + np.sqrt(disc)) / GRAVITY_MPS2), 0.0)


def landing_foot_targets(c_W: np.ndarray, v_W: np.ndarray, X_WF_planned, c_planned_W: np.ndarray,
                         z_touch_m: float, capture_gain: float, follow_gain: float = 1.0,
                         feet_z_m: float | None = None) -> list[RigidTransform]:  # fmt: skip
    """Where the feet should come down (W poses, left and right) for a body in flight with its
    CoM at ``c_W`` moving at ``v_W``: the planned landing poses ``X_WF_planned`` (made around
    the CoM ``c_planned_W``) moved by ``follow_gain`` times the CoM's predicted touch-down
    point's offset from ``c_planned_W`` (the flight to the CoM height ``z_touch_m``) plus
    ``capture_gain`` times its capture offset v_xy sqrt(z / g), the point where the linear
    inverted pendulum comes to rest (the landing stops the drift instead of tipping with it);
    both gains 0: the planned poses, held in the world however the body turns in flight.
    ``feet_z_m``: the feet's height while the body is still above its touch-down height (the
    landing posture hanging from the pelvis), never below the planned poses'."""
    c, v = np.asarray(c_W, float), np.asarray(v_W, float)
    T = touchdown_time_s(c[2], v[2], z_touch_m)
    shift = follow_gain * (c[:2] + v[:2] * T - np.asarray(c_planned_W, float)[:2])
    shift += capture_gain * v[:2] * np.sqrt(max(z_touch_m, 0.0) / GRAVITY_MPS2)
    out = []
    for X in X_WF_planned:
        p = np.array(X.translation(), float)
        p[:2] += shift
        if feet_z_m is not None:
            p[2] = max(p[2], float(feet_z_m))
        out.append(RigidTransform(X.rotation(), p))
    return out


def landing_leg_joints(plant, ctx, handles, model, plan, jp, q_seed_legs) -> np.ndarray:
    """Leg joints (12,) that put the feet where the flying body in ``ctx`` (a scratch context at
    the measured state; its positions end at the IK's) should land (:func:`landing_foot_targets`
    for the jump ``plan`` with ``jp``'s gains), on the measured pelvis pose; ``model`` a
    ``DrakeBalanceModel`` for the CoM."""
    c, v, _ = model.com_state(ctx)
    X_WP = plant.EvalBodyPoseInWorld(ctx, handles.pelvis)
    # Heights from the pelvis, not the CoM (the arm's swing moves the CoM in the body): the
    # landing posture hangs from it until the feet reach the floor.
    hang = float(X_WP.translation()[2]) - plan.landing_pelvis_height_m
    z_floor = float(plan.landing_X_WF[0].translation()[2])
    z_touch = float(c[2]) - (hang - z_floor)
    targets = landing_foot_targets(c, v, plan.landing_X_WF, plan.landing_com_W, z_touch,
                                   jp.land_capture_gain, jp.land_follow_gain,
                                   feet_z_m=hang)  # fmt: skip
    q_legs, _ = leg_ik(plant, ctx, handles, X_WP, targets, np.asarray(q_seed_legs, float),
                       knee_min_rad=jp.land_knee_min_rad)  # fmt: skip
    return q_legs
