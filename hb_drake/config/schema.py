"""The runtime configuration: one frozen dataclass per section, loaded from ``default.yaml``."""

from __future__ import annotations

from dataclasses import dataclass

from hb_drake.config.fields import param
from hb_drake.config.court import CourtGeometry
from hb_drake.config.legwork import LegworkConfig


@dataclass(frozen=True)
class SimConfig:
    """Physics and control rates."""

    physics_rate_hz: float = param(100.0, 20000.0, unit="Hz")
    policy_rate_hz: float = param(1.0, 1000.0, unit="Hz")

    def validate(self) -> None:
        ratio = self.physics_rate_hz / self.policy_rate_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(f"physics_rate_hz ({self.physics_rate_hz}) must be an integer "
                             f"multiple of policy_rate_hz ({self.policy_rate_hz})")  # fmt: skip

    @property
    def time_step_s(self) -> float:
        return 1.0 / self.physics_rate_hz

    @property
    def policy_period_s(self) -> float:
        return 1.0 / self.policy_rate_hz

    @property
    def decimation(self) -> int:
        """Physics steps per policy step."""
        return int(round(self.physics_rate_hz / self.policy_rate_hz))


@dataclass(frozen=True)
class ShuttleConfig:
    """The shuttle as a 5 g sphere with quadratic drag v' = g - k|v|v."""

    mass_kg: float = param(0.001, 0.02, unit="kg")
    contact_radius_m: float = param(0.005, 0.05, unit="m")
    drag_k_range_per_m: tuple[float, float] = param(0.0, 2.0, unit="1/m",
                                                    doc="k drawn U[lo, hi] per shuttle")

    def validate(self) -> None:
        lo, hi = self.drag_k_range_per_m
        if lo > hi:
            raise ValueError(f"drag_k_range_per_m: lower bound {lo} exceeds upper bound {hi}")


@dataclass(frozen=True)
class ServeConfig:
    """Serve schedule and the distribution of serves (launch and target crossing)."""

    interval_range_s: tuple[float, float] = param(0.2, 30.0, unit="s")
    launch_x_range_m: tuple[float, float] = param(0.5, 13.4, unit="m", doc="court frame")
    launch_y_range_m: tuple[float, float] = param(-3.05, 3.05, unit="m")
    launch_z_range_m: tuple[float, float] = param(0.1, 5.0, unit="m")
    flight_time_range_s: tuple[float, float] = param(0.2, 5.0, unit="s",
                                                     doc="launch to target crossing")
    target_y_offset_range_m: tuple[float, float] = param(-3.0, 3.0, unit="m",
                                                         doc="crossing y relative to the base")
    target_z_range_m: tuple[float, float] = param(0.1, 4.0, unit="m", doc="crossing height")
    jump_probability: float = param(0.0, 1.0, doc="share of high balls that need a jump")
    jump_target_z_range_m: tuple[float, float] = param(0.1, 4.0, unit="m")
    target_plane_offset_m: float = param(-2.0, 2.0, unit="m",
                                         doc="the hit plane x = x_base + offset: serve targets "
                                             "and the estimator's predicted crossing")

    def validate(self) -> None:
        for name in ("interval_range_s", "launch_x_range_m", "launch_y_range_m",
                     "launch_z_range_m", "flight_time_range_s", "target_y_offset_range_m",
                     "target_z_range_m", "jump_target_z_range_m"):  # fmt: skip
            lo, hi = getattr(self, name)
            if lo > hi:
                raise ValueError(f"{name}: lower bound {lo} exceeds upper bound {hi}")


