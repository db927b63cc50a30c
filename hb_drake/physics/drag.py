"""The shuttle's aerodynamics: v' = g - k |v| v (court frame C, SI units).

``drag_acceleration`` and ``drag_force_N`` are the force law (ShuttleAerodynamics applies the
same expression in C++, the MuJoCo rig the force). The shuttle's *flight* is the engines' 1 kHz
step law in ``hb_drake.physics.flight``: every flight in the product is that law or its fast
model.

The RK4 integrator of the continuous ODE below is the textbook flight, kept to measure the law
against (its tests compare it with solve_ivp); no flight in the product uses it. Three entry
points of the same arithmetic: ``rk4_step`` (NumPy, any batch shape), ``rk4_step_rows`` ((B, 3)
rows) and ``rk4_step_xyz`` (plain floats); they agree bit for bit (``tests/test_drag.py``).
"""

from __future__ import annotations

import math

import numpy as np

GRAVITY_C_MPS2 = np.array([0.0, 0.0, -9.81])
_G_Z_MPS2 = -9.81


def _speed(v: np.ndarray) -> np.ndarray:
    # What np.linalg.norm(v, axis=-1, keepdims=True) computes (sqrt of the reduced squares, the
    # same operations, so bit-identical) without its ~3 us of argument handling per call: the
    # estimator makes ~10^5 of these calls per simulated second on 3-vectors.
    return np.sqrt(np.add.reduce(v * v, axis=-1, keepdims=True))


def drag_acceleration(v_C_mps: np.ndarray, k_per_m) -> np.ndarray:
    """Acceleration (m/s^2) of a shuttle moving at ``v_C_mps`` (..., 3) with drag ``k_per_m``
    (scalar or (...,)): g - k |v| v."""
    v = np.asarray(v_C_mps, dtype=float)
    k = np.asarray(k_per_m, dtype=float)[..., None]
    return GRAVITY_C_MPS2 - k * _speed(v) * v


def drag_force_N(v_C_mps: np.ndarray, k_per_m, mass_kg: float) -> np.ndarray:
    """Aerodynamic force (N, excluding gravity) on the shuttle: -m k |v| v."""
    v = np.asarray(v_C_mps, dtype=float)
    return -mass_kg * np.asarray(k_per_m, dtype=float)[..., None] * _speed(v) * v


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


def rk4_step_rows(p_C_m: np.ndarray, v_C_mps: np.ndarray, k_col_per_m: np.ndarray,
                  dt_s: float):  # fmt: skip
    """``rk4_step`` for float arrays p, v (B, 3) and k as a column (B, 1), with no argument
    conversion: the estimator's fit steps a batch of 5 flights ~2400 times per simulated second
    and the conversions were a third of each step."""

    def acc(v):
        return GRAVITY_C_MPS2 - k_col_per_m * np.sqrt(np.add.reduce(v * v, axis=-1,
                                                                   keepdims=True)) * v  # fmt: skip

    half = 0.5 * dt_s
    a1 = acc(v_C_mps)
    v2 = v_C_mps + half * a1
    a2 = acc(v2)
    v3 = v_C_mps + half * a2
    a3 = acc(v3)
    v4 = v_C_mps + dt_s * a3
    a4 = acc(v4)
    p_next = p_C_m + dt_s * (v_C_mps + 2 * v2 + 2 * v3 + v4) / 6.0
    v_next = v_C_mps + dt_s * (a1 + 2 * a2 + 2 * a3 + a4) / 6.0
    return p_next, v_next


def rk4_step_xyz(p, v, k_per_m: float, dt_s: float):
    """``rk4_step`` of one flight on plain floats: p, v are (x, y, z) sequences; returns two
    3-tuples. NumPy's per-call overhead (~1 us an operation) dominates 3-vector arithmetic, and
    the searches that step one flight (plane crossings, the referee's landing) take 30-1000
    steps per call, so this is ~10x faster there. Same operations in the same order as
    ``rk4_step`` (0 - x for the zero gravity components keeps even the sign of zero)."""
    px, py, pz = p
    vx, vy, vz = v
    k = float(k_per_m)
    half = 0.5 * dt_s
    ks = k * math.sqrt(vx * vx + vy * vy + vz * vz)
    a1x, a1y, a1z = 0.0 - ks * vx, 0.0 - ks * vy, _G_Z_MPS2 - ks * vz
    v2x, v2y, v2z = vx + half * a1x, vy + half * a1y, vz + half * a1z
    ks = k * math.sqrt(v2x * v2x + v2y * v2y + v2z * v2z)
    a2x, a2y, a2z = 0.0 - ks * v2x, 0.0 - ks * v2y, _G_Z_MPS2 - ks * v2z
    v3x, v3y, v3z = vx + half * a2x, vy + half * a2y, vz + half * a2z
    ks = k * math.sqrt(v3x * v3x + v3y * v3y + v3z * v3z)
    a3x, a3y, a3z = 0.0 - ks * v3x, 0.0 - ks * v3y, _G_Z_MPS2 - ks * v3z
    v4x, v4y, v4z = vx + dt_s * a3x, vy + dt_s * a3y, vz + dt_s * a3z
    ks = k * math.sqrt(v4x * v4x + v4y * v4y + v4z * v4z)
    a4x, a4y, a4z = 0.0 - ks * v4x, 0.0 - ks * v4y, _G_Z_MPS2 - ks * v4z
    return ((px + dt_s * (vx + 2 * v2x + 2 * v3x + v4x) / 6.0,
             py + dt_s * (vy + 2 * v2y + 2 * v3y + v4y) / 6.0,
             pz + dt_s * (vz + 2 * v2z + 2 * v3z + v4z) / 6.0),
            (vx + dt_s * (a1x + 2 * a2x + 2 * a3x + a4x) / 6.0,
             vy + dt_s * (a1y + 2 * a2y + 2 * a3y + a4y) / 6.0,
             vz + dt_s * (a1z + 2 * a2z + 2 * a3z + a4z) / 6.0))  # fmt: skip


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
