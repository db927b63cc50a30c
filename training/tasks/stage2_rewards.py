"""Stage 2 reward terms: small pure functions over batched arrays (N worlds), one per term.

Five groups (``stage2.yaml`` weights each term): pre-contact (the shuttle is on its way and not
yet returned), impact (the policy step of the serve's first racket contact), post-contact (the
returned shuttle), jump (high shuttles) and regularization (penalties, >= 0, subtracted).
Every function returns (N,) floats; masks are bool (N,). Frames: court frame C (+x toward the
opponent, z up); SI units.
"""

from __future__ import annotations

import numpy as np


def _unit(v: np.ndarray, eps: float = 1e-9) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, eps)


def hitting_direction(p_shuttle_C_m: np.ndarray, target_C_m: np.ndarray,
                      elevation_rad: float) -> np.ndarray:  # fmt: skip
    """Unit return direction (N, 3): horizontally from the shuttle toward ``target_C_m``,
    rising at ``elevation_rad``."""
    d = np.asarray(target_C_m, dtype=float)[None, :2] - p_shuttle_C_m[:, :2]
    d = _unit(d)
    c, s = np.cos(elevation_rad), np.sin(elevation_rad)
    return np.concatenate([c * d, np.full((d.shape[0], 1), s)], axis=1)


# -- pre-contact -----------------------------------------------------------------------------
def lateral_alignment(base_y_m: np.ndarray, shuttle_y_m: np.ndarray, offset_m: float,
                      sigma_m2: float, active: np.ndarray) -> np.ndarray:  # fmt: skip
    """exp(-((y_base - y_shuttle) - offset)^2 / sigma) while ``active`` (the incoming shuttle's
    lateral position at the robot, e.g. the serve's aim point), else 0."""
    e = (base_y_m - shuttle_y_m) - offset_m
    return np.where(active, np.exp(-np.square(e) / sigma_m2), 0.0)


def racket_distance(p_racket_C_m: np.ndarray, p_shuttle_C_m: np.ndarray, sigma_m2: float,
                    active: np.ndarray) -> np.ndarray:  # fmt: skip
    """exp(-|p_racket - p_shuttle|^2 / sigma) while ``active``, else 0."""
    d2 = np.sum(np.square(p_racket_C_m - p_shuttle_C_m), axis=-1)
    return np.where(active, np.exp(-d2 / sigma_m2), 0.0)


def racket_direction(v_racket_C_mps: np.ndarray, p_racket_C_m: np.ndarray,
                     p_shuttle_C_m: np.ndarray, hit_dir_C: np.ndarray, radius_m: float,
                     active: np.ndarray) -> np.ndarray:  # fmt: skip
    """max(cos(v_racket, hit direction), 0) while ``active`` and the shuttle is within
    ``radius_m`` of the racket (a swing toward the return, not a wave from afar), else 0."""
    near = np.linalg.norm(p_racket_C_m - p_shuttle_C_m, axis=-1) <= radius_m
    speed = np.linalg.norm(v_racket_C_mps, axis=-1)
    cos = np.sum(_unit(v_racket_C_mps) * hit_dir_C, axis=-1)
    return np.where(active & near & (speed > 1e-6), np.maximum(cos, 0.0), 0.0)


# -- impact ----------------------------------------------------------------------------------
def racket_speed(v_racket_C_mps: np.ndarray, first_hit: np.ndarray,
                 speed_ref_mps: float) -> np.ndarray:  # fmt: skip
    """min(|v_racket at contact| / speed_ref, 1) on the serve's first contact, else 0."""
    s = np.linalg.norm(v_racket_C_mps, axis=-1) / speed_ref_mps
    return np.where(first_hit, np.minimum(s, 1.0), 0.0)


def face_alignment(face_normal_C: np.ndarray, return_dir_C: np.ndarray,
                   first_hit: np.ndarray) -> np.ndarray:  # fmt: skip
    """max(cos(face normal, return direction), 0) on the first contact, else 0 (the normal on
    the side the shuttle came from: the direction the face pushes it)."""
    cos = np.sum(_unit(face_normal_C) * return_dir_C, axis=-1)
    return np.where(first_hit, np.maximum(cos, 0.0), 0.0)


