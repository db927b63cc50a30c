"""The parity scenarios, each run in Drake and MuJoCo from the same initial state
with the same joint-target sequence; each returns its measured figures.

Gains: every scenario runs the robot under the striker's stance gains (``config.striker``, via
``hb_drake.control.stance_gains``), the gains the Drake runtime stands with, applied identically
in both engines. The table's own 10 Hz gains leave the ankles below the gravity stiffness m g h
and a PD-only stance falls within ~1-2 s in both engines; two falling robots diverge chaotically
and say nothing about the engines, so the stance/swing comparison uses the stance gains.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from hb_drake.control.stance_gains import stance_gains
from hb_drake.models import FOOT_BODY_NAMES, JOINT_NAMES, robot_table
from hb_drake.models.state_mapping import StateMap
from hb_drake.physics.flight import law_flight
from hb_drake.physics.impact import impact_velocity
from rigs.parity.engines import (
    MujocoRig, build_drake, drake_home_state, drake_simulator, set_drake_shuttle, sole_centre_F,
)  # fmt: skip

BASE_XY_M = (-2.5, 0.0)


def _pair(config, gains: str = "stance", **kw):
    """(DrakeRig, MujocoRig, StateMap) with the stance gains (or the table's, ``gains="table"``)
    and the same home initial state."""
    kp, kd = stance_gains(config.striker) if gains == "stance" else (None, None)
    feedforward = kw.pop("feedforward", None)  # Drake: the actuation input
    mj_targets = kw.pop("mj_targets", None)  # MuJoCo: its control (feedforward folded in)
    dk = build_drake(config, kp=kp, kd=kd, feedforward=feedforward, **kw)
    if mj_targets is not None:
        kw["targets"] = mj_targets
    mj = MujocoRig(config, kp=kp, kd=kd, **kw)
    smap = StateMap.build(mj.model, dk.plant, dk.handles.model_instance)
    drake_home_state(dk, BASE_XY_M)
    return dk, mj, smap


def _sync(dk, mj, smap) -> None:
    mj.set_state_from_drake(smap, dk.plant.GetPositionsAndVelocities(dk.plant_context),
                            dk.plant.num_positions())  # fmt: skip


def _step_until_hit(dk, mj, sim, step_indices, dt_s: float):
    """Step both engines over ``step_indices``; return each engine's shuttle velocity (m/s,
    world) right after its first racket hit, None for an engine that saw none. Drake's
    RacketImpact publishes a hit up to one prediction window after its step, so its velocity is
    taken from the per-step history at the end of the step holding the hit time ``t_s``."""
    v_dk = v_mj = None
    history = {}
    for i in step_indices:
        sim.AdvanceTo(i * dt_s)
        history[i] = dk.plant.EvalBodySpatialVelocityInWorld(
            dk.plant_context, dk.handles.shuttle).translational().copy()
        n_mj = len(mj.hits)
        mj.step()
        if v_dk is None and dk.hit().count >= 1:
            v_dk = history.get(int(np.ceil(dk.hit().t_s / dt_s - 1e-9)))
        if v_mj is None and len(mj.hits) > n_mj:
            v_mj = mj.shuttle_p_v()[1]
    return v_dk, v_mj


def _angle_deg(a, b) -> float:
    c = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


# -- free flight -----------------------------------------------------------------------------
@dataclass(frozen=True)
class FlightResult:
    speed_mps: float
    k_per_m: float
    max_engine_gap_m: float      # max_t |p_drake - p_mujoco|
    max_drake_vs_law_m: float    # max_t |p_drake - p_law| (the step law, hb_drake.physics.flight)
    max_mujoco_vs_law_m: float
    v0_C_mps: np.ndarray = field(default_factory=lambda: np.zeros(3), repr=False)
    p_drake_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)
    p_mujoco_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)


def free_flight(config, speed_mps: float, k_per_m: float, duration_s: float = 1.5,
                p0_C_m=(-4.0, 2.0, 2.5), elevation_deg: float = 50.0) -> FlightResult:  # fmt: skip
    """The shuttle launched away from the net (toward -x) at ``speed_mps``, ``elevation_deg``:
    both engines' paths (one sample per physics step, the launch first) and their distances
    from the step law."""
    e = np.radians(elevation_deg)
    v0 = speed_mps * np.array([-np.cos(e), 0.0, np.sin(e)])
    dt = config.sim.time_step_s
    p_ref, _ = law_flight(np.asarray(p0_C_m), v0, k_per_m, round(duration_s / dt), dt)
    if p_ref[:, 2].min() < 0.05:
        raise ValueError(f"flight at {speed_mps} m/s, k {k_per_m} reaches the floor in "
                         f"{duration_s} s: choose another launch")  # fmt: skip
    dk, mj, smap = _pair(config, drag_k_per_m=k_per_m)
    set_drake_shuttle(dk, p0_C_m, v0)
    _sync(dk, mj, smap)
    sim = drake_simulator(dk)
    n = len(p_ref) - 1
    p_dk, p_mj = np.empty((n + 1, 3)), np.empty((n + 1, 3))
    p_dk[0] = p_mj[0] = p0_C_m
    for i in range(1, n + 1):
        sim.AdvanceTo(i * dt)
        p_dk[i] = dk.plant.EvalBodyPoseInWorld(dk.plant_context, dk.handles.shuttle).translation()
        mj.step()
        p_mj[i] = mj.shuttle_p_v()[0]
    return FlightResult(
        speed_mps, k_per_m, float(np.linalg.norm(p_dk - p_mj, axis=1).max()),
        float(np.linalg.norm(p_dk - p_ref, axis=1).max()),
        float(np.linalg.norm(p_mj - p_ref, axis=1).max()), v0, p_dk, p_mj)  # fmt: skip


# -- impacts ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class ImpactResult:
    closing_speed_mps: float
    incidence_deg: float
    side: float
    hits_drake: int
    hits_mujoco: int
    v_out_drake: np.ndarray      # velocity after the hit step (m/s, world)
    v_out_mujoco: np.ndarray
    v_out_model: np.ndarray      # impact_velocity of the pre-impact state
    speed_gap_rel: float         # | |v_dk| - |v_mj| | / |v_model|
    direction_gap_deg: float
    speed_vs_model_rel: float    # worst engine
    direction_vs_model_deg: float


def impact(config, closing_speed_mps: float, incidence_deg: float, side: float = 1.0,
           drag_k_per_m: float = 0.2, steps: int = 6) -> ImpactResult:  # fmt: skip
    """A shuttle fired at the standing robot's racket face (the racket at rest) at
    ``closing_speed_mps``, ``incidence_deg`` from the face normal, on the forehand (side +1) or
    backhand (-1) face; it reaches the slab ~1.5 steps after the start."""
    dk, mj, smap = _pair(config, drag_k_per_m=drag_k_per_m)
    X_WR = dk.plant.EvalBodyPoseInWorld(dk.plant_context, dk.handles.racket)
    R, p_R = X_WR.rotation().matrix(), X_WR.translation()
    a = np.radians(incidence_deg)
    # Incoming direction in R: toward the face, tilted along the shaft (x_R) by the incidence.
    d_R = np.array([np.sin(a), 0.0, -side * np.cos(a)])
    v_W = closing_speed_mps * (R @ d_R)
    params = dk.impact.params
    slab = params.net_half_thickness_m + params.shuttle_radius_m
    p_contact = p_R + R @ np.array([0.02, -0.01, side * slab])
    p0 = p_contact - 1.5 * config.sim.time_step_s * v_W
    set_drake_shuttle(dk, p0, v_W)
    _sync(dk, mj, smap)
    sim = drake_simulator(dk)
    v_dk, v_mj = _step_until_hit(dk, mj, sim, range(1, steps + 1), config.sim.time_step_s)
    if v_dk is None or v_mj is None:
        raise RuntimeError(f"no hit at {closing_speed_mps} m/s, {incidence_deg} deg "
                           f"(drake {v_dk is not None}, mujoco {v_mj is not None})")  # fmt: skip
    v_model = impact_velocity(v_W, np.zeros(3), side * R[:, 2], params)
    s_model = np.linalg.norm(v_model)
    gaps = [abs(np.linalg.norm(v) - s_model) / s_model for v in (v_dk, v_mj)]
    angs = [_angle_deg(v, v_model) for v in (v_dk, v_mj)]
    return ImpactResult(
        closing_speed_mps, incidence_deg, side, int(dk.hit().count), len(mj.hits), v_dk, v_mj,
        v_model, abs(np.linalg.norm(v_dk) - np.linalg.norm(v_mj)) / s_model,
        _angle_deg(v_dk, v_mj), max(gaps), max(angs))  # fmt: skip


# -- stance + forehand swing -----------------------------------------------------------------
def forehand_targets(stance_s: float = 5.0):
    """The scripted forehand: home for ``stance_s``, then a 2 s right-arm + waist swing
    (wind-up, swing through the hitting zone, follow-through, back home), as a cubic
    shape-preserving trajectory of the 29 joint targets (the same function in both engines).

    Returns:
        (targets(t) -> (29,), PiecewisePolynomial, swing window (t0, t1)).
    """
    table = robot_table()
    lo, hi = table.joint_lower_rad(), table.joint_upper_rad()
    idx = {n: i for i, n in enumerate(JOINT_NAMES)}
    home = table.home_q_rad()
    # (time after stance, {joint: angle}) key poses; joints not named stay at home.
    keys = [
        (0.0, {}),
        (0.55, {"waist_yaw_joint": -0.35, "right_shoulder_pitch_joint": -0.6,
                "right_shoulder_roll_joint": -0.9, "right_shoulder_yaw_joint": 0.6,
                "right_elbow_joint": 1.0, "right_wrist_pitch_joint": 0.5}),
        (0.85, {"waist_yaw_joint": 0.25, "right_shoulder_pitch_joint": -0.4,
                "right_shoulder_roll_joint": -0.5, "right_shoulder_yaw_joint": -0.5,
                "right_elbow_joint": 0.5, "right_wrist_pitch_joint": -0.3}),
        (1.15, {"waist_yaw_joint": 0.35, "right_shoulder_pitch_joint": 0.1,
                "right_shoulder_roll_joint": -0.3, "right_shoulder_yaw_joint": -0.8,
                "right_elbow_joint": 0.9, "right_wrist_pitch_joint": -0.4}),
        (2.0, {}),
    ]
    breaks = [0.0, stance_s] + [stance_s + t for t, _ in keys[1:]]
    knots = [home, home]
    for _, pose in keys[1:]:
        q = home.copy()
        for n, a in pose.items():
            q[idx[n]] = a
        knots.append(np.clip(q, lo, hi))
    traj = PiecewisePolynomial.CubicShapePreserving(breaks, np.array(knots).T, True)
    t_end = breaks[-1]

    def targets(t: float) -> np.ndarray:
        return traj.value(min(max(t, 0.0), t_end))[:, 0]

    return targets, traj, (stance_s, t_end)


@dataclass(frozen=True)
class StanceSwingResult:
    joint_rms_rad: float             # RMS over the swing window and all 29 joints
    worst_joint_rms_rad: float       # the worst joint's RMS over the swing window
    worst_joint: str
    base_max_gap_m: float            # max_t |p_base,drake - p_base,mujoco| over the whole run
    base_gap_end_of_stance_m: float
    base_drift_drake_m: float        # |p_base(end of stance) - p_base(0)| in Drake
    base_drift_mujoco_m: float
    pelvis_z_drake_m: float          # pelvis height at the end of the stance
    pelvis_z_mujoco_m: float
    tracking_rms_drake_rad: float    # |q - q_d| RMS over the swing (how hard the swing is)
    fell: bool
    times_s: np.ndarray = field(repr=False)
    q_drake: np.ndarray = field(repr=False)
    q_mujoco: np.ndarray = field(repr=False)
    tracking_rms_mujoco_rad: float = float("nan")
    feedforward: bool = False


def swing_feedforward(config, traj, t_end_s: float):
    """tau_ff(t) (29, N·m) of the scripted swing ``traj``: the inverse dynamics of (q_d, q̇_d,
    q̈_d) on the waist and arms at the home base pose (``hb_drake.control.feedforward``), the
    same function of time for both engines."""
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.control.feedforward import InverseDynamicsFeedforward
    from hb_drake.models.drake_plant import add_g1_racket, set_home_state

    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=config.sim.time_step_s), builder)
    handles = add_g1_racket(plant, sg, config)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, handles, base_xy_m=BASE_XY_M)
    x_home = plant.GetPositionsAndVelocities(ctx, handles.model_instance)
    ff = InverseDynamicsFeedforward(plant, handles)
    dtraj, ddtraj = traj.MakeDerivative(1), traj.MakeDerivative(2)

    def torques(t: float) -> np.ndarray:
        tt = min(max(t, 0.0), t_end_s)
        inside = 0.0 < t < t_end_s
        v = dtraj.value(tt)[:, 0] if inside else np.zeros(29)
        a = ddtraj.value(tt)[:, 0] if inside else np.zeros(29)
        return ff.torque(x_home, traj.value(tt)[:, 0], v, a)

    return torques


def stance_swing(config, stance_s: float = 5.0, sample_every: int = 10,
                 feedforward: bool = False) -> StanceSwingResult:  # fmt: skip
    """The G1 standing under PD for ``stance_s``, then the scripted forehand (2 s); with
    ``feedforward`` both engines add the swing's inverse-dynamics torques (Drake on the
    actuation input, MuJoCo folded into the position actuators' control, ctrl = q_d + tau/kp,
    the same PD + feedforward law clipped at the same effort limits)."""
    targets, traj, (t0, t1) = forehand_targets(stance_s)
    if feedforward:
        tau = swing_feedforward(config, traj, t1)
        kp, _ = stance_gains(config.striker)
        dk, mj, smap = _pair(config, targets=targets, feedforward=tau,
                             mj_targets=lambda t: targets(t) + tau(t) / kp)  # fmt: skip
    else:
        dk, mj, smap = _pair(config, targets=targets)
    _sync(dk, mj, smap)
    sim = drake_simulator(dk)
    dt = config.sim.time_step_s
    n = int(round(t1 / dt))
    qi = dk.handles.joint_position_indices(dk.plant)
    mj_q = np.array([mj.model.joint(nm).qposadr[0] for nm in JOINT_NAMES])
    base0 = dk.plant.EvalBodyPoseInWorld(dk.plant_context, dk.handles.pelvis).translation().copy()
    times, qd_log, qm_log, bd_log, bm_log, qdes = [], [], [], [], [], []
    for i in range(1, n + 1):
        sim.AdvanceTo(i * dt)
        mj.step()
        if i % sample_every == 0:
            times.append(i * dt)
            qd_log.append(dk.plant.GetPositions(dk.plant_context)[qi].copy())
            qm_log.append(mj.data.qpos[mj_q].copy())
            bd_log.append(dk.plant.EvalBodyPoseInWorld(dk.plant_context,
                                                       dk.handles.pelvis).translation().copy())
            bm_log.append(mj.data.qpos[:3].copy())
            qdes.append(targets(i * dt))
    times, qd, qm = np.array(times), np.array(qd_log), np.array(qm_log)
    bd, bm, qdes = np.array(bd_log), np.array(bm_log), np.array(qdes)
    w = times > t0
    per_joint = np.sqrt(np.mean((qd[w] - qm[w]) ** 2, axis=0))
    j_end = np.searchsorted(times, t0) - 1
    gap = np.linalg.norm(bd - bm, axis=1)
    return StanceSwingResult(
        joint_rms_rad=float(np.sqrt(np.mean((qd[w] - qm[w]) ** 2))),
        worst_joint_rms_rad=float(per_joint.max()),
        worst_joint=JOINT_NAMES[int(per_joint.argmax())],
        base_max_gap_m=float(gap.max()), base_gap_end_of_stance_m=float(gap[j_end]),
        base_drift_drake_m=float(np.linalg.norm(bd[j_end] - base0)),
        base_drift_mujoco_m=float(np.linalg.norm(bm[j_end] - base0)),
        pelvis_z_drake_m=float(bd[j_end, 2]), pelvis_z_mujoco_m=float(bm[j_end, 2]),
        tracking_rms_drake_rad=float(np.sqrt(np.mean((qd[w] - qdes[w]) ** 2))),
        fell=bool(min(bd[:, 2].min(), bm[:, 2].min()) < 0.6),
        times_s=times, q_drake=qd, q_mujoco=qm,
        tracking_rms_mujoco_rad=float(np.sqrt(np.mean((qm[w] - qdes[w]) ** 2))),
        feedforward=feedforward)  # fmt: skip


# -- foot-floor friction ---------------------------------------------------------------------
@dataclass(frozen=True)
class FootSlideResult:
    slide_force_drake_N: float      # per foot, at slide onset
    slide_force_mujoco_N: float
    coulomb_force_N: float          # mu M g / 2 (both feet pushed alike)
    gap_rel: float                  # |F_dk - F_mj| / F_coulomb
    creep_drake_mps: float          # mean foot speed over the push below 75 % of mu M g / 2
    creep_mujoco_mps: float


def foot_slide(config, settle_s: float = 0.3, f_start_N: float = 60.0,
               rate_N_per_s: float = 100.0, duration_s: float = 1.2,
               onset_speed_mps: float = 0.05) -> FootSlideResult:  # fmt: skip
    """Push both standing feet along +x at their sole centres with a force ramping from
    ``f_start_N`` at ``rate_N_per_s`` (after ``settle_s``); the slide onset is the first time
    the feet's mean speed exceeds ``onset_speed_mps`` (1 kHz samples)."""
    table = robot_table()
    mu = table.friction
    mass = table.robot_mass_kg() + table.racket.mass_kg
    f_coulomb = mu * mass * 9.81 / 2.0
    points = {n: sole_centre_F(n) for n in FOOT_BODY_NAMES}

    def force(t: float) -> float:
        return 0.0 if t < settle_s else f_start_N + rate_N_per_s * (t - settle_s)

    def push(t: float):
        f = force(t)
        return [(n, points[n], (f, 0.0, 0.0)) for n in FOOT_BODY_NAMES] if f > 0 else []

    dk, mj, smap = _pair(config, push=push)
    _sync(dk, mj, smap)
    sim = drake_simulator(dk)
    dt = config.sim.time_step_s
    feet_dk = dk.handles.feet
    feet_mj = [mj.model.body(n).id for n in FOOT_BODY_NAMES]
    n = int(round((settle_s + duration_s) / dt))
    onset = {"dk": None, "mj": None}
    creep = {"dk": [], "mj": []}
    x_prev = None
    for i in range(1, n + 1):
        t = i * dt
        sim.AdvanceTo(t)
        mj.step()
        x_dk = np.mean([dk.plant.EvalBodyPoseInWorld(dk.plant_context, b).translation()[0]
                        for b in feet_dk])  # fmt: skip
        x_mj = float(np.mean(mj.data.xpos[feet_mj, 0]))
        if x_prev is not None and t > settle_s:
            f_applied = force(t - dt)  # the force that acted on this step
            for key, x, xp in (("dk", x_dk, x_prev[0]), ("mj", x_mj, x_prev[1])):
                speed = (x - xp) / dt
                if f_applied < 0.75 * f_coulomb:
                    creep[key].append(speed)
                if onset[key] is None and speed > onset_speed_mps:
                    onset[key] = f_applied
        x_prev = (x_dk, x_mj)
        if onset["dk"] is not None and onset["mj"] is not None:
            break
    if onset["dk"] is None or onset["mj"] is None:
        raise RuntimeError(f"no slide within the push (drake {onset['dk']}, mujoco {onset['mj']})")
    return FootSlideResult(
        onset["dk"], onset["mj"], f_coulomb, abs(onset["dk"] - onset["mj"]) / f_coulomb,
        float(np.mean(creep["dk"])) if creep["dk"] else 0.0,
        float(np.mean(creep["mj"])) if creep["mj"] else 0.0)  # fmt: skip


