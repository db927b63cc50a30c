"""Footwork: side steps toward a crossing the standing robot cannot take well, and back.

When to step (:func:`side_step_offset`), with the crossing's lateral offset y_B from the
pelvis (robot frame B, +y left):
  - in front of the body centre (|y_B| < ``centre_band_m``): neither racket face reaches the
    wanted normal there, so the body moves away from it: left until a crossing right of
    ``split_y_m`` is at the forehand's lateral position (y_B = ``forehand_y_m``, right of the
    body), right until one at or left of it is at the backhand's (``backhand_y_m``);
  - out of the standing reach (|y_B| > ``reach_y_m``): the body moves toward it until it is at
    ``reach_y_m`` - ``reach_margin_m``.
The body offset is clipped at what ``max_moves`` steps reach with none longer than
``max_step_m``: ``max_step_m`` (both feet moved by it) with two, half of it with one.

How (:func:`plan_side_step`): one step (the lead foot, on the side of the move, by twice the
body offset, at most ``max_step_m``) or two (the lead foot, then the trailing foot, each by the
body offset), each foot move preceded by a weight shift onto the other foot, then a shift back
to the middle of the new stance; all of it timed to end ``settle_before_hit_s`` before the hit;
after the stroke (``return_after_hit_s``) the same moves in reverse back to the ready stance.
The support weights follow from the foot placements (see ``hb_drake.control.leg_plan``): their
weighted centroid of the planted feet is the planned ZMP, and the CoM path is the linear
inverted pendulum's response to it (``hb_drake.control.lipm``); the leg joint targets come
from the leg IK on the planned pelvis (upright, shifted with the CoM) and feet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from scipy.interpolate import CubicSpline

from hb_drake.control.leg_plan import LegPlan, Step, foot_poses, left_axis_W, leg_ik, smoothstep
from hb_drake.control.lipm import lipm_com_path
from hb_drake.control.zmp_com_plan import com_path_in_support, support_polygon
from hb_drake.models.drake_plant import foot_contact_points_F


@dataclass(frozen=True)
class FootworkParams:
    """When and how to step (SI units)."""

    centre_band_m: float = 0.15
    forehand_y_m: float = -0.35
    backhand_y_m: float = 0.35
    split_y_m: float = 1.0  # centre crossings right of it step toward the forehand (1.0: all)
    reach_y_m: float = 0.6
    reach_margin_m: float = 0.1
    max_step_m: float = 0.1
    max_moves: int = 1  # foot moves per side step: 1 (the lead foot only) or 2
    shift_s: float = 0.25
    swing_s: float = 0.3
    clearance_m: float = 0.05
    crouch_m: float = 0.07  # pelvis and CoM lowered while stepping: bent knees reach wider
    light_weight: float = 0.05  # the unloading foot's weight at the end of a shift
    settle_before_hit_s: float = 0.1
    return_after_hit_s: float = 0.2
    dt_s: float = 0.01
    ik_stride: int = 5  # leg IK every ik_stride grid times (0.05 s), splined between
    # "lipm": the CoM is the inverted pendulum's response to the support path as its ZMP
    # (hb_drake.control.lipm); "zmp": the pendulum's CoM from rest to rest whose ZMP stays in
    # the support polygons, a QP (hb_drake.control.zmp_com_plan; no move where it has none);
    # "static": the CoM walks the support path itself (the weight shift then asks for a centre
    # of pressure outside the feet wherever the path accelerates)
    com_model: str = "zmp"
    zmp_margin_m: float = 0.01  # "zmp": the polygons' edges moved inward by this much
    # Support held still before the first shift and after the last one: the pendulum's CoM
    # starts moving before its ZMP does and arrives after it (its time constant is ~0.27 s)
    hold_s: float = 0.05
    swing_reach_fraction: float = 0.7  # the swing foot is over its placement by this share


COM_MODELS = ("lipm", "zmp", "static")


def side_step_offset(y_B_m: float, p: FootworkParams) -> float:
    """The body's lateral move (m, +y_B left) for a crossing at lateral offset ``y_B_m``."""
    if abs(y_B_m) < p.centre_band_m:
        d = y_B_m - (p.forehand_y_m if y_B_m < p.split_y_m else p.backhand_y_m)
    elif abs(y_B_m) > p.reach_y_m:
        d = y_B_m - np.sign(y_B_m) * (p.reach_y_m - p.reach_margin_m)
    else:
        return 0.0
    if p.max_moves not in (1, 2):
        raise ValueError(f"footwork max_moves must be 1 or 2, got {p.max_moves}")
    d_max = p.max_step_m if p.max_moves == 2 else 0.5 * p.max_step_m
    return float(np.clip(d, -d_max, d_max))