@dataclass(frozen=True)
class MocapConfig:
    """Motion-capture sampling of the shuttle and the robot base."""

    rate_hz: float = param(10.0, 2000.0, unit="Hz")
    noise_std_m: float = param(0.0, 0.1, unit="m")
    dropout_probability: float = param(0.0, 0.9, doc="per-sample chance a frame is lost")
    fit_window_samples: int = param(6, 240, doc="samples in the estimator's sliding-window fit")
    fit_every_frames: int = param(1, 12, doc="refit every N measured frames (flown in between)")
    prediction_horizon_s: float = param(0.1, 5.0, unit="s",
                                        doc="how far ahead a crossing is searched")
    noise_stream: int = param(0, 2**31 - 1, doc="evaluator: which noise draw each block gets "
                              "(0: the default; another value, the same serves with other noise)")


@dataclass(frozen=True)
class RobotPlacement:
    """Where the robot stands at the start, in the court frame."""

    base_xy_m: tuple[float, float] = param(-6.7, 6.7, unit="m", doc="court frame")
    base_yaw_rad: float = param(-3.1416, 3.1416, unit="rad")
    fall_pelvis_height_m: float = param(0.1, 1.0, unit="m",
                                        doc="pelvis below this = a fall (referee, terminations)")

    def validate(self) -> None:
        if self.base_xy_m[0] >= 0.0:
            raise ValueError(f"base_xy_m: the robot plays from x < 0, got x = {self.base_xy_m[0]}")


