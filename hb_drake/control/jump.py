"""Jump returns: a vertical jump timed so that the body is at its apex at the hit.

The rise is rise = z - ``standing_reach_m`` for a crossing at height z, clipped to
[``min_rise_m``, ``max_rise_m``] (both 0.2 m in the YAML's legwork.jump: every jump is the same;
the torque-limited bound of ``hb_drake.verification.jump_apex`` is ~0.42 m). On the legwork bench
at 1x gains the CoM rises 0.10-0.16 m of the planned 0.17 over standing and the pelvis
``realized_rise_fraction`` (0.7) of it: that is the rise the striker plans its arm for. A
take-off speed v = sqrt(2 g rise) puts the apex v / g after take-off, and the plan is timed
backwards from the apex = the hit time:

  crouch   the CoM down by ``crouch_m`` over ``crouch_s`` (quintic, at rest at both ends);
  push     a constant upward CoM acceleration a = v^2 / (2 stroke) over the stroke from the
           crouch to the take-off height (the standing height + ``extension_m``, -0.03 m: the
           push ends before the knee straightens), lasting v / a;
  flight   ballistic; the legs unfold into the landing posture (the standing legs, the CoM
           ``land_crouch_m`` below standing, the feet ``land_feet_forward_m`` ahead of their
           take-off place); both feet unplanted; with ``land_reactive`` the feet are re-aimed
           every command tick (``jump_landing.landing_foot_targets``);
  landing  from touch-down (the take-off height, falling at v) a quintic to the standing height
           less ``absorb_m`` at rest over ``absorb_s``, then back up to standing over
           ``recover_s``; the support follows the feet's measured height (they land when they
           land, not when planned).

The CoM reference (p, v, a) drives the balance QP through the crouch and the push (its a is
the push's feedforward), with the QP's angular terms set by ``push_*`` (the centroidal angular
momentum held at zero, the pelvis free) and from take-off on by ``land_*`` (the pelvis upright);
from take-off on the support follows the feet (after ``unplant_s``). The leg joint targets come
from the leg IK (``legs_for_com``): up to take-off the CoM at its planned height and the feet
flat on the floor; then the landing posture, held through flight and landing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from scipy.interpolate import CubicSpline

from hb_drake.control.leg_plan import LegPlan, feet_heading_rad, foot_poses, leg_ik, smoothstep
from hb_drake.physics.drag import GRAVITY_C_MPS2

GRAVITY_MPS2 = -float(GRAVITY_C_MPS2[2])  # its magnitude, m/s^2
AUTO_SUPPORT = -1.0  # a support weight meaning "planted when the foot is on the floor"


@dataclass(frozen=True)
class JumpParams:
    """When and how to jump (SI units)."""

    band_m: tuple[float, float] = (1.95, 2.3)
    standing_reach_m: float = 2.0
    min_rise_m: float = 0.2
    max_rise_m: float = 0.2
    crouch_m: float = 0.16  # the deepest the leg IK holds with the feet flat (0.18: 3 cm off)
    crouch_s: float = 0.4
    # The pelvis leans forward by this much at the bottom of the crouch and comes upright at
    # take-off: the legs' unfolding carries centroidal angular momentum (nose-down, ~5 kg m^2/s
    # at 1.7 m/s with the pelvis held upright), and the torso's backward turn cancels it, so the
    # body does not pitch over in flight.
    crouch_lean_rad: float = 0.0
    retract_s: float = 0.15  # the legs fold from take-off into the landing posture this fast
    # The landing posture: the CoM this far below standing (0.04 m in the rally: the feet met
    # the floor with the CoM ~0.1 m low and the pelvis dropped below the fall height), the feet
    # this far ahead of their take-off place.
    land_crouch_m: float = 0.0
    land_feet_forward_m: float = 0.0
    # The take-off height above standing (negative: below). The G1's standing knee (0.3 rad) is
    # nearly straight; a push that ends there drives the knee through its last 0.2 rad, where
    # the balance QP's planted-leg Jacobian is near singular: it asked the hips for 84 N m, the
    # pelvis swung back 0.4 rad in 15 ms and the body left the floor with 2.5-2.9 kg m^2/s of
    # nose-down momentum (0.15-0.25 m hops fell on landing). Taking off 3 cm below standing
    # leaves 0.2-1.5 kg m^2/s (legwork bench, 1x gains).
    extension_m: float = -0.03
    absorb_m: float = 0.12
    absorb_s: float = 0.3
    recover_s: float = 0.6
    unplant_s: float = 0.05  # after take-off the feet count as unplanted this long
    # The balance QP's angular terms (Ldot_des = -k_ang L - I (kp_rot e_R + kd_rot w_pelvis)).
    # The push: the centroidal angular momentum regulated to zero, the pelvis free to turn (the
    # legs' unfolding turns it back); held upright instead, the push left 2-8 kg m^2/s of
    # nose-down momentum and the body landed pitched over. Flight and landing: the pelvis held
    # upright, stiffly, so the soles come down flat.
    push_k_ang_per_s: float = 20.0
    push_kp_rot_per_s2: float = 0.0
    push_kd_rot_per_s: float = 0.0
    land_k_ang_per_s: float = 5.0
    land_kp_rot_per_s2: float = 200.0
    land_kd_rot_per_s: float = 30.0
    # The share of the planned rise (extension_m + rise) the pelvis has at the apex, for the
    # striker's arm plan: on the legwork bench (1x gains) the push ends short of its take-off
    # speed, and the pelvis is 0.09-0.16 m up at the apex of the 0.17 m plan.
    realized_rise_fraction: float = 0.7
    # With land_reactive, in flight the leg IK puts the feet every command tick at their
    # planned landing poses in W (``jump_landing.landing_foot_targets``), hanging from the
    # measured pelvis, moved by land_follow_gain x the CoM's predicted touch-down offset and
    # land_capture_gain x its capture offset v sqrt(z/g). Without it the landing posture is held
    # in the pelvis frame, and the body's yaw in flight under the arm's swing (0.1-0.25 rad per
    # jump in the rally; 0.04-0.05 rad held in W) turns the stance it lands on. Following the
    # CoM (gain 1) fell in the rally (paper seed 0).
    land_reactive: bool = True
    land_follow_gain: float = 0.0
    land_capture_gain: float = 0.0  # at 1.0 on the bench each jump moved the feet 1-2 cm more
    # The in-flight landing IK keeps each knee bent at least this much. Holding the planned
    # feet under a body that turned in flight (0.4-0.5 rad of yaw after a missed aerial swing)
    # straightened a knee onto its limit, and the touch-down's impact on that straight leg
    # tipped the robot over (docs/benchmarks.md, "Falls and the QP's failed ticks").
    land_knee_min_rad: float = 0.25
    dt_s: float = 0.005
    ik_stride: int = 4


@dataclass(frozen=True)
class JumpTiming:
    """A jump's numbers: rise (m), take-off speed (m/s), push acceleration (m/s^2) and the
    absolute times of its phases (s)."""

    rise_m: float
    takeoff_speed_mps: float
    push_accel_mps2: float
    t_start_s: float
    t_push_s: float
    t_takeoff_s: float
    t_apex_s: float
    t_land_s: float
    t_end_s: float


def rise_m(z_cross_m: float, p: JumpParams) -> float:
    """The planned CoM rise (m) for a crossing at ``z_cross_m``."""
    return float(np.clip(z_cross_m - p.standing_reach_m, p.min_rise_m, p.max_rise_m))


def full_rise_crossing_m(p: JumpParams) -> float:
    """A crossing height whose planned rise is ``max_rise_m``: what a jump return (the
    striker's request) is planned for."""
    return p.standing_reach_m + p.max_rise_m


def striker_shift_m(z_cross_m: float, p: JumpParams) -> float:
    """How much lower than ``z_cross_m`` the striker is handed the crossing (m): the pelvis's
    expected rise at the apex."""
    return p.realized_rise_fraction * (p.extension_m + rise_m(z_cross_m, p))


def wants_jump(z_cross_m: float, p: JumpParams, z_swing_max_m: float = np.inf) -> bool:
    """A crossing in the band, and low enough that the striker swings at it from the risen body
    (``z_swing_max_m``: the highest crossing it plans a stroke for)."""
    return (p.band_m[0] <= z_cross_m <= p.band_m[1]
            and z_cross_m - striker_shift_m(z_cross_m, p) <= z_swing_max_m)  # fmt: skip


def jump_timing(z_cross_m: float, t_apex_s: float, p: JumpParams) -> JumpTiming:
    """The timing of a jump whose apex is at ``t_apex_s`` for a crossing at ``z_cross_m``."""
    rise = rise_m(z_cross_m, p)
    v = float(np.sqrt(2 * GRAVITY_MPS2 * rise))
    stroke = p.crouch_m + p.extension_m
    a = v * v / (2 * stroke)
    t_to = t_apex_s - v / GRAVITY_MPS2
    t_push = t_to - v / a
    t0 = t_push - p.crouch_s
    t_land = t_apex_s + v / GRAVITY_MPS2
    return JumpTiming(rise, v, a, t0, t_push, t_to, t_apex_s, t_land,
                      t_land + p.absorb_s + p.recover_s)  # fmt: skip


def _quintic(t, T, x0, v0, x1):
    """Quintic from (x0, v0, a=0) to (x1, 0, 0) over T, at times t in [0, T]: (x, v, a)."""
    # Coefficients of x(t) = sum c_k t^k with the six boundary conditions.
    A = np.array([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
                  [1, T, T**2, T**3, T**4, T**5], [0, 1, 2 * T, 3 * T**2, 4 * T**3, 5 * T**4],
                  [0, 0, 2, 6 * T, 12 * T**2, 20 * T**3]], float)  # fmt: skip
    c = np.linalg.solve(A, [x0, v0, 0.0, x1, 0.0, 0.0])
    x = sum(c[k] * t**k for k in range(6))
    v = sum(k * c[k] * t ** (k - 1) for k in range(1, 6))
    a = sum(k * (k - 1) * c[k] * t ** (k - 2) for k in range(2, 6))
    return x, v, a


def com_height_profile(ts: np.ndarray, z0: float, tm: JumpTiming, p: JumpParams):
    """(z, v, a) (N,) of the planned CoM height at times ``ts`` and the support flag (N,):
    1 = both planted, 0 = flight, AUTO_SUPPORT = landing (planted when on the floor)."""
    z, v, a = np.full(len(ts), z0), np.zeros(len(ts)), np.zeros(len(ts))
    sup = np.ones(len(ts))
    z_cr, z_to = z0 - p.crouch_m, z0 + p.extension_m
    g, vt, acc = GRAVITY_MPS2, tm.takeoff_speed_mps, tm.push_accel_mps2
    for i, t in enumerate(ts):
        if t < tm.t_start_s:
            continue
        if t < tm.t_push_s:
            s = (t - tm.t_start_s) / p.crouch_s
            y, dy, ddy = smoothstep(np.array([s]))
            z[i] = z0 - p.crouch_m * y[0]
            v[i] = -p.crouch_m * dy[0] / p.crouch_s
            a[i] = -p.crouch_m * ddy[0] / p.crouch_s**2
        elif t < tm.t_takeoff_s:
            tau = t - tm.t_push_s
            z[i], v[i], a[i] = z_cr + 0.5 * acc * tau**2, acc * tau, acc
        elif t < tm.t_land_s:
            tau = t - tm.t_takeoff_s
            z[i], v[i], a[i] = z_to + vt * tau - 0.5 * g * tau**2, vt - g * tau, -g
            sup[i] = 0.0 if tau < p.unplant_s else AUTO_SUPPORT
        elif t < tm.t_land_s + p.absorb_s:
            z[i], v[i], a[i] = _quintic(t - tm.t_land_s, p.absorb_s, z_to, -vt, z0 - p.absorb_m)
            sup[i] = AUTO_SUPPORT
        else:
            s = (t - tm.t_land_s - p.absorb_s) / p.recover_s
            y, dy, ddy = smoothstep(np.array([s]))
            z[i] = z0 - p.absorb_m * (1 - y[0])
            v[i] = p.absorb_m * dy[0] / p.recover_s
            a[i] = p.absorb_m * ddy[0] / p.recover_s**2
            sup[i] = AUTO_SUPPORT
    return z, v, a, sup


def pelvis_pitch_profile(ts: np.ndarray, z: np.ndarray, z0: float, tm: JumpTiming,
                         p: JumpParams) -> np.ndarray:  # fmt: skip
    """The pelvis pitch (N,) rad (+: leaning forward) along the CoM height path ``z``: the lean
    grows as the CoM goes below the take-off height, full at the crouch's bottom, zero from
    take-off on."""
    stroke = p.crouch_m + p.extension_m
    frac = np.clip((z0 + p.extension_m - np.asarray(z, float)) / stroke, 0.0, 1.0)
    return np.where(np.asarray(ts) < tm.t_takeoff_s, p.crouch_lean_rad * frac, 0.0)


def legs_for_com(plant, ctx, handles, model, X_WP0: RigidTransform, X_feet, c_W: np.ndarray,
                 q_seed_legs: np.ndarray, iterations: int = 4) -> tuple[np.ndarray, float]:
    """Leg joints (12,) putting the robot's CoM at ``c_W`` (m, W) with the feet at ``X_feet``
    and the pelvis at ``X_WP0``'s orientation: the pelvis is moved by the CoM's remaining error
    and the leg IK solved again (the CoM moves less than the pelvis: the legs fold under it).
    ``ctx`` is a scratch context; it ends at the answer. Returns (q_legs, worst residual: the
    feet's IK residual or the CoM's error, m)."""
    q_idx = handles.joint_position_indices(plant)
    p_P = np.array(X_WP0.translation(), float)
    best = (np.asarray(q_seed_legs, float), np.inf)
    q_legs = best[0]
    for _ in range(iterations):
        q_legs, res = leg_ik(plant, ctx, handles, RigidTransform(X_WP0.rotation(), p_P), X_feet,
                             q_legs)  # fmt: skip
        q = plant.GetPositions(ctx)
        q[q_idx[:12]] = q_legs
        plant.SetPositions(ctx, q)
        e = np.asarray(c_W, float) - model.com_state(ctx)[0]
        err = max(res, float(np.abs(e).max()))
        if err < best[1]:
            best = (q_legs, err)
        # Out of the legs' reach (a straight knee): keep the best posture found, not a worse.
        if err < 1e-4 or res > 1e-3:
            break
        p_P = p_P + e
    q = plant.GetPositions(ctx)
    q[q_idx[:12]] = best[0]
    plant.SetPositions(ctx, q)
    return best[0].copy(), best[1]


def plan_jump(plant, ctx, handles, z_cross_m: float, t_apex_s: float, p: JumpParams,
              t_now_s: float) -> LegPlan | None:  # fmt: skip
    """The jump plan from the standing robot in ``ctx`` (a scratch plant context, its positions
    overwritten by the IK), None if there is no time for it (the crouch would start before
    ``t_now_s``)."""
    tm = jump_timing(z_cross_m, t_apex_s, p)
    if tm.t_start_s < t_now_s:
        return None
    from hb_drake.control.balance_model import DrakeBalanceModel

    model = DrakeBalanceModel(plant, handles)
    c0 = model.com_state(ctx)[0]
    X_feet0 = foot_poses(plant, ctx, handles)
    # The pelvis upright at the feet's mean heading: the orientation the balance QP holds it
    # at (DrakeBalanceModel.pelvis_rotation_error), so the legs' PD and the QP agree.
    R_WP0 = RotationMatrix(RollPitchYaw(0.0, 0.0, feet_heading_rad(X_feet0)))
    X_WP0 = RigidTransform(R_WP0,
                           plant.EvalBodyPoseInWorld(ctx, handles.pelvis).translation())
    # The landing posture reaches the feet forward of their take-off place (along the heading):
    # the body's turn and drift in flight carry them back.
    fwd = R_WP0.matrix()[:, 0] * p.land_feet_forward_m
    X_feet_land = [RigidTransform(X.rotation(), X.translation() + fwd) for X in X_feet0]
    q_idx = handles.joint_position_indices(plant)
    q_seed = plant.GetPositions(ctx)[q_idx[:12]].copy()
    q_legs0 = q_seed.copy()
    ts = np.arange(tm.t_start_s, tm.t_end_s + 0.5 * p.dt_s, p.dt_s)
    z, vz, az, sup = com_height_profile(ts, c0[2], tm, p)
    pitch = pelvis_pitch_profile(ts, z, c0[2], tm, p)
    fold = smoothstep((ts - tm.t_takeoff_s) / p.retract_s)[0]
    z_legs = np.where(ts < tm.t_takeoff_s, z, c0[2] + p.extension_m
                      - (p.extension_m + p.land_crouch_m) * fold)  # fmt: skip
    dz_to = p.extension_m
    idx = np.unique(np.r_[np.arange(0, len(ts), p.ik_stride), len(ts) - 1,
                          np.searchsorted(ts, tm.t_takeoff_s)])  # fmt: skip
    q_knots = []
    worst = 0.0
    for i in idx:
        # Up to take-off: the CoM (not the pelvis: the legs' own mass moves with the knees) at
        # the planned height over its standing xy, the feet on the floor. After it the legs fold
        # smoothly into the landing posture (knees bent: a straight-kneed landing is singular)
        # and hold it through flight and landing: it must not depend on when touch-down comes.
        c_W = np.array([c0[0], c0[1], z_legs[i]])
        if ts[i] >= tm.t_takeoff_s and ts[idx[max(len(q_knots) - 1, 0)]] < tm.t_takeoff_s:
            q_seed = q_legs0  # fold from the standing legs, not the singular straight knee
        X_P = RigidTransform(R_WP0 @ RotationMatrix.MakeYRotation(pitch[i]), X_WP0.translation())
        X_feet = X_feet0 if ts[i] < tm.t_takeoff_s else X_feet_land
        q_seed, res = legs_for_com(plant, ctx, handles, model, X_P, X_feet, c_W, q_seed)
        worst = max(worst, res)
        q_knots.append(q_seed)
    # The last knot is the landing posture: the pelvis's height over the feet there.
    pelvis_over_feet = float(plant.EvalBodyPoseInWorld(ctx, handles.pelvis).translation()[2]
                             - X_feet_land[0].translation()[2])  # fmt: skip
    spline = CubicSpline(ts[idx], np.array(q_knots), axis=0, bc_type="clamped")
    n = len(ts)
    com = np.tile(c0, (n, 1))
    com[:, 2] = z
    vel, acc = np.zeros((n, 3)), np.zeros((n, 3))
    vel[:, 2], acc[:, 2] = vz, az
    support = np.repeat(sup[:, None], 2, axis=1)
    events = {"rise_m": tm.rise_m, "takeoff_speed_mps": tm.takeoff_speed_mps,
              "push_accel_mps2": tm.push_accel_mps2, "t_start_s": tm.t_start_s,
              "t_takeoff_s": tm.t_takeoff_s, "t_apex_s": tm.t_apex_s, "t_land_s": tm.t_land_s,
              "apex_com_z_m": float(c0[2] + dz_to + tm.rise_m), "ik_residual": worst}  # fmt: skip
    return LegPlan(kind="jump", t_s=ts, q_legs=spline(ts), v_legs=spline(ts, 1), support=support,
                   com_p_W=com, com_v_W=vel, com_a_W=acc, t_contact_s=t_apex_s,
                   events=events, pelvis_pitch_rad=pitch,
                   landing_X_WF=tuple(X_feet_land), landing_com_W=c0.copy(),
                   landing_pelvis_height_m=pelvis_over_feet)  # fmt: skip
