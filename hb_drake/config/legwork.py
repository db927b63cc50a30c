"""The legwork section: the model-based player's side steps, leans and jumps
(hb_drake.systems.legwork; the plans in hb_drake.control.footwork, hb_drake.control.lean and
hb_drake.control.jump, the stance drive in hb_drake.control.stance_drive). Each subsection holds
the fields of the matching parameter dataclass (``JumpParams``, ``DriveGains``,
``FootworkParams``, ``LeanParams``, ``StanceReturnParams``), read by the rally's wiring."""

from __future__ import annotations

from dataclasses import dataclass

from hb_drake.config.fields import param


@dataclass(frozen=True)
class JumpConfig:
    """hb_drake.control.jump.JumpParams: when and how to hop (SI units)."""

    band_m: tuple[float, float] = param(0.5, 3.0, unit="m", doc="crossing heights that get one")
    standing_reach_m: float = param(0.5, 3.0, unit="m", doc="rise = crossing z - this, clipped")
    min_rise_m: float = param(0.0, 0.5, unit="m")
    max_rise_m: float = param(0.0, 0.5, unit="m")
    crouch_m: float = param(0.01, 0.3, unit="m", doc="the CoM's drop before the push")
    crouch_s: float = param(0.05, 2.0, unit="s")
    crouch_lean_rad: float = param(-0.5, 0.5, unit="rad", doc="pelvis lean at the crouch's bottom")
    retract_s: float = param(0.01, 1.0, unit="s", doc="legs fold into the landing posture")
    land_crouch_m: float = param(0.0, 0.2, unit="m", doc="landing posture: CoM below standing")
    land_feet_forward_m: float = param(-0.2, 0.2, unit="m", doc="landing feet ahead of take-off")
    extension_m: float = param(-0.1, 0.1, unit="m", doc="take-off height above standing")
    absorb_m: float = param(0.0, 0.3, unit="m")
    absorb_s: float = param(0.05, 2.0, unit="s")
    recover_s: float = param(0.05, 3.0, unit="s")
    unplant_s: float = param(0.0, 0.5, unit="s", doc="feet unplanted this long after take-off")
    push_k_ang_per_s: float = param(0.0, 200.0, unit="1/s", doc="QP angular momentum damping")
    push_kp_rot_per_s2: float = param(0.0, 2000.0, unit="1/s^2", doc="QP pelvis stiffness")
    push_kd_rot_per_s: float = param(0.0, 200.0, unit="1/s")
    land_k_ang_per_s: float = param(0.0, 200.0, unit="1/s", doc="flight and landing")
    land_kp_rot_per_s2: float = param(0.0, 2000.0, unit="1/s^2")
    land_kd_rot_per_s: float = param(0.0, 200.0, unit="1/s")
    realized_rise_fraction: float = param(0.0, 1.0, doc="pelvis rise at the apex / planned rise")
    land_reactive: bool = param(doc="the feet held at their landing poses in W in flight")
    land_follow_gain: float = param(0.0, 1.0, doc="x the CoM's touch-down offset followed")
    land_capture_gain: float = param(0.0, 2.0, doc="x the capture offset v sqrt(z/g) added")
    land_knee_min_rad: float = param(-0.1, 1.0, unit="rad", doc="least knee bend in flight")
    dt_s: float = param(0.001, 0.05, unit="s", doc="plan grid")
    ik_stride: int = param(1, 50, doc="leg IK every this many grid times")

    def validate(self):
        if not (self.band_m[0] < self.band_m[1] and self.min_rise_m <= self.max_rise_m):
            raise ValueError("band_m must rise and min_rise_m <= max_rise_m")


@dataclass(frozen=True)
class DriveConfig:
    """hb_drake.control.stance_drive.DriveGains: the Jacobian-transpose stance drive."""

    kp_z_per_s2: float = param(0.0, 2000.0, unit="1/s^2")
    kd_z_per_s: float = param(0.0, 200.0, unit="1/s")
    land_kp_z_per_s2: float = param(0.0, 2000.0, unit="1/s^2")
    land_kd_z_per_s: float = param(0.0, 200.0, unit="1/s")
    kp_xy_per_s2: float = param(0.0, 2000.0, unit="1/s^2")
    kd_xy_per_s: float = param(0.0, 200.0, unit="1/s")
    kp_rot_per_s2: float = param(0.0, 2000.0, unit="1/s^2")
    kd_rot_per_s: float = param(0.0, 200.0, unit="1/s")
    kp_pitch_per_s2: float = param(0.0, 2000.0, unit="1/s^2")
    kd_pitch_per_s: float = param(0.0, 200.0, unit="1/s")
    k_ang_per_s: float = param(0.0, 200.0, unit="1/s")
    inertia_kgm2: float = param(0.01, 100.0, unit="kg m^2")
    mu: float = param(0.05, 2.0)
    sole_half_length_m: float = param(0.01, 0.2, unit="m")
    sole_half_width_m: float = param(0.005, 0.1, unit="m")
    torque_margin: float = param(0.1, 1.0, doc="share of each effort limit used")
    push_by_drive: bool = param(doc="the drive, not the balance QP, pushes")
    land_by_drive: bool = param(doc="the drive, not the balance QP, lands")


