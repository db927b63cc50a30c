"""Stage 2 feature vectors besides the planner's: the critic's privileged terms and AMP's state.

Both are pure functions of arrays (batched over N); the world wrappers read a
``BatchedWorlds``. Frames: court frame C; heading frame H of the pelvis (yaw only); SI units.
"""

from __future__ import annotations

import numpy as np

from training.rewards.rotations import (
    gravity_in_frame, quat_rotate, quat_rotate_inverse, yaw_quat, yaw_of,
)  # fmt: skip

AMP_FEATURE_DIM = 29 + 29 + 1 + 3 + 3 + 3


def amp_state(joint_pos_rad, joint_vel_radps, pelvis_p_C_m, pelvis_quat_wxyz, racket_p_C_m,
              racket_quat_wxyz) -> np.ndarray:  # fmt: skip
    """AMP's per-frame state (..., 68): joint positions and velocities, pelvis height, gravity
    in the pelvis frame (orientation), racket position and face normal (+z_R) in the pelvis
    heading frame relative to the pelvis."""
    q_H = yaw_quat(yaw_of(pelvis_quat_wxyz))
    rel = quat_rotate_inverse(q_H, racket_p_C_m - pelvis_p_C_m)
    z = np.broadcast_to([0.0, 0.0, 1.0], np.shape(racket_quat_wxyz)[:-1] + (3,))
    normal = quat_rotate_inverse(q_H, quat_rotate(racket_quat_wxyz, z))
    return np.concatenate([joint_pos_rad, joint_vel_radps, pelvis_p_C_m[..., 2:3],
                           gravity_in_frame(pelvis_quat_wxyz), rel, normal], axis=-1)


def amp_features(worlds) -> np.ndarray:
    """:func:`amp_state` of the worlds' current state (N, 68)."""
    return amp_state(worlds.joint_pos_rad, worlds.joint_vel_radps, worlds.root_pos_m,
                     worlds.root_quat_wxyz, worlds.racket_pos_m, worlds.racket_quat_wxyz)


def privileged_features(worlds) -> np.ndarray:
    """The critic's extra terms (N, 35): true shuttle p, v (C), k, in flight, returned, racket
    p, v, racket - shuttle, the serve's aim point (0 before a serve), needs-jump flag, pelvis
    height, pelvis velocity (C), foot contacts."""
    w = worlds
    n = w.num_worlds
    aim = np.nan_to_num(w.serve_target_p_m)
    return np.concatenate([
        w.shuttle_pos_m, w.shuttle_vel_mps, w.shuttle_k_per_m[:, None],
        w.shuttle_in_flight[:, None].astype(float),
        (w.shuttle.hits_this_serve > 0)[:, None].astype(float),
        w.racket_pos_m, w.racket_linvel_mps, w.racket_pos_m - w.shuttle_pos_m, aim,
        w.serve_needs_jump[:, None].astype(float), w.root_pos_m[:, 2:3], w.root_linvel_mps,
        w.foot_contact.astype(float).reshape(n, -1)[:, :2],
    ], axis=1)  # fmt: skip