# -- an impact during the swing (moving racket) ----------------------------------------------
@dataclass(frozen=True)
class SwingImpactResult:
    t_hit_s: float
    racket_speed_drake_mps: float    # racket-frame origin speed at launch
    racket_speed_mujoco_mps: float
    v_out_drake: np.ndarray
    v_out_mujoco: np.ndarray
    speed_gap_rel: float             # | |v_dk| - |v_mj| | / |v_dk|
    direction_gap_deg: float
    hits_drake: int
    hits_mujoco: int


def swing_impact(config, stance_s: float = 0.5, t_after_stance_s: float = 0.70,
                 shuttle_speed_mps: float = 8.0,
                 lead_steps: int = 2) -> SwingImpactResult:  # fmt: skip
    """The scripted forehand after a short stance; ``lead_steps`` before ``t_after_stance_s``
    a shuttle is put in both engines (same state) on the path of the moving face, coming at it
    at ``shuttle_speed_mps`` along the face normal. Exit velocities compared; the racket's own
    state differs between the engines only by the joint-trajectory gap."""
    targets, _, _ = forehand_targets(stance_s)
    dk, mj, smap = _pair(config, targets=targets)
    _sync(dk, mj, smap)
    sim = drake_simulator(dk)
    dt = config.sim.time_step_s
    n_launch = int(round((stance_s + t_after_stance_s) / dt)) - lead_steps
    # Drake's RacketImpact predicts a window of W steps per update: put the shuttle in at a
    # window start, so that the first update after the launch sees it (a shuttle teleported
    # mid-window next to the racket could pass before the next update; a served one is far).
    window = int(round(config.rally.impact_check_period_s / dt))
    n_launch -= n_launch % window
    for i in range(1, n_launch + 1):
        sim.AdvanceTo(i * dt)
        mj.step()
    X_WR = dk.plant.EvalBodyPoseInWorld(dk.plant_context, dk.handles.racket)
    V_WR = dk.plant.EvalBodySpatialVelocityInWorld(dk.plant_context, dk.handles.racket)
    R, p_R, v_R = X_WR.rotation().matrix(), X_WR.translation(), V_WR.translational()
    side = 1.0 if v_R @ R[:, 2] >= 0.0 else -1.0  # the face that leads the swing
    params = dk.impact.params
    slab = params.net_half_thickness_m + params.shuttle_radius_m
    t_lead = (lead_steps - 0.5) * dt
    v_S = -side * shuttle_speed_mps * R[:, 2]
    # Where the face point (0.02, 0, side slab) will be at the hit, minus the shuttle's travel.
    p_hit = p_R + v_R * t_lead + R @ np.array([0.02, 0.0, side * slab])
    p_S = p_hit - v_S * t_lead
    set_drake_shuttle(dk, p_S, v_S)
    a, d = mj.shuttle_qadr, mj.shuttle_dadr
    mj.data.qpos[a:a + 3], mj.data.qpos[a + 3:a + 7] = p_S, (1.0, 0.0, 0.0, 0.0)
    mj.data.qvel[d:d + 6] = np.concatenate([v_S, np.zeros(3)])
    mujoco.mj_forward(mj.model, mj.data)  # kinematics of the current state for the figure
    speed_mj = float(np.linalg.norm(mj.racket_pose_vel()[3]))
    v_dk, v_mj = _step_until_hit(dk, mj, sim,
                                 range(n_launch + 1, n_launch + 2 * lead_steps + 3 + window), dt)
    if v_dk is None or v_mj is None:
        raise RuntimeError(f"swing impact missed (drake {v_dk is not None}, "
                           f"mujoco {v_mj is not None})")  # fmt: skip
    return SwingImpactResult(
        stance_s + t_after_stance_s, float(np.linalg.norm(v_R)), speed_mj, v_dk, v_mj,
        abs(np.linalg.norm(v_dk) - np.linalg.norm(v_mj)) / np.linalg.norm(v_dk),
        _angle_deg(v_dk, v_mj), int(dk.hit().count), len(mj.hits))  # fmt: skip