def step_moves(offset_m: float, p: FootworkParams) -> list[tuple[int, float]]:
    """[(foot 0 left | 1 right, lateral move m)] for a body move ``offset_m`` (+ = left,
    |offset_m| <= ``max_step_m``, as :func:`side_step_offset` clips it): one move of twice the
    offset, or the lead foot by up to 4/3 of it and the trailing foot by the rest, each at most
    ``max_step_m``; the trailing foot never moves farther than the lead, so the feet never
    cross and the stance only widens."""
    if abs(offset_m) > p.max_step_m + 1e-12:
        raise ValueError(f"a body move of {offset_m:+.3f} m needs steps longer than "
                         f"max_step_m = {p.max_step_m} m")  # fmt: skip
    if offset_m == 0.0:
        return []
    lead, trail = (0, 1) if offset_m > 0 else (1, 0)
    if abs(2 * offset_m) <= p.max_step_m:
        return [(lead, 2 * offset_m)]
    s = float(np.sign(offset_m))
    first = min(abs(offset_m) * 4 / 3, p.max_step_m)
    return [(lead, s * first), (trail, 2 * offset_m - s * first)]


def moves_duration_s(n_moves: int, p: FootworkParams) -> float:
    """Time for n foot moves: a shift and a swing each, the final shift to the middle, and the
    holds before and after."""
    return n_moves * (p.shift_s + p.swing_s) + p.shift_s + 2.0 * p.hold_s if n_moves else 0.0


def upright_pelvis(X_WP: RigidTransform) -> RigidTransform:
    """The pelvis pose with its roll and pitch removed (its heading kept): the orientation the
    balance QP holds the pelvis at (``DrakeBalanceModel.pelvis_rotation_error``), so the leg
    joints planned for it put the feet where planned on the body the QP holds."""
    x = X_WP.rotation().matrix()[:, 0]
    return RigidTransform(RotationMatrix.MakeZRotation(float(np.arctan2(x[1], x[0]))),
                          X_WP.translation())


def plan_start(plant, ctx, handles) -> tuple:
    """(X_WP0 upright pelvis, X_feet0 (left, right), q_legs0 (12,) rad, y_W the pelvis' unit
    horizontal left axis): where a leg plan from the robot in ``ctx`` starts."""
    X_WP0 = upright_pelvis(plant.EvalBodyPoseInWorld(ctx, handles.pelvis))
    X_feet0 = foot_poses(plant, ctx, handles)
    q_idx = handles.joint_position_indices(plant)
    q_legs0 = plant.GetPositions(ctx)[q_idx[:12]].copy()
    return X_WP0, X_feet0, q_legs0, left_axis_W(X_WP0)


def sole_centroid_F(body_name: str) -> np.ndarray:
    """The centroid (3,) of a foot body's sole contact points, in that body's frame (m)."""
    return foot_contact_points_F()[body_name].mean(axis=0)


