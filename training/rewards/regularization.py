"""Regularization terms: non-negative penalties (0 = nothing to penalize), batched over N."""

from __future__ import annotations

import numpy as np


def action_rate(action: np.ndarray, last_action: np.ndarray) -> np.ndarray:
    """sum_j (a_j - a_prev_j)^2 over the policy's action space. (N, A) -> (N,)."""
    return np.sum(np.square(action - last_action), axis=-1)


def joint_limits(q_rad: np.ndarray, lower_rad: np.ndarray, upper_rad: np.ndarray,
                 soft_fraction: float) -> np.ndarray:  # fmt: skip
    """Distance (rad) beyond the soft limits, summed over joints. (N, J) -> (N,).

    The soft range keeps ``soft_fraction`` of each joint's range about its middle, so the
    penalty starts before the hard stop, where the PD loop would be fighting the limit.
    """
    if not 0.0 < soft_fraction <= 1.0:
        raise ValueError(f"soft_fraction must be in (0, 1], got {soft_fraction}")
    mid = 0.5 * (lower_rad + upper_rad)
    half = 0.5 * (upper_rad - lower_rad) * soft_fraction
    lo, hi = mid - half, mid + half
    return np.sum(np.maximum(lo - q_rad, 0.0) + np.maximum(q_rad - hi, 0.0), axis=-1)


def self_collision_proxy(p_W_a: np.ndarray, p_W_b: np.ndarray,
                         min_distance_m: np.ndarray) -> np.ndarray:  # fmt: skip
    """Sum over point pairs of how far (m) each pair is inside its minimum distance.

    A proxy, not a contact query: the shared MJCF lets robot links collide only with the floor
    and net (so neither engine reports self-contacts), so the task watches a few pairs that
    the strokes bring close (racket vs torso, hand vs hip, foot vs foot). Shapes: points
    (N, P, 3), min distances (P,) -> (N,).
    """
    d = np.linalg.norm(p_W_a - p_W_b, axis=-1)
    return np.sum(np.maximum(np.asarray(min_distance_m) - d, 0.0), axis=-1)


def advance_air_time(air_time_s: np.ndarray, contact: np.ndarray,
                     dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """One policy tick of per-foot air-time bookkeeping (pure: returns new arrays).

    Args:
        air_time_s: time since each foot left the ground (N, F); 0 while in contact.
        contact: foot contact flags now (N, F).
        dt_s: policy period.

    Returns:
        (new air time (N, F), touchdown flags (N, F), air time that ended at touchdown (N, F)).
    """
    contact = np.asarray(contact, dtype=bool)
    airborne_before = air_time_s > 0.0
    flight = air_time_s + dt_s  # a foot that lands this tick was airborne for this tick too
    touchdown = contact & airborne_before
    landed_after_s = np.where(touchdown, flight, 0.0)
    new_air = np.where(contact, 0.0, flight)
    return new_air, touchdown, landed_after_s


def rapid_stepping(touchdown: np.ndarray, landed_after_s: np.ndarray,
                   min_air_time_s: float) -> np.ndarray:  # fmt: skip
    """Sum over feet landing this tick of how much too short (s) their flight was.

    Penalizes stutter steps (a foot lifted and put down again within ``min_air_time_s``),
    which exploit the simulator and look nothing like the reference footwork. (N, F) -> (N,).
    """
    short = np.maximum(min_air_time_s - landed_after_s, 0.0)
    return np.sum(np.where(touchdown, short, 0.0), axis=-1)