@dataclass(frozen=True)
class StrikerConfig:
    """The model-based striker (hb_drake.systems.model_based_striker) and its stance gains.

    Stance gains are multipliers on the robot table's PD gains (kp = J w^2, kd = 2 zeta J w),
    per joint group; see hb_drake.control.stance_gains for why the stance needs them.
    """

    leg_kp_scale: float = param(1.0, 1000.0, doc="x table kp on the 12 leg joints")
    leg_kd_scale: float = param(0.0, 1000.0, doc="x table kd on the 12 leg joints")
    waist_kp_scale: float = param(1.0, 1000.0, doc="x table kp on the 3 waist joints")
    waist_kd_scale: float = param(0.0, 1000.0)
    arm_kp_scale: float = param(1.0, 1000.0, doc="x table kp on the 14 arm joints")
    arm_kd_scale: float = param(0.0, 1000.0)
    planning_rate_hz: float = param(1.0, 1000.0, unit="Hz")
    swing_duration_s: float = param(0.05, 1.0, unit="s", doc="wind-up to hit")
    follow_through_s: float = param(0.05, 1.0, unit="s", doc="hit to rest")
    recover_s: float = param(0.05, 2.0, unit="s", doc="rest after the hit back to ready")
    prepare_min_s: float = param(0.02, 1.0, unit="s", doc="least time to reach the wind-up")
    timing_lead_s: float = param(-0.1, 0.1, unit="s", doc="command the hit this much early")
    aerial_aim_window_s: float = param(0.0, 0.5, unit="s",
                                       doc="jump returns re-aimed in flight this long; 0 off")
    aerial_aim_max_miss_m: float = param(0.0, 1.0, unit="m", doc="larger predicted misses left")
    aerial_aim_from_estimate: bool = param(doc="aim at the latest estimate, not the plan's point")
    aerial_aim_fade_out_s: float = param(0.0, 2.0, unit="s", doc="held past the hit; 0: window")
    return_target_xy_m: tuple[float, float] = param(-3.05, 6.7, unit="m", doc="court frame")
    return_flight_time_s: float = param(0.3, 3.0, unit="s", doc="hit to landing")
    net_clearance_m: float = param(0.0, 2.0, unit="m", doc="over the net top")
    net_accept_margin_m: float = param(0.0, 2.0, unit="m", doc="a stroke predicted lower over "
                                       "the net top scores as into the net")
    max_racket_speed_mps: float = param(0.0, 30.0, unit="m/s")
    ik_position_tol_m: float = param(0.0, 0.1, unit="m")
    ik_max_iterations: int = param(10, 10000, doc="SNOPT major iterations per IK attempt")
    ik_optimality_tol: float = param(1e-9, 1e-1, doc="SNOPT major optimality tolerance")
    ik_normal_tol_deg: float = param(0.0, 90.0, unit="deg")
    ik_posture_weight: float = param(0.0, 1000.0, doc="arm joints toward the ready posture")
    ik_waist_weight_scale: float = param(0.0, 1000.0, doc="x posture weight on the waist")
    ik_waist_yaw_travel_rad: float = param(0.0, 6.0, unit="rad",
                                           doc="hit waist yaw within this of the ready one")
    replan_position_m: float = param(0.0, 1.0, unit="m", doc="re-solve IK if the crossing moves")
    replan_time_s: float = param(0.0, 1.0, unit="s", doc="re-time if the crossing time moves")
    commit_before_hit_s: float = param(0.0, 1.0, unit="s", doc="no re-plan this close")
    replan_min_interval_s: float = param(0.0, 1.0, unit="s", doc="least time between plans")
    replan_hit_window_s: float = param(0.0, 1.0, unit="s",
                                       doc="a replan hits within this of the last swing's time")
    replan_keeps_swing: bool = param(doc="a replan that finds no swing keeps the swing under way")
    hit_height_range_m: tuple[float, float] = param(0.0, 3.0, unit="m",
                                                    doc="crossings outside are not swung at")
    max_ik_error_m: float = param(0.0, 1.0, unit="m", doc="no swing if the IK misses by more")
    max_prep_speed_radps: float = param(0.1, 30.0, unit="rad/s",
                                        doc="no swing if reaching the wind-up needs more")
    hit_velocity_in_limits: str = param(choices=("none", "backhand", "both"),
                                        doc="the strokes in which a joint whose wind-up would "
                                            "pass its limit keeps only the hit velocity it "
                                            "reaches inside it")
    max_swing_zmp_out_m: float = param(-0.2, 10.0, unit="m",
                                       doc="no swing if its fixed-base ZMP leaves the soles by more")
    max_normal_error_deg: float = param(0.0, 180.0, unit="deg",
                                        doc="no swing if the face misses the wanted normal by more")
    backhand_y_offset_m: float = param(-1.0, 1.0, unit="m",
                                       doc="crossings with y - y_base above this: backhand")
    command_rate_hz: float = param(10.0, 1000.0, unit="Hz",
                                   doc="desired-state update (and ankle-strategy loop) rate")
    balance_gain: float = param(0.0, 1.0, doc="share of the capture-point error fixed per tick")
    balance_max_rad: float = param(0.0, 0.5, unit="rad", doc="ankle pitch offset limit")
    ready_racket_offset_m: tuple[float, float, float] = param(
        -1.0, 2.0, unit="m", doc="ready racket centre: x, y from the pelvis, z above the floor")
    ready_transition_s: float = param(0.1, 5.0, unit="s", doc="home -> ready at start")
    nominal_incoming_C_mps: tuple[float, float, float] = param(
        -30.0, 30.0, unit="m/s", doc="shuttle velocity at the crossing when no estimate is wired")
    feedforward: bool = param(doc="inverse-dynamics torque feedforward on the waist and arms")
    return_target_mode: str = param(choices=("fixed", "per_serve"),
                                    doc="fixed: return_target_xy_m; per_serve: drawn per serve")
    return_target_x_range_m: tuple[float, float] = param(
        0.0, 6.7, unit="m", doc="per_serve target x range (opponent's half)")
    return_target_y_range_m: tuple[float, float] = param(
        -2.59, 2.59, unit="m", doc="per_serve target y range")
    hit_search_s: tuple[float, float] = param(
        -0.3, 0.3, unit="s", doc="hit times searched along the predicted flight, from the crossing")
    hit_search_step_s: float = param(0.0, 0.2, unit="s",
                                     doc="spacing of the searched hit times (0: crossing only)")
    racket_speed_gain: float = param(0.5, 2.0, doc="planned racket speed x this (the arm's lag)")
    plan_with_estimated_drag: bool = param(doc="return flight with the estimator's fitted k")
    aim_iterations: int = param(0, 5, doc="IK re-solves closing the aim on the impact model")
    aim_tolerance_m: float = param(0.0, 2.0, unit="m", doc="predicted landing miss accepted")
    hit_choose_by_aim: bool = param(doc="plan every hit candidate until one's predicted "
                                        "landing is within aim_tolerance_m; keep the nearest")
    return_flight_time_alt_s: tuple[float, float] = param(
        0.3, 3.0, unit="s", doc="return flight times tried when the aim still misses")

    def validate(self) -> None:
        for name in ("return_target_x_range_m", "return_target_y_range_m", "hit_search_s"):
            lo, hi = getattr(self, name)
            if lo > hi:
                raise ValueError(f"{name}: low end {lo} above high end {hi}")
        if self.return_target_x_range_m[0] <= 0.0:
            raise ValueError("return_target_x_range_m: must lie in the opponent's half (x > 0)")
        if self.return_target_xy_m[0] <= 0.0:
            raise ValueError(f"return_target_xy_m: must land in the opponent's half (x > 0), "
                             f"got x = {self.return_target_xy_m[0]}")  # fmt: skip