def plan_side_step(plant, ctx, handles, t0_s: float, offset_m: float, t_hit_s: float,
                   p: FootworkParams, with_return: bool = True) -> LegPlan | None:  # fmt: skip
    """The footwork plan moving the body ``offset_m`` sideways (robot +y, + = left) from the
    robot's state in ``ctx`` (a scratch plant context: its positions are used and then
    overwritten by the IK), starting at ``t0_s`` and set ``settle_before_hit_s`` before
    ``t_hit_s``; with the return to this stance ``return_after_hit_s`` after the hit.
    None when there is no move or no time for it (with ``com_model`` "zmp": no CoM path that
    keeps the ZMP inside the feet in that time)."""
    if p.com_model not in COM_MODELS:
        raise ValueError(f"footwork com_model must be one of {COM_MODELS}, got {p.com_model!r}")
    moves = step_moves(offset_m, p)
    if not moves:
        return None
    t_out = moves_duration_s(len(moves), p)
    t_start = max(t0_s, t_hit_s - p.settle_before_hit_s - t_out)
    if t_start + t_out > t_hit_s - p.settle_before_hit_s + 1e-9:
        return None
    X_WP0, X_feet0, q_legs0, y_W = plan_start(plant, ctx, handles)
    # Keyframes: (time, foot positions (2, 3), weights (2), swing foot or -1).
    feet = np.array([X.translation() for X in X_feet0])
    keys = [(t_start, feet.copy(), np.ones(2), -1)]
    t = t_start
    steps = []

    def add_moves(seq, t, feet):
        t += p.hold_s
        keys.append((t, feet.copy(), np.ones(2), -1))
        for foot, dy in seq:
            w = np.ones(2)
            w[foot] = p.light_weight
            t += p.shift_s
            keys.append((t, feet.copy(), w, -1))
            new = feet.copy()
            new[foot] += dy * y_W
            steps.append(Step(foot, t, t + p.swing_s, feet[foot].copy(), new[foot].copy()))
            t += p.swing_s
            keys.append((t, new.copy(), w, foot))
            feet = new
        t += p.shift_s
        keys.append((t, feet.copy(), np.ones(2), -1))
        t += p.hold_s
        keys.append((t, feet.copy(), np.ones(2), -1))
        return t, feet

    t, feet = add_moves(moves, t, feet)
    t_back = None
    if with_return:
        t_back = max(t, t_hit_s + p.return_after_hit_s)
        keys.append((t_back, feet.copy(), np.ones(2), -1))
        back = [(f, -dy) for f, dy in reversed(moves)]
        # The reverse order is lead-last; for the return the trailing foot (now the lead).
        t, feet = add_moves(back, t_back, feet)
    return build_leg_plan(plant, ctx, handles, keys, steps, X_WP0, X_feet0, q_legs0, p, t_hit_s,
                          t_back)  # fmt: skip


