"""Reference clips played back for Stage 1: every tracked quantity per frame, precomputed.

For each clip, every frame's qpos (root pose + 29 joints) and a qvel from MuJoCo's own finite
difference (``mj_differentiatePos``, central, one-sided at the ends) are pushed through
``mj_forward`` of the *env's* model, and the tracked bodies' poses and velocities are read from
the very frame sensors the env reads for the robot (``training.env.mj_model``). Robot and
reference quantities therefore share one definition (body frame origin, world-frame velocities),
which a second forward-kinematics code path could not guarantee.

All clips are stacked into (num_clips, T_max, ...) arrays (short clips padded with their last
frame) so per-world lookups are one fancy index: ``ref.body_pos[clip_id, frame]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from training.env.mj_model import NUM_BASE_QPOS, EnvModel
from training.motions.clip import MotionClip

NO_HIT = -1


@dataclass(frozen=True)
class ReferenceMotions:
    """Stacked reference quantities of C clips, T = longest clip's frame count.

    Attributes (world frame W = court frame C; B = tracked bodies in the env's order):
        names: clip names (C,).
        num_frames: (C,) frames per clip.
        fps: frame rate, Hz (= policy rate).
        qpos: (C, T, 36), qvel: (C, T, 35): MuJoCo state of each frame (free-joint angular
            velocity in the pelvis frame, as MuJoCo has it), the episode's initial state.
        joint_pos: (C, T, 29) rad;  joint_vel: (C, T, 29) rad/s.
        root_pos: (C, T, 3) m;  root_quat: (C, T, 4) wxyz;  root_lin_vel: (C, T, 3) m/s.
        body_pos: (C, T, B, 3);  body_quat: (C, T, B, 4);  body_lin_vel, body_ang_vel: (C, T, B, 3).
        hit_frames: (C, K) frame indices t*, NO_HIT padded;  hit_face_sign: (C, K) +1 (+z_R
            forehand face) or -1 (-z_R backhand face).
        racket_index: index of the racket in B.
    """

    names: tuple[str, ...]
    num_frames: np.ndarray
    fps: float
    qpos: np.ndarray
    qvel: np.ndarray
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    root_pos: np.ndarray
    root_quat: np.ndarray
    root_lin_vel: np.ndarray
    body_pos: np.ndarray
    body_quat: np.ndarray
    body_lin_vel: np.ndarray
    body_ang_vel: np.ndarray
    hit_frames: np.ndarray
    hit_face_sign: np.ndarray
    racket_index: int

    @property
    def num_clips(self) -> int:
        return len(self.names)


def _face_signs(clip: MotionClip) -> np.ndarray:
    if clip.hit_face:
        return np.array([1.0 if f == "+z" else -1.0 for f in clip.hit_face])
    # No annotation: the backhand stroke uses the -z_R face, every other stroke the +z_R face.
    return np.full(len(clip.hit_frames), -1.0 if clip.label == "backhand" else 1.0)


def _clip_arrays(env_model: EnvModel, clip: MotionClip) -> dict[str, np.ndarray]:
    m = env_model.model
    lay = env_model.layout
    d = mujoco.MjData(m)
    T = clip.num_frames
    qpos = np.zeros((T, m.nq))
    qpos[:, :3] = clip.root_pos_C_m
    qpos[:, 3:7] = clip.root_quat_wxyz
    qpos[:, NUM_BASE_QPOS:] = clip.joint_pos_rad
    qvel = np.zeros((T, m.nv))
    for i in range(T):
        lo, hi = max(i - 1, 0), min(i + 1, T - 1)
        if hi > lo:
            mujoco.mj_differentiatePos(m, qvel[i], (hi - lo) / clip.fps, qpos[lo], qpos[hi])
    sens = np.zeros((T, m.nsensordata))
    for i in range(T):
        d.qpos[:] = qpos[i]
        d.qvel[:] = qvel[i]
        mujoco.mj_forward(m, d)
        sens[i] = d.sensordata
    return {
        "qpos": qpos, "qvel": qvel, "joint_pos": clip.joint_pos_rad, "joint_vel": qvel[:, 6:],
        "root_pos": qpos[:, :3], "root_quat": qpos[:, 3:7], "root_lin_vel": qvel[:, :3],
        "body_pos": sens[:, lay.body_pos], "body_quat": sens[:, lay.body_quat],
        "body_lin_vel": sens[:, lay.body_linvel], "body_ang_vel": sens[:, lay.body_angvel],
    }  # fmt: skip


def build_reference(env_model: EnvModel, clips: list[MotionClip],
                    policy_rate_hz: float) -> ReferenceMotions:  # fmt: skip
    """Precompute the reference of ``clips`` on ``env_model`` (frame rate must be the policy's)."""
    if not clips:
        raise ValueError("no clips to build a reference from")
    for c in clips:
        if abs(c.fps - policy_rate_hz) > 1e-9:
            raise ValueError(f"clip {c.name!r} is at {c.fps} Hz but the policy runs at "
                             f"{policy_rate_hz} Hz; resample the clip "
                             f"(training.motions)")  # fmt: skip
    if "racket" not in env_model.tracked_bodies:
        raise ValueError("the env must track the 'racket' body")
    per = [_clip_arrays(env_model, c) for c in clips]
    T = max(c.num_frames for c in clips)
    K = max(1, max(len(c.hit_frames) for c in clips))

    def stack(key):
        out = []
        for a in per:
            pad = T - a[key].shape[0]
            out.append(np.concatenate([a[key], np.repeat(a[key][-1:], pad, axis=0)]) if pad else
                       a[key])  # fmt: skip
        return np.stack(out)

    hit_frames = np.full((len(clips), K), NO_HIT, dtype=np.int64)
    signs = np.ones((len(clips), K))
    for i, c in enumerate(clips):
        hit_frames[i, :len(c.hit_frames)] = c.hit_frames
        signs[i, :len(c.hit_frames)] = _face_signs(c)
    return ReferenceMotions(
        names=tuple(c.name for c in clips),
        num_frames=np.array([c.num_frames for c in clips]), fps=float(policy_rate_hz),
        **{k: stack(k) for k in per[0]}, hit_frames=hit_frames, hit_face_sign=signs,
        racket_index=env_model.tracked_bodies.index("racket"))  # fmt: skip
