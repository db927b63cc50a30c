"""Motion-tracking reward terms: each exp(-err / sigma) in [0, 1], batched over N worlds.

Body terms are measured relative to an anchor body (the pelvis) in the anchor's *heading*
(yaw-only) frame, for the robot and the reference each, so a robot that drifted sideways or
turned still earns reward for matching the stroke's shape; absolute drift is what the root terms
measure. Errors are averaged over joints/bodies so one sigma is a per-joint/per-body scale.
"""

from __future__ import annotations

import numpy as np

from training.rewards.kernels import exp_kernel
from training.rewards.rotations import (
    quat_conjugate,
    quat_error_angle,
    quat_multiply,
    quat_rotate_inverse,
    yaw_of,
    yaw_quat,
)


def _sq_norm(d: np.ndarray) -> np.ndarray:
    return np.sum(np.square(d), axis=-1)


def heading_frame(q_W_anchor: np.ndarray) -> np.ndarray:
    """Yaw-only quaternion (..., 4) of the anchor's heading."""
    return yaw_quat(yaw_of(q_W_anchor))


def in_heading_frame(v_W: np.ndarray, q_W_anchor: np.ndarray) -> np.ndarray:
    """World vectors (N, B, 3) expressed in the anchor's heading frame (q_W_anchor (N, 4))."""
    q_H = heading_frame(q_W_anchor)[:, None, :]
    return quat_rotate_inverse(np.broadcast_to(q_H, v_W.shape[:-1] + (4,)), v_W)


def root_position(p_W_root: np.ndarray, p_W_root_ref: np.ndarray, sigma_m2: float) -> np.ndarray:
    """Root (pelvis) position: err = |p - p_ref|^2 (m^2). Shapes (N, 3) -> (N,)."""
    return exp_kernel(_sq_norm(p_W_root - p_W_root_ref), sigma_m2)


def root_orientation(q_W_root: np.ndarray, q_W_root_ref: np.ndarray,
                     sigma_rad2: float) -> np.ndarray:  # fmt: skip
    """Root orientation: err = angle(q_ref^-1 q)^2 (rad^2). Shapes (N, 4) -> (N,)."""
    return exp_kernel(np.square(quat_error_angle(q_W_root, q_W_root_ref)), sigma_rad2)


def root_linear_velocity(v_W_root: np.ndarray, v_W_root_ref: np.ndarray,
                         sigma_m2ps2: float) -> np.ndarray:  # fmt: skip
    """Root linear velocity: err = |v - v_ref|^2 ((m/s)^2). Shapes (N, 3) -> (N,)."""
    return exp_kernel(_sq_norm(v_W_root - v_W_root_ref), sigma_m2ps2)


def joint_position(q_rad: np.ndarray, q_ref_rad: np.ndarray, sigma_rad2: float) -> np.ndarray:
    """Joint positions: err = mean_j (q_j - q_ref_j)^2 (rad^2). Shapes (N, J) -> (N,)."""
    return exp_kernel(np.mean(np.square(q_rad - q_ref_rad), axis=-1), sigma_rad2)


def body_relative_position(p_W_body: np.ndarray, p_W_anchor: np.ndarray, q_W_anchor: np.ndarray,
                           p_W_body_ref: np.ndarray, p_W_anchor_ref: np.ndarray,
                           q_W_anchor_ref: np.ndarray, sigma_m2: float) -> np.ndarray:  # fmt: skip
    """Body positions relative to the anchor, each in its own anchor heading frame.

    err = mean_b |p_H,b - p_H,b_ref|^2 (m^2), p_H,b = R_H^T (p_W,b - p_W,anchor).
    Shapes: bodies (N, B, 3), anchors (N, 3) and (N, 4) -> (N,).
    """
    rel = in_heading_frame(p_W_body - p_W_anchor[:, None, :], q_W_anchor)
    rel_ref = in_heading_frame(p_W_body_ref - p_W_anchor_ref[:, None, :], q_W_anchor_ref)
    return exp_kernel(np.mean(_sq_norm(rel - rel_ref), axis=-1), sigma_m2)


def body_relative_orientation(q_W_body: np.ndarray, q_W_anchor: np.ndarray,
                              q_W_body_ref: np.ndarray, q_W_anchor_ref: np.ndarray,
                              sigma_rad2: float) -> np.ndarray:  # fmt: skip
    """Body orientations in the anchor heading frame: err = mean_b angle^2 (rad^2).

    Shapes: bodies (N, B, 4), anchors (N, 4) -> (N,).
    """
    def rel(q_b, q_a):
        q_H_inv = quat_conjugate(heading_frame(q_a))[:, None, :]
        return quat_multiply(np.broadcast_to(q_H_inv, q_b.shape), q_b)

    ang = quat_error_angle(rel(q_W_body, q_W_anchor), rel(q_W_body_ref, q_W_anchor_ref))
    return exp_kernel(np.mean(np.square(ang), axis=-1), sigma_rad2)


def body_linear_velocity(v_W_body: np.ndarray, q_W_anchor: np.ndarray, v_W_body_ref: np.ndarray,
                         q_W_anchor_ref: np.ndarray, sigma_m2ps2: float) -> np.ndarray:  # fmt: skip
    """Body linear velocities, each in its anchor heading frame: err = mean_b |dv|^2.

    Shapes: (N, B, 3), anchors (N, 4) -> (N,).
    """
    d = in_heading_frame(v_W_body, q_W_anchor) - in_heading_frame(v_W_body_ref, q_W_anchor_ref)
    return exp_kernel(np.mean(_sq_norm(d), axis=-1), sigma_m2ps2)


def body_angular_velocity(w_W_body: np.ndarray, q_W_anchor: np.ndarray, w_W_body_ref: np.ndarray,
                          q_W_anchor_ref: np.ndarray,
                          sigma_rad2ps2: float) -> np.ndarray:  # fmt: skip
    """Body angular velocities, each in its anchor heading frame: err = mean_b |dw|^2.

    Shapes: (N, B, 3), anchors (N, 4) -> (N,).
    """
    d = in_heading_frame(w_W_body, q_W_anchor) - in_heading_frame(w_W_body_ref, q_W_anchor_ref)
    return exp_kernel(np.mean(_sq_norm(d), axis=-1), sigma_rad2ps2)