def build_leg_plan(plant, ctx, handles, keys, steps, X_WP0, X_feet0, q_legs0, p, t_hit_s,
                   t_back, kind: str = "step") -> LegPlan | None:  # fmt: skip
    """The LegPlan through keyframes ``keys``: (time s, foot positions (2, 3) W, support weights
    (2), the swinging foot or -1[, the feet's yaw (2, rad) about W z from ``X_feet0``'s]). Between
    keys the feet and weights follow a smoothstep (a swinging foot over its placement by
    ``swing_reach_fraction`` of the swing, lifted by ``clearance_m``), the CoM the support path
    (as the pendulum's ZMP with ``com_model`` "lipm"; with "zmp" the pendulum's CoM whose ZMP
    stays inside the planted feet, None when there is none), the legs the IK on the pelvis
    moved with the CoM."""
    cents = [sole_centroid_F(b.name()) for b in handles.feet]
    R0 = [X.rotation() for X in X_feet0]

    def yaws(key):
        return np.asarray(key[4], float) if len(key) > 4 else np.zeros(2)

    def rotations(dyaw):
        return [RotationMatrix.MakeZRotation(float(dyaw[j])) @ R0[j] for j in range(2)]

    def centroid_xy(feet, w, R):
        c = [feet[i] + R[i].matrix() @ cents[i] for i in range(2)]
        return (w[0] * c[0][:2] + w[1] * c[1][:2]) / (w[0] + w[1])

    c0 = plant.CalcCenterOfMassPositionInWorld(ctx, [handles.model_instance])
    c0 = (c0 * _mass_with_shuttle(plant, handles) - handles.shuttle.default_mass()
          * plant.EvalBodyPoseInWorld(ctx, handles.shuttle).translation()) / _mass(plant, handles)
    ts = np.arange(keys[0][0], keys[-1][0] + 0.5 * p.dt_s, p.dt_s)
    n = len(ts)
    support = np.ones((n, 2))
    com = np.tile(c0, (n, 1))
    feet_W = []  # the feet's poses per grid time
    q_seed = q_legs0
    cxy0 = centroid_xy(keys[0][1], keys[0][2], rotations(yaws(keys[0])))
    t_keys = [kk[0] for kk in keys]
    for i, t in enumerate(ts):
        k = max(0, min(len(keys) - 2, int(np.searchsorted(t_keys, t, "right")) - 1))
        (ta, fa, wa, _), (tb, fb, wb, swing) = keys[k][:4], keys[k + 1][:4]
        ya, yb = yaws(keys[k]), yaws(keys[k + 1])
        s = (t - ta) / max(tb - ta, 1e-9)
        y = smoothstep(np.array([s]))[0][0]
        w = wa + (wb - wa) * y
        feet = fa + (fb - fa) * y
        dyaw = ya + (yb - ya) * y
        if swing >= 0:
            support[i] = w
            support[i, swing] = 0.0
            # Over the floor by swing_reach_fraction of the swing, then straight down: a foot
            # that lags its path still lands at the placement, not short of it.
            y_f = smoothstep(np.array([s / p.swing_reach_fraction]))[0][0]
            feet[swing] = fa[swing] + (fb[swing] - fa[swing]) * y_f
            dyaw[swing] = ya[swing] + (yb[swing] - ya[swing]) * y_f
            feet[swing, 2] = fa[swing, 2] + p.clearance_m * 4 * s * (1 - s)
        else:
            support[i] = w
        R = rotations(dyaw)
        com[i, :2] = c0[:2] + centroid_xy(feet, np.maximum(w, 1e-6), R) - cxy0
        # Down over the first shift, up over the last one.
        down = min(smoothstep(np.array([(t - ts[0]) / p.shift_s]))[0][0],
                   smoothstep(np.array([(ts[-1] - t) / p.shift_s]))[0][0])  # fmt: skip
        com[i, 2] = c0[2] - p.crouch_m * down
        feet_W.append([RigidTransform(R[j], feet[j]) for j in range(2)])
    if p.com_model == "zmp":  # the CoM whose ZMP stays in the support polygons, rest to rest
        polygons = [support_polygon(feet_W[i], support[i], handles, p.zmp_margin_m)
                    for i in range(n)]  # fmt: skip
        planned = com_path_in_support(com[:, :2], polygons, p.dt_s, float(c0[2]) - p.crouch_m,
                                      c0[:2], com[-1, :2])  # fmt: skip
        if planned is None:
            return None
        com[:, :2] = planned[0]
    elif p.com_model == "lipm":  # the support path is the ZMP; the CoM is the pendulum's
        end_xy = com[-1, :2].copy()  # where the support path ends
        path = lipm_com_path(com[:, :2], p.dt_s, float(c0[2]) - p.crouch_m)
        # The pendulum's CoM moves before its ZMP does and arrives after it, so the path is off
        # the measured CoM at the start (~2 cm for a weight shift onto one foot) and off the
        # support's centre at the end: blended in from the CoM at rest over the first hold and
        # shift, and out to the centre at rest over the last, so the leg targets do not jump.
        blend_s = p.hold_s + p.shift_s
        w0 = smoothstep((ts - ts[0]) / blend_s)[0][:, None]
        w1 = smoothstep((ts[-1] - ts) / blend_s)[0][:, None]
        path = c0[:2] + w0 * (path - c0[:2])
        com[:, :2] = end_xy + w1 * (path - end_xy)
    # (pelvis, feet) IK targets: the pelvis upright, moved with the CoM.
    knots = [(RigidTransform(X_WP0.rotation(), X_WP0.translation() + (com[i] - c0)), F)
             for i, F in enumerate(feet_W)]  # fmt: skip
    # Leg IK on every ik_stride-th grid time (and the last), a cubic spline in between.
    idx = np.unique(np.r_[np.arange(0, n, p.ik_stride), n - 1])
    q_knots, worst_ik = [], 0.0
    for i in idx:
        q_seed, res = leg_ik(plant, ctx, handles, knots[i][0], knots[i][1], q_seed)
        worst_ik = max(worst_ik, res)
        q_knots.append(q_seed)
    spline = CubicSpline(ts[idx], np.array(q_knots), axis=0, bc_type="clamped")
    q_legs = spline(ts)
    v = np.gradient(com, ts, axis=0)
    a = np.gradient(v, ts, axis=0)
    events = {"ik_residual": worst_ik}
    if t_back is not None:
        events["t_back_s"] = t_back
    return LegPlan(kind=kind, t_s=ts, q_legs=q_legs, v_legs=spline(ts, 1),
                   support=support, com_p_W=com, com_v_W=v, com_a_W=a, t_contact_s=t_hit_s,
                   steps=tuple(steps), events=events)  # fmt: skip


def _mass_with_shuttle(plant, handles) -> float:
    return float(plant.CalcTotalMass(plant.CreateDefaultContext(), [handles.model_instance]))


def _mass(plant, handles) -> float:
    return _mass_with_shuttle(plant, handles) - float(handles.shuttle.default_mass())
