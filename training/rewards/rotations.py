"""Batched quaternion algebra (MuJoCo's w, x, y, z order) for rewards and observations.

Every function takes arrays whose last axis is the quaternion (4) or vector (3) and broadcasts
over leading axes. Quaternions are assumed unit; none of these normalize their inputs except
:func:`quat_normalize`.
"""

from __future__ import annotations

import numpy as np


def quat_normalize(q: np.ndarray) -> np.ndarray:
    """Unit quaternion of the same direction (..., 4)."""
    q = np.asarray(q, dtype=float)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Inverse of a unit quaternion (..., 4)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., :1], -q[..., 1:]], axis=-1)


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b (..., 4): rotation b first, then a."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ], axis=-1)  # fmt: skip


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R(q) v for unit q (..., 4) and v (..., 3)."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * _cross(u, v)
    return v + w * t + _cross(u, t)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # np.cross validates and moves axes on every call: ~5x slower on the small batches here.
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=-1)


def quat_rotate_inverse(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R(q)^T v: a world vector expressed in the frame q describes."""
    return quat_rotate(quat_conjugate(q), v)


def quat_angle(q: np.ndarray) -> np.ndarray:
    """Rotation angle in [0, pi] (rad) of unit quaternions (...,)."""
    q = np.asarray(q, dtype=float)
    # |w| folds q and -q (the same rotation) together.
    w = np.clip(np.abs(q[..., 0]), 0.0, 1.0)
    return 2.0 * np.arccos(w)


def quat_error_angle(q: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """Angle (rad, in [0, pi]) of the rotation taking q_ref to q."""
    return quat_angle(quat_multiply(quat_conjugate(q_ref), q))


def yaw_of(q: np.ndarray) -> np.ndarray:
    """Heading angle (rad) of the frame's x axis projected on the world xy plane."""
    x_axis = quat_rotate(q, np.broadcast_to([1.0, 0.0, 0.0], np.shape(q)[:-1] + (3,)))
    return np.arctan2(x_axis[..., 1], x_axis[..., 0])


def yaw_quat(yaw_rad: np.ndarray) -> np.ndarray:
    """Quaternion of a rotation by yaw_rad about world z (..., 4)."""
    half = 0.5 * np.asarray(yaw_rad, dtype=float)
    zeros = np.zeros_like(half)
    return np.stack([np.cos(half), zeros, zeros, np.sin(half)], axis=-1)


def gravity_in_frame(q: np.ndarray) -> np.ndarray:
    """Unit gravity direction (0, 0, -1)_W expressed in frame q (..., 3): the tilt signal."""
    g = np.broadcast_to([0.0, 0.0, -1.0], np.shape(q)[:-1] + (3,))
    return quat_rotate_inverse(q, g)
