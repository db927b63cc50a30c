"""The keyframe scripts of the project's reference strokes (data, read by the synthesizer).

Every script is written relative to the stance centre S (the point midway between the ready
stance's feet, on the floor); the synthesizer places S at ``CLIP_STANCE_CENTRE_C_M`` in the court
frame, facing +x_C. Positions in metres, times in seconds (multiples of 1/50 s), angles in rad.

Hit faces: a forehand hits with the racket's +z_R face toward court-forward (+x), a backhand
with the -z_R face; at each hit key the face normal is held within ``face_tol_deg`` of the
direction (cos pitch, 0, sin pitch), pitch = the augmentation's nominal pitch law at the hit
height, so the reference strokes and the nominal hit targets agree.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from training.augmentation import nominal_pitch_rad

# Stance centre of every clip in the court frame C (x < 0: the robot's half), m.
CLIP_STANCE_CENTRE_C_M = (-2.0, 0.0)
STANCE_HALF_WIDTH_M = 0.15
READY_PELVIS_Z_M = 0.74


@dataclass(frozen=True)
class FootPlacement:
    """A planted foot: foot-frame origin (x, y) relative to S, heading yaw; sole flat."""

    x_m: float
    y_m: float
    yaw_rad: float = 0.0


LEFT_READY = FootPlacement(-0.03, STANCE_HALF_WIDTH_M)
RIGHT_READY = FootPlacement(-0.03, -STANCE_HALF_WIDTH_M)


@dataclass(frozen=True)
class Key:
    """One keyframe.

    Attributes:
        t_s: Time from the clip start, s.
        left, right: Foot placement, or None when the foot is airborne (jumps: both None).
        racket_p_S_m: String-bed centre target relative to S, or None.
        racket_tol_m: Half-width of the racket position box, m.
        face: "+z" / "-z" to hold a face normal near ``face_dir`` (None: free).
        face_dir: Direction for the face normal (None at a hit: the nominal pitch law).
        face_tol_deg: Allowed angle between face normal and direction, deg.
        hit: This key is a hit frame t*.
        pelvis_z_m: Nominal pelvis height (cost), m. pelvis_yaw_rad: nominal pelvis heading.
        posture: Nominal joint angles (cost) overriding the ready posture, by joint name.
        copy_pose_of: Index of an earlier key whose whole-body pose this key repeats (same
            foot placements required; its other fields are then ignored).
    """

    t_s: float
    left: FootPlacement | None = LEFT_READY
    right: FootPlacement | None = RIGHT_READY
    racket_p_S_m: tuple[float, float, float] | None = None
    racket_tol_m: float = 0.01
    face: str | None = None
    face_dir: tuple[float, float, float] | None = None
    face_tol_deg: float = 20.0
    hit: bool = False
    pelvis_z_m: float = READY_PELVIS_Z_M
    pelvis_yaw_rad: float = 0.0
    posture: dict[str, float] = field(default_factory=dict)
    copy_pose_of: int | None = None

    def face_direction_C(self, hit_height_m: float) -> np.ndarray:
        if self.face_dir is not None:
            d = np.asarray(self.face_dir, dtype=float)
            return d / np.linalg.norm(d)
        pitch = float(nominal_pitch_rad(hit_height_m))
        return np.array([np.cos(pitch), 0.0, np.sin(pitch)])


@dataclass(frozen=True)
class StrokeScript:
    """A clip to synthesize: name, label, keys (ascending times), swing-foot lift height."""

    name: str
    label: str
    keys: tuple[Key, ...]
    swing_lift_m: float = 0.06


# Ready posture: knees bent, racket arm up in front (nominal joint angles; keys may override).
READY_POSTURE: dict[str, float] = {
    "left_hip_pitch_joint": -0.25, "right_hip_pitch_joint": -0.25,
    "left_knee_joint": 0.55, "right_knee_joint": 0.55,
    "left_ankle_pitch_joint": -0.3, "right_ankle_pitch_joint": -0.3,
    "left_shoulder_pitch_joint": 0.0, "left_shoulder_roll_joint": 0.3,
    "left_elbow_joint": 1.2,
    "right_shoulder_pitch_joint": -0.4, "right_shoulder_roll_joint": -0.3,
    "right_elbow_joint": 1.0,
}  # fmt: skip
CROUCH = {"left_hip_pitch_joint": -0.5, "right_hip_pitch_joint": -0.5,
          "left_knee_joint": 1.0, "right_knee_joint": 1.0,
          "left_ankle_pitch_joint": -0.5, "right_ankle_pitch_joint": -0.5}  # fmt: skip
# Take-off / touch-down legs: still bent, because the sole stays flat (no toe push-off), and near
# a straight knee the CoM rises so little per radian that a 1.5 m/s take-off would need more than
# the knee's 20 rad/s.
EXTENDED = {"left_hip_pitch_joint": -0.35, "right_hip_pitch_joint": -0.35,
            "left_knee_joint": 0.75, "right_knee_joint": 0.75,
            "left_ankle_pitch_joint": -0.4, "right_ankle_pitch_joint": -0.4}  # fmt: skip
READY_RACKET = (0.25, -0.28, 1.0)


def _ready(t: float, **kw) -> Key:
    return Key(t_s=t, racket_p_S_m=READY_RACKET, racket_tol_m=0.05, **kw)


def _back(t: float) -> Key:
    """Back in the clip's first pose (the ready stance), so a clip ends where it starts."""
    return Key(t_s=t, copy_pose_of=0)