@dataclass(frozen=True)
class FootworkConfig:
    """hb_drake.control.footwork.FootworkParams: when and how to side-step (SI units)."""

    centre_band_m: float = param(0.0, 1.0, unit="m")
    forehand_y_m: float = param(-1.0, 1.0, unit="m")
    backhand_y_m: float = param(-1.0, 1.0, unit="m")
    split_y_m: float = param(-1.0, 1.0, unit="m",
                             doc="centre crossings right of it step toward the forehand")
    reach_y_m: float = param(0.0, 2.0, unit="m")
    reach_margin_m: float = param(0.0, 1.0, unit="m")
    max_step_m: float = param(0.0, 1.0, unit="m")
    max_moves: int = param(1, 2, doc="foot moves per side step (1: the lead foot only)")
    shift_s: float = param(0.01, 2.0, unit="s")
    swing_s: float = param(0.01, 2.0, unit="s")
    clearance_m: float = param(0.0, 0.3, unit="m")
    crouch_m: float = param(0.0, 0.3, unit="m")
    light_weight: float = param(0.0, 1.0, doc="the unloading foot's weight at the shift's end")
    settle_before_hit_s: float = param(0.0, 2.0, unit="s")
    return_after_hit_s: float = param(0.0, 5.0, unit="s")
    dt_s: float = param(0.001, 0.1, unit="s")
    ik_stride: int = param(1, 50)
    com_model: str = param(choices=("lipm", "zmp", "static"),
                           doc="lipm: the CoM is the inverted pendulum's response to the support")
    zmp_margin_m: float = param(0.0, 0.02, unit="m",
                                doc="zmp: the support polygons' edges moved inward by this")
    hold_s: float = param(0.0, 2.0, unit="s", doc="support held before the first shift and after")
    swing_reach_fraction: float = param(0.1, 1.0, doc="share of the swing to be over the placement")


@dataclass(frozen=True)
class LeanConfig:
    """hb_drake.control.lean.LeanParams: the body over one foot for a crossing near its centre."""

    band_m: float = param(0.0, 1.0, unit="m", doc="from split_y_m to this left: body right")
    split_y_m: float = param(-0.5, 0.5, unit="m", doc="at or left of this: the body moves right")
    forehand_band_m: float = param(0.0, 1.0, unit="m", doc="to this right: body left (0: never)")
    target_abs_y_m: float = param(0.0, 1.0, unit="m", doc="the crossing's offset to lean to")
    max_m: float = param(0.0, 0.2, unit="m", doc="the body's largest move")
    min_m: float = param(0.0, 0.2, unit="m", doc="no lean for a smaller move")
    shift_s: float = param(0.05, 2.0, unit="s")
    hold_s: float = param(0.0, 2.0, unit="s", doc="support held before the shift and after")
    crouch_m: float = param(0.0, 0.2, unit="m")
    settle_before_hit_s: float = param(0.0, 2.0, unit="s")
    return_after_hit_s: float = param(0.0, 5.0, unit="s")
    return_shift_s: float = param(0.05, 2.0, unit="s", doc="the shift back to the middle")
    jump_after_s: float = param(0.0, 2.0, unit="s", doc="no jump's crouch sooner after its end")

    def validate(self):
        if not (0.0 < self.min_m <= self.max_m and self.band_m <= self.target_abs_y_m):
            raise ValueError("lean needs 0 < min_m <= max_m and band_m <= target_abs_y_m")


@dataclass(frozen=True)
class StanceReturnConfig:
    """hb_drake.control.stance_return.StanceReturnParams: the feet back home, jumps refused."""

    pos_tol_m: float = param(0.0, 0.5, unit="m", doc="a foot this far from home is moved back")
    yaw_tol_rad: float = param(0.0, 1.0, unit="rad", doc="or turned this far")
    after_hit_s: float = param(0.0, 5.0, unit="s", doc="earliest start after the last crossing")
    settle_before_hit_s: float = param(0.0, 2.0, unit="s", doc="ends this long before a hit")
    jump_pos_tol_m: float = param(0.0, 0.5, unit="m", doc="no jump with a foot farther off")
    jump_yaw_tol_rad: float = param(0.0, 1.0, unit="rad", doc="or turned farther")
    max_jump_ik_residual_m: float = param(0.0, 0.5, unit="m", doc="no jump missing its IK more")


@dataclass(frozen=True)
class LegworkConfig:
    """The model-based player's legs (hb_drake.systems.legwork: side steps and jumps; the jump's
    push and landing by the balance QP, hb_drake.systems.stance_drive in flight); needs
    ``balance.enabled``."""

    jump_enabled: bool = param(doc="a crossing in the jump band gets a jump timed to its apex")
    footwork_enabled: bool = param(doc="a crossing out of reach or in front gets a side step")
    lean_enabled: bool = param(doc="a crossing near the body's centre line gets a lean")
    stance_return_enabled: bool = param(doc="feet off their home poses are stepped back")
    jump_gate_enabled: bool = param(doc="no jump from a stance off home or a missed leg plan")
    planted_height_m: float = param(0.0, 0.1, unit="m", doc="a foot is down below this (landing)")
    drive_rate_hz: float = param(10.0, 2000.0, unit="Hz", doc="stance drive ticks per second")
    jump: JumpConfig = param()
    drive: DriveConfig = param()
    footwork: FootworkConfig = param()
    lean: LeanConfig = param()
    stance_return: StanceReturnConfig = param()

    @property
    def moves_feet(self) -> bool:
        """Jumps, footwork or leans on: the legs leave the stance the striker plans on."""
        return bool(self.jump_enabled or self.footwork_enabled or self.lean_enabled)