@dataclass(frozen=True)
class RallyConfig:
    """The rally runner (hb_drake.diagrams.rally_run): logging, run length, replay rendering."""

    log_rate_hz: float = param(1.0, 1000.0, unit="Hz",
                               doc="time-series log rate; must divide sim.physics_rate_hz")
    tail_s: float = param(0.0, 10.0, unit="s", doc="simulated after the last serve (its return)")
    referee_period_s: float = param(0.001, 0.01, unit="s",
                                    doc="RallyReferee judging period (multiple of the time step)")
    impact_check_period_s: float = param(0.001, 0.01, unit="s",
                                         doc="RacketImpact prediction window (multiple of the "
                                             "time step; one step = the exact per-step check)")
    render_replay: bool = param(doc="render the replay into the run directory at the end")
    replay_fps: float = param(1.0, 60.0, unit="Hz", doc="animation frames per simulated second")
    replay_max_frames: int = param(10, 5000, doc="cap on animation frames (longer logs stride)")


@dataclass(frozen=True)
class VerificationConfig:
    """Analytic verification (python -m hb_drake.diagrams.verification): reachability grid in
    the robot frame B (origin on the floor under the pelvis, x forward, z up), IK settings,
    the jump-apex estimate, contact-window timing and its sensitivity study."""

    grid_x_range_m: tuple[float, float] = param(-3.0, 3.0, unit="m", doc="robot frame B")
    grid_y_range_m: tuple[float, float] = param(-3.0, 3.0, unit="m")
    grid_z_range_m: tuple[float, float] = param(0.0, 4.0, unit="m")
    grid_step_m: float = param(0.02, 1.0, unit="m", doc="grid spacing on every axis")
    face_normal_B: tuple[float, float, float] = param(-1.0, 1.0, doc="requested face normal")
    normal_tol_deg: float = param(0.0, 90.0, unit="deg")
    face: str = param(choices=("forehand", "backhand", "either"))
    position_tol_m: float = param(0.001, 0.1, unit="m")
    body_clearance_m: float = param(0.0, 0.3, unit="m", doc="racket centre off the body")
    com_margin_m: float = param(0.0, 0.1, unit="m", doc="CoM inside the support polygon")
    ik_optimality_tol: float = param(1e-6, 0.1)
    ik_max_iterations: int = param(10, 10000)
    workers: int = param(1, 64, doc="IK processes for the map")
    jump_crouch_knee_rad: float = param(0.3, 2.3, unit="rad", doc="push-off start")
    jump_takeoff_knee_rad: float = param(0.0, 1.5, unit="rad", doc="push-off end")
    jump_foot_free_xy_m: float = param(0.0, 0.5, unit="m", doc="feet slide while jumping")
    num_serves: int = param(1, 1000000)
    flight_dt_s: float = param(1e-4, 0.01, unit="s", doc="flight sampling step")
    mocap_latency_s: float = param(0.0, 0.5, unit="s", doc="capture to estimator input")
    sensitivity_target_scales: tuple[float, ...] = param(0.05, 10.0)

    def validate(self) -> None:
        for name in ("grid_x_range_m", "grid_y_range_m", "grid_z_range_m"):
            lo, hi = getattr(self, name)
            if lo >= hi:
                raise ValueError(f"{name}: lower bound {lo} must be below upper bound {hi}")
        if sum(c * c for c in self.face_normal_B) < 1e-12:
            raise ValueError("face_normal_B must be a nonzero vector")
        if self.jump_takeoff_knee_rad >= self.jump_crouch_knee_rad:
            raise ValueError("jump_takeoff_knee_rad must be below jump_crouch_knee_rad")


