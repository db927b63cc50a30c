"""Shuttle flight under gravity and quadratic drag: v' = g - k |v| v (court frame C, SI units).

One implementation used by the Drake ShuttleAerodynamics system, the estimator's prediction, the
serve solver, the verification tools and the MuJoCo training env.
"""

from __future__ import annotations

import numpy as np

GRAVITY_C_MPS2 = np.array([0.0, 0.0, -9.81])


def drag_acceleration(v_C_mps: np.ndarray, k_per_m) -> np.ndarray:
    """Acceleration (m/s^2) of a shuttle moving at ``v_C_mps`` (..., 3) with drag ``k_per_m``
    (scalar or (...,)): g - k |v| v."""
    v = np.asarray(v_C_mps, dtype=float)
    k = np.asarray(k_per_m, dtype=float)[..., None]
    speed = np.linalg.norm(v, axis=-1, keepdims=True)
    return GRAVITY_C_MPS2 - k * speed * v


def drag_force_N(v_C_mps: np.ndarray, k_per_m, mass_kg: float) -> np.ndarray:
    """Aerodynamic force (N, excluding gravity) on the shuttle: -m k |v| v."""
    v = np.asarray(v_C_mps, dtype=float)
    speed = np.linalg.norm(v, axis=-1, keepdims=True)
    return -mass_kg * np.asarray(k_per_m, dtype=float)[..., None] * speed * v


def rk4_step(p_C_m: np.ndarray, v_C_mps: np.ndarray, k_per_m, dt_s: float):
    """One classical Runge-Kutta step of the flight ODE (batched over leading axes).

    Hand-written rather than scipy's solve_ivp because it runs per physics step inside batched
    environments and per estimator tick; ``tests`` check it against solve_ivp.
    """
    a1 = drag_acceleration(v_C_mps, k_per_m)
    v2 = v_C_mps + 0.5 * dt_s * a1
    a2 = drag_acceleration(v2, k_per_m)
    v3 = v_C_mps + 0.5 * dt_s * a2
    a3 = drag_acceleration(v3, k_per_m)
    v4 = v_C_mps + dt_s * a3
    a4 = drag_acceleration(v4, k_per_m)
    p_next = p_C_m + dt_s * (v_C_mps + 2 * v2 + 2 * v3 + v4) / 6.0
    v_next = v_C_mps + dt_s * (a1 + 2 * a2 + 2 * a3 + a4) / 6.0
    return p_next, v_next


def propagate(p0_C_m, v0_C_mps, k_per_m, duration_s: float, dt_s: float = 1e-3):
    """Flight samples from (p0, v0) every ``dt_s`` for ``duration_s``.

    Returns:
        (t (N,), p (N, 3), v (N, 3)) including the initial sample.
    """
    n = int(round(duration_s / dt_s))
    p = np.empty((n + 1, 3))
    v = np.empty((n + 1, 3))
    p[0], v[0] = p0_C_m, v0_C_mps
    for i in range(n):
        p[i + 1], v[i + 1] = rk4_step(p[i], v[i], k_per_m, dt_s)
    return np.arange(n + 1) * dt_s, p, v
