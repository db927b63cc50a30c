"""A tiny synthetic reference clip for Stage 1 tests (independent of the committed dataset)."""

from __future__ import annotations

import numpy as np

from hb_drake.models import JOINT_NAMES, robot_table
from training.motions.clip import MotionClip


def swing_clip(env_model, num_frames: int = 100, hit_frames: tuple[int, ...] = (60,),
               hit_face: tuple[str, ...] | None = None, name: str = "test_swing") -> MotionClip:
    """Standing in the home posture while the right arm swings (shoulder pitch and elbow),
    hits at ``hit_frames`` (forehand face unless ``hit_face`` says otherwise); pelvis at the
    home height, facing +x."""
    t = np.arange(num_frames) / 50.0
    q = np.tile(robot_table().home_q_rad(), (num_frames, 1))
    sp = JOINT_NAMES.index("right_shoulder_pitch_joint")
    el = JOINT_NAMES.index("right_elbow_joint")
    q[:, sp] += -0.6 * np.sin(2 * np.pi * 0.5 * t)
    q[:, el] += 0.3 * np.sin(2 * np.pi * 0.5 * t)
    home = env_model.home_qpos(-4.0, 0.0, 0.0)
    return MotionClip(name=name, label="forehand", fps=50.0, joint_names=JOINT_NAMES,
                      joint_pos_rad=q, root_pos_C_m=np.tile(home[:3], (num_frames, 1)),
                      root_quat_wxyz=np.tile(home[3:7], (num_frames, 1)),
                      hit_frames=tuple(hit_frames),
                      hit_face=tuple(hit_face or ("+z",) * len(hit_frames)))  # fmt: skip
