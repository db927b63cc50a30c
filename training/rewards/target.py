"""Hit-target reward terms, active inside the hit window: each exp(-err / sigma) in [0, 1]."""

from __future__ import annotations

import numpy as np

from training.rewards.kernels import exp_kernel
from training.rewards.rotations import quat_rotate


def racket_position(p_W_racket: np.ndarray, p_W_target: np.ndarray, sigma_m2: float) -> np.ndarray:
    """String-bed centre vs target point: err = |p - p_target|^2 (m^2). (N, 3) -> (N,)."""
    return exp_kernel(np.sum(np.square(p_W_racket - p_W_target), axis=-1), sigma_m2)


def racket_velocity(v_W_racket: np.ndarray, v_W_target: np.ndarray,
                    sigma_m2ps2: float) -> np.ndarray:  # fmt: skip
    """String-bed centre velocity vs target velocity: err = |v - v_t|^2 ((m/s)^2).

    Shapes (N, 3) -> (N,).
    """
    return exp_kernel(np.sum(np.square(v_W_racket - v_W_target), axis=-1), sigma_m2ps2)


def face_normal_W(q_W_racket: np.ndarray, face_sign: np.ndarray) -> np.ndarray:
    """The hitting face's outward normal in W (N, 3): +z_R (forehand, sign +1) or -z_R (-1)."""
    z = quat_rotate(q_W_racket, np.broadcast_to([0.0, 0.0, 1.0], np.shape(q_W_racket)[:-1] + (3,)))
    return np.asarray(face_sign, dtype=float)[..., None] * z


def racket_face(q_W_racket: np.ndarray, face_sign: np.ndarray, n_W_target: np.ndarray,
                sigma_rad2: float) -> np.ndarray:  # fmt: skip
    """Face direction vs the target normal: err = angle(n_face, n_target)^2 (rad^2).

    Args:
        q_W_racket: racket body orientation (N, 4), wxyz.
        face_sign: +1 forehand face (+z_R), -1 backhand face (-z_R), (N,).
        n_W_target: desired face normal (N, 3), need not be unit.
    """
    n = face_normal_W(q_W_racket, face_sign)
    t = n_W_target / np.linalg.norm(n_W_target, axis=-1, keepdims=True)
    ang = np.arccos(np.clip(np.sum(n * t, axis=-1), -1.0, 1.0))
    return exp_kernel(np.square(ang), sigma_rad2)