# -- the table's own gains (reported, not bounded) -------------------------------------------
@dataclass(frozen=True)
class TableGainStanceResult:
    fall_time_drake_s: float         # first time the pelvis is below 0.6 m (inf: stood)
    fall_time_mujoco_s: float
    joint_rms_first_half_s_rad: float  # Drake vs MuJoCo, over [0, 0.5 s]
    joint_rms_first_s_rad: float       # over [0, 1 s]
    joint_rms_whole_rad: float         # over the whole run (the fall included)
    base_gap_at_1s_m: float
    base_gap_end_m: float


def table_gain_stance(config, duration_s: float = 2.5) -> TableGainStanceResult:
    """The PD-only stance with the robot table's 10 Hz gains, home targets, in both engines:
    when each falls and how fast the two diverge (why the suite compares stance gains)."""
    dk, mj, smap = _pair(config, gains="table")
    _sync(dk, mj, smap)
    sim = drake_simulator(dk)
    dt = config.sim.time_step_s
    qi = dk.handles.joint_position_indices(dk.plant)
    mj_q = np.array([mj.model.joint(nm).qposadr[0] for nm in JOINT_NAMES])
    t_log, dq, z_dk, z_mj, gap = [], [], [], [], []
    for i in range(1, int(round(duration_s / dt)) + 1):
        sim.AdvanceTo(i * dt)
        mj.step()
        if i % 10 == 0:
            p_dk = dk.plant.EvalBodyPoseInWorld(dk.plant_context, dk.handles.pelvis).translation()
            t_log.append(i * dt)
            dq.append(dk.plant.GetPositions(dk.plant_context)[qi] - mj.data.qpos[mj_q])
            z_dk.append(p_dk[2])
            z_mj.append(mj.data.qpos[2])
            gap.append(np.linalg.norm(p_dk - mj.data.qpos[:3]))
    t, dq, z_dk, z_mj = np.array(t_log), np.array(dq), np.array(z_dk), np.array(z_mj)

    def fall(z):
        below = np.nonzero(z < 0.6)[0]
        return float(t[below[0]]) if len(below) else float("inf")

    def rms(t_max):
        return float(np.sqrt(np.mean(dq[t <= t_max] ** 2)))

    gap_1s = float(gap[int(np.searchsorted(t, 1.0))])
    return TableGainStanceResult(fall(z_dk), fall(z_mj), rms(0.5), rms(1.0), rms(duration_s),
                                 gap_1s, float(gap[-1]))  # fmt: skip