def _forehand(name: str, hit_p: tuple, back_p: tuple, follow_p: tuple, *, t_back=0.72,
              t_hit=0.86, t_follow=1.0, t_end=1.9, pelvis_z=READY_PELVIS_Z_M) -> StrokeScript:
    return StrokeScript(name, "forehand", (
        _ready(0.0), _ready(0.2),
        Key(t_back, racket_p_S_m=back_p, racket_tol_m=0.04, pelvis_z_m=pelvis_z,
            posture={"waist_yaw_joint": -0.5}),
        Key(t_hit, racket_p_S_m=hit_p, face="+z", hit=True, pelvis_z_m=pelvis_z,
            posture={"waist_yaw_joint": 0.0}),
        Key(t_follow, racket_p_S_m=follow_p, racket_tol_m=0.05, pelvis_z_m=pelvis_z,
            posture={"waist_yaw_joint": 0.45}),
        _back(t_end - 0.2), _back(t_end),
    ))  # fmt: skip


def _backhand(name: str, hit_p: tuple, back_p: tuple, follow_p: tuple, *, t_back=0.72,
              t_hit=0.86, t_follow=1.0, t_end=1.9, pelvis_z=READY_PELVIS_Z_M) -> StrokeScript:
    return StrokeScript(name, "backhand", (
        _ready(0.0), _ready(0.2),
        Key(t_back, racket_p_S_m=back_p, racket_tol_m=0.04, pelvis_z_m=pelvis_z,
            posture={"waist_yaw_joint": 0.5}),
        Key(t_hit, racket_p_S_m=hit_p, face="-z", hit=True, pelvis_z_m=pelvis_z,
            posture={"waist_yaw_joint": 0.0}),
        Key(t_follow, racket_p_S_m=follow_p, racket_tol_m=0.05, pelvis_z_m=pelvis_z,
            posture={"waist_yaw_joint": -0.4}),
        _back(t_end - 0.2), _back(t_end),
    ))  # fmt: skip