@dataclass(frozen=True)
class SkillConfig:
    """The Stage 1 skill's interface shared by training and the runtime's checks."""

    hit_window_half_ticks: int = param(0, 20, doc="hit window [t*-n, t*+n] policy ticks: the "
                                                  "target reward's and the verification's")


@dataclass(frozen=True)
class BalanceConfig:
    """The whole-body balance controller (hb_drake.systems.balance_controller; the QP in
    hb_drake.control.balance_qp): its rate, the CoM / posture feedback, the contact model, and
    the stance PD gains the rally uses while it runs (in place of the striker's)."""

    enabled: bool = param(doc="model-based player: balance QP torques into the actuation input")
    rate_hz: float = param(10.0, 1000.0, unit="Hz", doc="QP solves per simulated second")
    mu: float = param(0.05, 2.0, doc="friction pyramid coefficient (below the floor's)")
    f_min_N: float = param(0.0, 100.0, unit="N", doc="least normal force per sole corner")
    kp_com_per_s2: float = param(0.0, 1000.0, unit="1/s^2")
    kd_com_per_s: float = param(0.0, 200.0, unit="1/s")
    k_ang_per_s: float = param(0.0, 200.0, unit="1/s", doc="angular momentum damping")
    kp_rot_per_s2: float = param(0.0, 2000.0, unit="1/s^2", doc="pelvis tilt stiffness")
    kd_rot_per_s: float = param(0.0, 200.0, unit="1/s")
    inertia_kgm2: float = param(0.01, 100.0, unit="kg m^2", doc="body inertia about the CoM")
    w_ang: float = param(0.0, 100.0, doc="angular vs linear momentum-rate weight")
    w_post: float = param(0.0, 100.0, doc="planted legs' joint-acceleration tracking weight")
    tracking_hz: float = param(0.5, 50.0, unit="Hz", doc="joint plan tracking bandwidth")
    planted_height_m: float = param(0.0, 0.1, unit="m", doc="foot planted below this")
    leg_kp_scale: float = param(1.0, 1000.0, doc="stance gains while balancing: x table kp, legs")
    leg_kd_scale: float = param(0.0, 1000.0)
    waist_kp_scale: float = param(1.0, 1000.0)
    waist_kd_scale: float = param(0.0, 1000.0)
    arm_kp_scale: float = param(1.0, 1000.0)
    arm_kd_scale: float = param(0.0, 1000.0)


@dataclass(frozen=True)
class HbConfig:
    """Everything the runtime and the training share."""

    seed: int = param(0, 2**31 - 1)
    sim: SimConfig = param()
    court: CourtGeometry = param()
    shuttle: ShuttleConfig = param()
    serve: ServeConfig = param()
    mocap: MocapConfig = param()
    robot: RobotPlacement = param()
    skill: SkillConfig = param()
    striker: StrikerConfig = param()
    rally: RallyConfig = param()
    verification: VerificationConfig = param()
    balance: BalanceConfig = param()
    legwork: LegworkConfig = param()
