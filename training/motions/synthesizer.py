"""Synthesize reference strokes from keyframe scripts with Drake InverseKinematics.

Pipeline per clip (see ``strokes.py`` for the scripts):

1. Contact schedule. Between two keys a foot is *planted* (same placement at both), *swinging*
   (placements differ: the foot follows a minimum-jerk path with a lift bump, sole flat) or
   *airborne* (a key has no placement; jumps have both feet airborne). A run of airborne keys is
   a flight phase bracketed by a take-off and a landing key.
2. Keyframe poses. Each key is a whole-body IK problem (``pose_ik.solve_pose``): planted feet at
   their exact poses, the CoM inside the support polygon of the feet that stay planted on both
   sides of the key (so a foot is unloaded before it lifts and loaded only after it lands), the
   racket centre in a box and, at hits, the forehand (+z_R) or backhand (-z_R) face normal near
   the nominal hit direction. Airborne keys put the CoM on the ballistic parabola between the
   take-off and landing CoMs.
3. Interpolation. Joint angles and root position by shape-preserving cubics
   (``scipy.interpolate.PchipInterpolator``: no overshoot, so the joint limits the keys satisfy
   hold in between), root orientation by ``scipy.spatial.transform.RotationSpline``.
4. Projection. Each 50 Hz frame between keys is projected back onto the contact constraints by
   IK, closest to the interpolated pose: planted feet exactly still, swing feet on their path,
   CoM inside the support polygon (balance), in flight the CoM exactly ballistic, and in the
   push-off and landing phases the CoM height on a cubic that meets the flight's take-off and
   touch-down vertical velocities.
5. Checks. Joint position limits (IK bounds) and joint velocity limits (finite differences
   against ``robot_table().velocity_limits_radps()``); a clip that breaks one is an error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicHermiteSpline, PchipInterpolator
from scipy.spatial.transform import Rotation, RotationSpline

from hb_drake.models.robot_table import JOINT_NAMES, robot_table

from training.motions.clip import CLIP_FPS, MotionClip
from training.motions.forward_kinematics import ClipPlant, clip_plant
from training.motions.pose_ik import (
    PoseSpec, default_weights, foot_pose_on_floor, solve_pose, support_polygon_halfspaces,
)  # fmt: skip
from training.motions.strokes import (
    CLIP_STANCE_CENTRE_C_M, READY_POSTURE, FootPlacement, Key, StrokeScript,
)  # fmt: skip

GRAVITY_MPS2 = 9.81
# Largest allowed |joint velocity| / velocity limit over a clip (a margin under the hardware
# limit so a tracking policy has headroom).
VELOCITY_LIMIT_FRACTION = 0.9

PLANTED, SWING, AIR = "planted", "swing", "air"
# Keys after the first pull the arms (joints without a posture hint) toward the previous key's
# solution (weight ARM_CONTINUITY, the rest toward the ready posture), so consecutive keys stay on
# one arm branch. Measured over the dataset: 1.0 gives the smoothest racket motion (RMS racket
# acceleration 60 m/s^2, vs 64 with 0.5 and racket whips to 17 m/s with 0.0).
ARM_CONTINUITY = 1.0
# The racket centre keeps at least this much clearance from the body's collision primitives, m
# (the string bed's 0.1 m radius is not covered: the centre, not the rim, is kept out).
RACKET_CLEARANCE_M = 0.05
CONTINUITY_PREFIXES = ("left_shoulder", "left_elbow", "left_wrist", "right_shoulder",
                       "right_elbow", "right_wrist")  # fmt: skip


class SynthesisError(RuntimeError):
    """A script that cannot be turned into a valid clip (the message says where and why)."""


@dataclass(frozen=True)
class _Flight:
    takeoff: int  # key index
    landing: int  # key index


def _frame_of(t_s: float) -> int:
    i = int(round(t_s * CLIP_FPS))
    if abs(i / CLIP_FPS - t_s) > 1e-6:
        raise SynthesisError(f"key time {t_s} s is not on the {CLIP_FPS:g} Hz frame grid")
    return i


def _placement(key: Key, foot: int) -> FootPlacement | None:
    return key.left if foot == 0 else key.right


def _foot_X(p: FootPlacement, lift_m: float = 0.0):
    sx, sy = CLIP_STANCE_CENTRE_C_M
    return foot_pose_on_floor(sx + p.x_m, sy + p.y_m, p.yaw_rad, lift_m)


def _to_C(p_S) -> np.ndarray:
    sx, sy = CLIP_STANCE_CENTRE_C_M
    return np.asarray(p_S, dtype=float) + np.array([sx, sy, 0.0])


class _Schedule:
    """Contact states per segment (between key k and k+1) and flight phases."""

    def __init__(self, script: StrokeScript):
        keys = script.keys
        self.keys = keys
        self.frames = [_frame_of(k.t_s) for k in keys]
        if self.frames[0] != 0 or any(b <= a for a, b in zip(self.frames, self.frames[1:])):
            raise SynthesisError(f"{script.name}: keys must start at 0 s and increase in time")
        for k in keys:
            if (k.left is None) != (k.right is None):
                raise SynthesisError(f"{script.name}: key at {k.t_s} s has one foot airborne; "
                                     "only two-foot jumps are supported")  # fmt: skip
        self.seg = []
        for a, b in zip(keys, keys[1:]):
            states = []
            for f in (0, 1):
                pa, pb = _placement(a, f), _placement(b, f)
                states.append(AIR if pa is None or pb is None else PLANTED if pa == pb else SWING)
            self.seg.append(tuple(states))
        self.flights: list[_Flight] = []
        k = 0
        while k < len(keys):
            if keys[k].left is None:
                start = k
                while k < len(keys) and keys[k].left is None:
                    k += 1
                if start == 0 or k == len(keys):
                    raise SynthesisError(f"{script.name}: a flight must have take-off and "
                                         "landing keys with planted feet")  # fmt: skip
                self.flights.append(_Flight(start - 1, k))
            k += 1

    def is_flight_seg(self, s: int) -> bool:
        return self.seg[s] == (AIR, AIR)

    def key_support(self, k: int) -> list[int]:
        """Feet that carry weight at key k: placed there and planted in every adjacent
        non-flight segment."""
        adj = [s for s in (k - 1, k) if 0 <= s < len(self.seg) and not self.is_flight_seg(s)]
        return [f for f in (0, 1) if _placement(self.keys[k], f) is not None
                and all(self.seg[s][f] == PLANTED for s in adj)]  # fmt: skip

    def flight_of_key(self, k: int) -> _Flight | None:
        for fl in self.flights:
            if fl.takeoff < k < fl.landing:
                return fl
        return None


def _nominal_q(cp: ClipPlant, key: Key, support_xy: np.ndarray,
               q_template: np.ndarray) -> np.ndarray:
    q = q_template.copy()
    joints = np.zeros(len(JOINT_NAMES))
    posture = {**READY_POSTURE, **key.posture}
    for i, n in enumerate(JOINT_NAMES):
        joints[i] = posture.get(n, 0.0)
    lo, hi = robot_table().joint_lower_rad(), robot_table().joint_upper_rad()
    q[cp.q_joint_idx] = np.clip(joints, lo, hi)
    q[cp.q_base_idx[4:]] = [support_xy[0], support_xy[1], key.pelvis_z_m]
    w, x, y, z = Rotation.from_euler("z", key.pelvis_yaw_rad).as_quat(scalar_first=True)
    q[cp.q_base_idx[:4]] = [w, x, y, z]
    return q


def _ballistic_com(c0: np.ndarray, c1: np.ndarray, t0: float, t1: float, t: float) -> np.ndarray:
    """CoM at time t on the free-flight parabola from c0 at t0 to c1 at t1 (gravity -z)."""
    s = (t - t0) / (t1 - t0)
    c = c0 + s * (c1 - c0)
    c[2] += 0.5 * GRAVITY_MPS2 * (t - t0) * (t1 - t)
    return c


def _ballistic_vz(c0: np.ndarray, c1: np.ndarray, t0: float, t1: float, t: float) -> float:
    return (c1[2] - c0[2]) / (t1 - t0) + 0.5 * GRAVITY_MPS2 * ((t1 - t) - (t - t0))


def _swing_pose(pa: FootPlacement, pb: FootPlacement, s: float, lift_m: float):
    """Foot pose at phase s in [0, 1] of a swing: minimum-jerk in the plane, lift bump in z."""
    m = 10 * s**3 - 15 * s**4 + 6 * s**5
    blend = FootPlacement(pa.x_m + m * (pb.x_m - pa.x_m), pa.y_m + m * (pb.y_m - pa.y_m),
                          pa.yaw_rad + m * (pb.yaw_rad - pa.yaw_rad))  # fmt: skip
    return _foot_X(blend, lift_m * 16.0 * s**2 * (1.0 - s) ** 2)


def _com(cp: ClipPlant, q: np.ndarray) -> np.ndarray:
    ctx = cp.new_context()
    cp.plant.SetPositions(ctx, q)
    return cp.plant.CalcCenterOfMassPositionInWorld(ctx)


def _add_keepout(cp: ClipPlant, spec: PoseSpec) -> None:
    """Keep the racket centre out of the body (the shared keep-out spheres of the racket IK:
    every robot collision primitive except the racket arm's)."""
    from hb_drake.kinematics.racket_ik import body_keepout_spheres

    spec.racket_keepout = tuple(body_keepout_spheres(cp.plant, cp.handles))
    spec.racket_clearance_m = RACKET_CLEARANCE_M


def solve_keyframes(script: StrokeScript,
                    cp: ClipPlant | None = None) -> tuple[_Schedule, list[np.ndarray]]:
    """The whole-body configuration (plant q) of every key of ``script``."""
    cp = cp or clip_plant()
    sch = _Schedule(script)
    weights = default_weights(cp, root_pos=2.0, root_rot=5.0, legs=1.0, waist=2.0, arms=1.0)
    q_template = cp.q_of(np.zeros(len(JOINT_NAMES)), np.zeros(3), [1.0, 0, 0, 0])
    qs: list[np.ndarray | None] = [None] * len(script.keys)

    def spec_of(k: int) -> tuple[PoseSpec, np.ndarray]:
        key = script.keys[k]
        spec = PoseSpec()
        for f in (0, 1):
            p = _placement(key, f)
            if p is None:
                spec.airborne_feet += (f,)
            else:
                spec.foot_poses[f] = _foot_X(p)
        support = sch.key_support(k)
        if support:
            spec.com_halfspaces = support_polygon_halfspaces([spec.foot_poses[f] for f in support])
            xy = np.mean([spec.foot_poses[f].translation()[:2] for f in support], axis=0)
        else:
            xy = None
        if key.racket_p_S_m is not None:
            spec.racket_p_C_m = _to_C(key.racket_p_S_m)
            spec.racket_tol_m = key.racket_tol_m
        if key.face is not None:
            spec.face = key.face
            spec.face_dir_C = key.face_direction_C(spec.racket_p_C_m[2])
            spec.face_tol_deg = key.face_tol_deg
        return spec, xy

    guess = None
    keys = script.keys
    order = [k for k in range(len(script.keys)) if sch.flight_of_key(k) is None]
    order += [k for k in range(len(script.keys)) if sch.flight_of_key(k) is not None]
    copies = [k for k in range(len(keys)) if keys[k].copy_pose_of is not None]
    order = [k for k in order if k not in copies]
    for k in order:
        spec, xy = spec_of(k)
        _add_keepout(cp, spec)
        fl = sch.flight_of_key(k)
        if fl is not None:
            c0, c1 = _com(cp, qs[fl.takeoff]), _com(cp, qs[fl.landing])
            spec.com_point_m = _ballistic_com(c0, c1, script.keys[fl.takeoff].t_s,
                                              script.keys[fl.landing].t_s, script.keys[k].t_s)
            xy = spec.com_point_m[:2]
            guess = qs[fl.takeoff].copy()
            guess[cp.q_base_idx[6]] += spec.com_point_m[2] - c0[2]
        q_nom = _nominal_q(cp, script.keys[k], xy, q_template)
        prev = next((qs[j] for j in range(k - 1, -1, -1) if qs[j] is not None), None)
        if prev is not None and ARM_CONTINUITY > 0:
            hinted = {**script.keys[k].posture}
            for i, n in enumerate(JOINT_NAMES):
                if n.startswith(CONTINUITY_PREFIXES) and n not in hinted:
                    qi = cp.q_joint_idx[i]
                    q_nom[qi] = ARM_CONTINUITY * prev[qi] + (1 - ARM_CONTINUITY) * q_nom[qi]
        if guess is None:
            guess = q_nom
        qs[k] = solve_pose(cp, spec, q_nom, guess, weights,
                           what=f"{script.name} key {k} (t={script.keys[k].t_s} s)")  # fmt: skip
        guess = qs[k]
    for k in copies:
        src = keys[k].copy_pose_of
        if not (0 <= src < k) or keys[src].copy_pose_of is not None:
            raise SynthesisError(f"{script.name}: key {k} copies key {src}, which must be an "
                                 "earlier key that is not itself a copy")  # fmt: skip
        if (keys[k].left, keys[k].right) != (keys[src].left, keys[src].right):
            raise SynthesisError(f"{script.name}: key {k} copies key {src} but its feet differ")
        spec, _ = spec_of(k)
        com = _com(cp, qs[src])
        if spec.com_halfspaces is not None:
            A, b = spec.com_halfspaces
            if np.any(A @ com[:2] > b + 1e-9):
                raise SynthesisError(f"{script.name}: key {k} copies key {src}, whose CoM is "
                                     "outside this key's support polygon")  # fmt: skip
        qs[k] = qs[src].copy()
    return sch, qs


def _segment_specs(cp: ClipPlant, script: StrokeScript, sch: _Schedule, qs, times: np.ndarray):
    """PoseSpec and planted flags for every frame strictly between keys."""
    specs: dict[int, PoseSpec] = {}
    planted = np.zeros((len(times), 2), dtype=bool)
    keys = script.keys
    coms = [_com(cp, q) for q in qs]
    # CoM-height profiles over the segments before a take-off and after a landing.
    z_profiles = {}
    for fl in sch.flights:
        t0, t1 = keys[fl.takeoff].t_s, keys[fl.landing].t_s
        c0, c1 = coms[fl.takeoff], coms[fl.landing]
        s_pre, s_post = fl.takeoff - 1, fl.landing
        if s_pre >= 0:
            ta = keys[s_pre].t_s
            z_profiles[s_pre] = CubicHermiteSpline(
                [ta, t0], [coms[s_pre][2], c0[2]], [0.0, _ballistic_vz(c0, c1, t0, t1, t0)])
        if s_post < len(sch.seg):
            tb = keys[s_post + 1].t_s
            z_profiles[s_post] = CubicHermiteSpline(
                [t1, tb], [c1[2], coms[s_post + 1][2]], [_ballistic_vz(c0, c1, t0, t1, t1), 0.0])
    for k, fr in enumerate(sch.frames):
        for f in (0, 1):
            planted[fr, f] = _placement(keys[k], f) is not None
    for s, states in enumerate(sch.seg):
        ka, kb = keys[s], keys[s + 1]
        for i in range(sch.frames[s] + 1, sch.frames[s + 1]):
            t = times[i]
            spec = PoseSpec()
            support = []
            for f in (0, 1):
                if states[f] == PLANTED:
                    spec.foot_poses[f] = _foot_X(_placement(ka, f))
                    planted[i, f] = True
                    support.append(f)
                elif states[f] == SWING:
                    phase = (t - ka.t_s) / (kb.t_s - ka.t_s)
                    spec.foot_poses[f] = _swing_pose(_placement(ka, f), _placement(kb, f), phase,
                                                     script.swing_lift_m)  # fmt: skip
                else:
                    spec.airborne_feet += (f,)
            if sch.is_flight_seg(s):
                fl = next(fl for fl in sch.flights if fl.takeoff <= s < fl.landing)
                spec.com_point_m = _ballistic_com(coms[fl.takeoff], coms[fl.landing],
                                                  keys[fl.takeoff].t_s, keys[fl.landing].t_s, t)
            else:
                spec.com_halfspaces = support_polygon_halfspaces(
                    [spec.foot_poses[f] for f in support])
                if s in z_profiles:
                    spec.com_z_m = float(z_profiles[s](t))
            _add_keepout(cp, spec)
            specs[i] = spec
    return specs, planted


def _interpolate(cp: ClipPlant, sch: _Schedule, qs, times: np.ndarray) -> np.ndarray:
    """Nominal q at every frame: PCHIP joints/root position, RotationSpline root orientation."""
    t_keys = np.array(sch.frames) / CLIP_FPS
    Q = np.array(qs)
    out = np.repeat(Q[:1], len(times), axis=0)
    lin = np.concatenate([cp.q_joint_idx, cp.q_base_idx[4:]])
    out[:, lin] = PchipInterpolator(t_keys, Q[:, lin], axis=0)(times)
    rots = Rotation.from_quat(Q[:, cp.q_base_idx[:4]], scalar_first=True)
    quat = RotationSpline(t_keys, rots)(times).as_quat(scalar_first=True)
    out[:, cp.q_base_idx[:4]] = quat
    return out


def synthesize_clip(script: StrokeScript, progress=None,
                    velocity_fraction: float = VELOCITY_LIMIT_FRACTION) -> MotionClip:
    """Build the clip of ``script`` (see the module docstring). ``progress``: a callable
    ``progress(n)`` told each time n more frames are done (e.g. a tqdm bar's ``update``)."""
    cp = clip_plant()
    sch, qs = solve_keyframes(script, cp)
    n_frames = sch.frames[-1] + 1
    times = np.arange(n_frames) / CLIP_FPS
    q_nom = _interpolate(cp, sch, qs, times)
    specs, planted = _segment_specs(cp, script, sch, qs, times)
    weights = default_weights(cp)
    q_out = np.zeros_like(q_nom)
    key_at = {fr: k for k, fr in enumerate(sch.frames)}
    guess = qs[0]
    for i in range(n_frames):
        if i in key_at:
            q_out[i] = qs[key_at[i]]
        else:
            q_out[i] = solve_pose(cp, specs[i], q_nom[i], guess, weights,
                                  what=f"{script.name} frame {i}")  # fmt: skip
        guess = q_out[i]
        if progress is not None:
            progress(1)
    joints = q_out[:, cp.q_joint_idx]
    root_p = q_out[:, cp.q_base_idx[4:]]
    quat = q_out[:, cp.q_base_idx[:4]]
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    for i in range(1, n_frames):
        if quat[i] @ quat[i - 1] < 0:
            quat[i] = -quat[i]
    clip = MotionClip(
        name=script.name, label=script.label, fps=CLIP_FPS, joint_names=JOINT_NAMES,
        joint_pos_rad=joints, root_pos_C_m=root_p, root_quat_wxyz=quat,
        hit_frames=tuple(fr for k, fr in enumerate(sch.frames) if script.keys[k].hit),
        foot_planted=planted,
        hit_face=tuple(script.keys[k].face for k in range(len(script.keys)) if script.keys[k].hit),
    )  # fmt: skip
    check_limits(clip, velocity_fraction)
    return clip


def joint_velocity_ratio(clip: MotionClip) -> np.ndarray:
    """(T-1, 29) |forward-difference joint velocity| / velocity limit."""
    v = np.diff(clip.joint_pos_rad, axis=0) * clip.fps
    return np.abs(v) / robot_table().velocity_limits_radps()


def check_limits(clip: MotionClip, fraction: float = VELOCITY_LIMIT_FRACTION) -> None:
    """Raise :class:`SynthesisError` if a joint leaves its range or moves faster than
    ``fraction`` of its velocity limit."""
    table = robot_table()
    lo, hi = table.joint_lower_rad(), table.joint_upper_rad()
    tol = 1e-6
    bad = np.nonzero(np.any((clip.joint_pos_rad < lo - tol) | (clip.joint_pos_rad > hi + tol),
                            axis=0))[0]  # fmt: skip
    if len(bad):
        raise SynthesisError(f"{clip.name}: joints out of range: {[JOINT_NAMES[i] for i in bad]}")
    ratio = joint_velocity_ratio(clip)
    if ratio.max() > fraction:
        i, j = np.unravel_index(np.argmax(ratio), ratio.shape)
        raise SynthesisError(f"{clip.name}: {JOINT_NAMES[j]} at frame {i} moves at "
                             f"{ratio[i, j]:.2f} x its velocity limit (allowed {fraction})")