def _jump_smash(name: str, hit_p: tuple, *, t_crouch=0.4, t_takeoff=0.76, flight_s=0.3,
                t_end=2.2) -> StrokeScript:  # fmt: skip
    t_hit = round(t_takeoff + 0.14, 2)
    t_land = round(t_takeoff + flight_s, 2)
    arm_up = {"right_shoulder_pitch_joint": -2.2, "right_shoulder_roll_joint": -0.3,
              "right_elbow_joint": 0.6, "left_shoulder_pitch_joint": -1.4}  # fmt: skip
    return StrokeScript(name, "jump_smash", (
        _ready(0.0), _ready(0.2),
        Key(t_crouch, racket_p_S_m=(-0.15, -0.28, 1.35), racket_tol_m=0.05, pelvis_z_m=0.62,
            posture={**CROUCH, **arm_up, "waist_yaw_joint": -0.4}),
        Key(t_takeoff, racket_p_S_m=(-0.35, -0.3, 1.5), racket_tol_m=0.06, pelvis_z_m=0.7,
            posture={**EXTENDED, **arm_up, "waist_yaw_joint": -0.3}),
        Key(t_hit, left=None, right=None, racket_p_S_m=hit_p, face="+z", hit=True,
            pelvis_z_m=0.9, posture={**EXTENDED, "waist_yaw_joint": 0.0}),
        Key(t_land, racket_p_S_m=(0.45, 0.0, 1.1), racket_tol_m=0.08, pelvis_z_m=0.7,
            posture={**EXTENDED, "waist_yaw_joint": 0.35}),
        Key(round(t_land + 0.3, 2), racket_p_S_m=(0.3, 0.0, 0.85), racket_tol_m=0.08,
            pelvis_z_m=0.64, posture={**CROUCH, "waist_yaw_joint": 0.2}),
        _back(t_end - 0.2), _back(t_end),
    ))  # fmt: skip