# -- post-contact ----------------------------------------------------------------------------
def toward_opponent(v_exit_C_mps: np.ndarray, first_hit: np.ndarray,
                    speed_ref_mps: float) -> np.ndarray:  # fmt: skip
    """min(max(v_exit_x, 0) / speed_ref, 1) on the first contact: the return flies toward the
    opponent (+x) with forward speed."""
    return np.where(first_hit, np.clip(v_exit_C_mps[:, 0] / speed_ref_mps, 0.0, 1.0), 0.0)


def clears_net(net_crossed: np.ndarray, direction: np.ndarray,
               returned: np.ndarray) -> np.ndarray:  # fmt: skip
    """1 in the step a returned shuttle passes the net plane toward the opponent (not in it)."""
    return (net_crossed & (direction > 0) & returned).astype(float)


def lands_in(landed: np.ndarray, landing_p_C_m: np.ndarray, returned: np.ndarray,
             length_m: float, width_m: float) -> np.ndarray:  # fmt: skip
    """1 in the step a returned shuttle lands in the opponent's singles region
    (0 < x <= length, |y| <= width / 2)."""
    x, y = landing_p_C_m[:, 0], landing_p_C_m[:, 1]
    inside = (x > 0.0) & (x <= length_m) & (np.abs(y) <= 0.5 * width_m)
    return (landed & returned & inside).astype(float)


# -- jump ------------------------------------------------------------------------------------
def elevated_contact(hit_z_m: np.ndarray, first_hit: np.ndarray, high: np.ndarray,
                     z_ref_m: float, scale_m: float) -> np.ndarray:  # fmt: skip
    """min(max(z_hit - z_ref, 0) / scale, 1) at the first contact with a high shuttle."""
    return np.where(first_hit & high, np.clip((hit_z_m - z_ref_m) / scale_m, 0.0, 1.0), 0.0)


def upward_motion(vz_base_mps: np.ndarray, active_high: np.ndarray,
                  scale_mps: float) -> np.ndarray:  # fmt: skip
    """min(max(v_z of the pelvis, 0) / scale, 1) while a high shuttle is incoming."""
    return np.where(active_high, np.clip(vz_base_mps / scale_mps, 0.0, 1.0), 0.0)


def aerial_strike(foot_contact: np.ndarray, first_hit: np.ndarray,
                  high: np.ndarray) -> np.ndarray:  # fmt: skip
    """1 when the first contact with a high shuttle happens with every foot off the floor."""
    airborne = ~np.any(foot_contact, axis=-1)
    return (airborne & first_hit & high).astype(float)


def needless_jump(foot_contact: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Penalty (>= 0): 1 while every foot is off the floor and no high shuttle is in play."""
    return (~np.any(foot_contact, axis=-1) & ~high).astype(float)


# -- regularization (penalties >= 0) ---------------------------------------------------------
def upright(gravity_B: np.ndarray) -> np.ndarray:
    """|g_xy|^2 of the unit gravity direction in the pelvis frame (0 when upright)."""
    return np.sum(np.square(gravity_B[:, :2]), axis=-1)


def base_height(z_m: np.ndarray, nominal_m: float) -> np.ndarray:
    """(z_pelvis - nominal)^2 (m^2)."""
    return np.square(z_m - nominal_m)


def prolonged_contact(hit: np.ndarray, hits_this_serve: np.ndarray) -> np.ndarray:
    """1 for a racket contact that is not the serve's first (carrying / double-hitting)."""
    return (hit & (hits_this_serve > 1)).astype(float)


def weighted_sum(terms: dict[str, np.ndarray], weights: dict[str, float]) -> np.ndarray:
    """sum_k w_k term_k over the terms named in ``weights``."""
    out = None
    for k, w in weights.items():
        v = w * terms[k]
        out = v if out is None else out + v
    return out