def default_scripts() -> tuple[StrokeScript, ...]:
    """The project's dataset: 10 clips over the four labels, each 1.9-3.2 s."""
    fh_mid = _forehand("forehand_drive", hit_p=(0.35, -0.42, 1.15), back_p=(-0.25, -0.45, 1.25),
                       follow_p=(0.35, 0.15, 1.3))  # fmt: skip
    fh_high = _forehand("forehand_clear", hit_p=(0.15, -0.3, 1.75), back_p=(-0.35, -0.35, 1.4),
                        follow_p=(0.45, -0.05, 1.2))  # fmt: skip
    fh_low = _forehand("forehand_lift", hit_p=(0.4, -0.45, 0.8), back_p=(-0.15, -0.5, 0.9),
                       follow_p=(0.4, -0.05, 1.3), pelvis_z=0.68)  # fmt: skip
    bh_mid = _backhand("backhand_drive", hit_p=(0.32, 0.15, 1.1), back_p=(-0.1, 0.25, 1.25),
                       follow_p=(0.35, -0.35, 1.3))  # fmt: skip
    bh_low = _backhand("backhand_lift", hit_p=(0.35, 0.12, 0.85), back_p=(-0.05, 0.25, 1.0),
                       follow_p=(0.4, -0.3, 1.2), pelvis_z=0.68)  # fmt: skip
    js_a = _jump_smash("jump_smash_centre", hit_p=(0.2, -0.22, 2.05))
    js_b = _jump_smash("jump_smash_wide", hit_p=(0.25, -0.35, 1.9), t_takeoff=0.8,
                       flight_s=0.28)  # fmt: skip

    # Chasse to the right (right foot out, left foot follows, right foot out again), forehand,
    # then the same steps back. The feet stay at most 0.40 m apart: with the CoM held over the
    # stance sole while the other foot swings, a wider step is out of the leg's reach.
    r1, l1 = FootPlacement(-0.03, -0.25), FootPlacement(-0.03, -0.05)
    r2 = FootPlacement(-0.03, -0.45)
    step_r = StrokeScript("footwork_chasse_forehand", "footwork", (
        _ready(0.0), _ready(0.2), _ready(0.44),
        _ready(0.76, right=r1, pelvis_z_m=0.7),
        _ready(1.0, right=r1, pelvis_z_m=0.7),
        _ready(1.3, left=l1, right=r1, pelvis_z_m=0.7),
        _ready(1.54, left=l1, right=r1, pelvis_z_m=0.7),
        Key(1.86, left=l1, right=r2, racket_p_S_m=(-0.2, -0.75, 1.2), racket_tol_m=0.05,
            pelvis_z_m=0.7, posture={"waist_yaw_joint": -0.5}),
        Key(2.0, left=l1, right=r2, racket_p_S_m=(0.3, -0.75, 1.1), face="+z", hit=True,
            pelvis_z_m=0.7),
        Key(2.14, left=l1, right=r2, racket_p_S_m=(0.35, -0.3, 1.25), racket_tol_m=0.05,
            pelvis_z_m=0.7, posture={"waist_yaw_joint": 0.4}),
        _ready(2.5, left=l1, right=r2, pelvis_z_m=0.7),
        _ready(2.82, left=l1, right=r1, pelvis_z_m=0.7),
        _ready(3.06, left=l1, right=r1, pelvis_z_m=0.7),
        _ready(3.36, right=r1, pelvis_z_m=0.7),
        _ready(3.6, right=r1, pelvis_z_m=0.7),
        _ready(3.92), _back(4.2), _back(4.5),
    ))  # fmt: skip

    # The mirror image to the left with a backhand.
    l1m, r1m = FootPlacement(-0.03, 0.25), FootPlacement(-0.03, 0.05)
    l2m = FootPlacement(-0.03, 0.45)
    step_l = StrokeScript("footwork_chasse_backhand", "footwork", (
        _ready(0.0), _ready(0.2), _ready(0.44),
        _ready(0.76, left=l1m, pelvis_z_m=0.7),
        _ready(1.0, left=l1m, pelvis_z_m=0.7),
        _ready(1.3, left=l1m, right=r1m, pelvis_z_m=0.7),
        _ready(1.54, left=l1m, right=r1m, pelvis_z_m=0.7),
        Key(1.86, left=l2m, right=r1m, racket_p_S_m=(-0.05, 0.45, 1.2), racket_tol_m=0.05,
            pelvis_z_m=0.7, posture={"waist_yaw_joint": 0.5}),
        Key(2.0, left=l2m, right=r1m, racket_p_S_m=(0.32, 0.4, 1.05), face="-z", hit=True,
            pelvis_z_m=0.7),
        Key(2.14, left=l2m, right=r1m, racket_p_S_m=(0.35, -0.05, 1.25), racket_tol_m=0.05,
            pelvis_z_m=0.7, posture={"waist_yaw_joint": -0.4}),
        _ready(2.5, left=l2m, right=r1m, pelvis_z_m=0.7),
        _ready(2.82, left=l1m, right=r1m, pelvis_z_m=0.7),
        _ready(3.06, left=l1m, right=r1m, pelvis_z_m=0.7),
        _ready(3.36, left=l1m, pelvis_z_m=0.7),
        _ready(3.6, left=l1m, pelvis_z_m=0.7),
        _ready(3.92), _back(4.2), _back(4.5),
    ))  # fmt: skip

    # Forward lunge with the right foot and a low forehand lift, then back to the ready stance.
    r_lunge = FootPlacement(0.32, -0.28, -0.3)
    lunge = StrokeScript("footwork_lunge_lift", "footwork", (
        _ready(0.0), _ready(0.2), _ready(0.5),
        Key(1.06, right=r_lunge, racket_p_S_m=(0.15, -0.6, 0.95), racket_tol_m=0.05,
            pelvis_z_m=0.64, posture={**CROUCH, "waist_yaw_joint": -0.3}),
        Key(1.2, right=r_lunge, racket_p_S_m=(0.6, -0.5, 0.75), face="+z", hit=True,
            pelvis_z_m=0.62, posture=CROUCH),
        Key(1.34, right=r_lunge, racket_p_S_m=(0.5, -0.15, 1.15), racket_tol_m=0.06,
            pelvis_z_m=0.64, posture={**CROUCH, "waist_yaw_joint": 0.3}),
        _ready(1.9, right=r_lunge, pelvis_z_m=0.68),
        _back(2.4), _back(2.7),
    ), swing_lift_m=0.05)  # fmt: skip
    return (fh_mid, fh_high, fh_low, bh_mid, bh_low, js_a, js_b, step_r, step_l, lunge)
