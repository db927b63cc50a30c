"""The shuttle's flight: the physics engines' step law, the one definition of a free flight.

Both engines advance the free shuttle by one semi-implicit (symplectic) Euler step per physics
step h (1 kHz: ``LAW_STEP_S``, ``config.sim.time_step_s``), with the drag sampled from the
step-start state (court frame C, SI units):

    a_n     = g - k |v_n| v_n                  (``hb_drake.physics.drag.drag_acceleration``)
    v_{n+1} = v_n + h a_n
    p_{n+1} = p_n + h v_{n+1}

Drake: the discrete MultibodyPlant samples its applied generalized-force input (ShuttleAerodynamics
reads the step-start instance state) and integrates v then q with the new v. MuJoCo: the drag
is computed from the step-start qvel between ``mj_step1`` and ``mj_step2`` and the Euler
integrator does the same. State n belongs to time t_0 + n h (a launch stamped t_0 sits on a step
boundary); within a step the path is the straight segment p_n -> p_{n+1} (``law_state_at``).

The law:
    ``law_step`` (NumPy, any batch shape), ``law_step_xyz`` (plain floats, one flight),
    ``law_flight`` (the states of n steps), ``law_state_at`` (the state at any time >= 0).

Its fast model, for searches and fits that need a flight over hundreds of milliseconds in a few
evaluations (the estimator, the plane-crossing search, the serve solver, the strike planner):
    ``fast_step`` (NumPy), ``fast_step_rows`` ((B, 3) rows, k as a column) and
    ``fast_step_xyz`` (plain floats): one RK4 step of any length dt of the law's modified
    equation, law state in, law state out; ``law_path_velocity``: the slope of the law's path
    at a step boundary (for interpolating between fast-model nodes).

The modified equation: the law's velocities are explicit Euler on v' = a(v), which follow (to
O(h^3)) the exact flow of v' = a - (h/2) J a + h^2 (J J a / 3 + a''(a, a) / 12), J = da/dv; with
Q = p - (h/2) v - (h^2/12) a(v) the positions obey Q' = v to the same order. For a = g - k|v|v
the right-hand side is a combination of g and v with scalar weights of |v| and v_z alone
(``_modified_weights``), so one fast-model stage costs little more
than an RK4 stage of the continuous ODE. The fast model stays within ~2 um of the law over 1.5 s
at 5 ms steps and 30 m/s, within 0.15 mm at 25 ms (``tests/physics/test_flight.py`` checks the
1 mm bound the planners rely on); docs/shuttle-flight.md gives the law's distance from the
continuous ODE.
"""

from __future__ import annotations

import math

import numpy as np

from hb_drake.physics.drag import GRAVITY_C_MPS2

# The engines' physics step (s): 1 kHz, the reference design's physics rate (the default of
# config.sim.physics_rate_hz). Callers that hold a config pass config.sim.time_step_s.
LAW_STEP_S = 1e-3
_G_Z_MPS2 = float(GRAVITY_C_MPS2[2])


def _speed(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.add.reduce(v * v, axis=-1, keepdims=True))


def _check_step(h_s: float) -> float:
    h = float(h_s)
    if not (math.isfinite(h) and h > 0.0):
        raise ValueError(f"the law's step must be a finite h > 0 s, got {h_s!r}")
    return h


# ---- the law ----------------------------------------------------------------------------------

def law_step(p_C_m, v_C_mps, k_per_m, h_s: float = LAW_STEP_S):
    """One physics step of the law for any batch shape: p, v (..., 3), k scalar or (...,).
    Returns (p_next, v_next)."""
    p = np.asarray(p_C_m, dtype=float)
    v = np.asarray(v_C_mps, dtype=float)
    k = np.asarray(k_per_m, dtype=float)[..., None]
    v1 = v + h_s * (GRAVITY_C_MPS2 - k * _speed(v) * v)
    return p + h_s * v1, v1


def law_step_xyz(p, v, k_per_m: float, h_s: float = LAW_STEP_S):
    """``law_step`` of one flight on plain floats (3-sequences in, two 3-tuples out): the
    per-step searches step one 3-vector, where NumPy's per-call overhead is the whole cost."""
    px, py, pz = p
    vx, vy, vz = v
    hks = h_s * float(k_per_m) * math.sqrt(vx * vx + vy * vy + vz * vz)
    vx, vy, vz = vx - hks * vx, vy - hks * vy, vz + h_s * _G_Z_MPS2 - hks * vz
    return (px + h_s * vx, py + h_s * vy, pz + h_s * vz), (vx, vy, vz)


def law_flight(p0_C_m, v0_C_mps, k_per_m, n_steps: int, h_s: float = LAW_STEP_S):
    """The states of ``n_steps`` law steps from (p0, v0), batched over leading axes.

    Returns:
        (p (n + 1, ..., 3), v (n + 1, ..., 3)): state i at t_0 + i h, the launch state first.
    """
    h = _check_step(h_s)
    n = int(n_steps)
    if n < 0:
        raise ValueError(f"n_steps must be >= 0, got {n_steps}")
    v0 = np.asarray(v0_C_mps, dtype=float)
    p0 = np.broadcast_to(np.asarray(p0_C_m, dtype=float), v0.shape)
    p = np.empty((n + 1,) + v0.shape)
    v = np.empty_like(p)
    p[0], v[0] = p0, v0
    k = np.asarray(k_per_m, dtype=float)
    for i in range(n):
        p[i + 1], v[i + 1] = law_step(p[i], v[i], k, h)
    return p, v


def law_state_at(p0_C_m, v0_C_mps, k_per_m, t_s: float, h_s: float = LAW_STEP_S):
    """The law's state ``t_s`` >= 0 after a launch at (p0, v0), batched over leading axes: the
    whole steps, then the fraction of the next step along its segment (p_n + tau v_{n+1}; the
    velocity is the step's v_{n+1} inside a step)."""
    h = _check_step(h_s)
    t = float(t_s)
    if not (math.isfinite(t) and t >= 0.0):
        raise ValueError(f"t_s must be finite and >= 0, got {t_s!r}")
    n = int(math.floor(t / h + 1e-9))
    tau = max(t - n * h, 0.0)
    v = np.asarray(v0_C_mps, dtype=float)
    p = np.broadcast_to(np.asarray(p0_C_m, dtype=float), v.shape).copy()
    k = np.asarray(k_per_m, dtype=float)
    for _ in range(n):
        p, v = law_step(p, v, k, h)
    if tau > 1e-12 * h:
        _, v1 = law_step(p, v, k, h)
        return p + tau * v1, v1
    return p, v


# ---- the fast model ----------------------------------------------------------------------------

def _modified_acc(v: np.ndarray, k: np.ndarray, h: float) -> np.ndarray:
    """The modified right-hand side for v (..., 3), k broadcastable as (..., 1).

    With s = |v|, the drag along v and g = (0, 0, g_z): sigma = v.a / s = g_z v_z / s - k s^2,
    the part of a across v has |a_perp|^2 = g_z^2 - (g_z v_z / s)^2, and the right-hand side
    alpha a + beta v = alpha g + (beta - alpha k s) v (``_modified_weights``), so a stage needs
    only s and v_z (few NumPy calls: their overhead, not the arithmetic, is the cost)."""
    s = _speed(v)
    inv_s = 1.0 / np.where(s > 0.0, s, 1.0)  # v = 0: the weights multiply a zero v
    u = _G_Z_MPS2 * v[..., 2:3] * inv_s
    alpha, gamma = _modified_weights(s, inv_s, u, k, h)
    return alpha * GRAVITY_C_MPS2 + gamma * v


def _modified_weights(s, inv_s, u, k, h):
    """(alpha, gamma = beta - alpha k s) of the modified right-hand side alpha a + beta v
    (module docstring) from s = |v|, 1/s and u = g_z v_z / s; scalars or arrays. Derivation,
    with J u = -k (s u + (v.u / s) v) and sigma = v.a / s: J a = -k (s a + sigma v),
    J J a = k^2 s^2 a + 3 k^2 s sigma v, a''(a, a) = -k (2 sigma a + |a_perp|^2 / s v)."""
    ks = k * s
    sigma = u - ks * s
    hk = h * k
    alpha = 1.0 + hk * (0.5 * s + h * (ks * s / 3.0 - sigma / 6.0))
    beta = hk * (0.5 * sigma + h * (ks * sigma - (_G_Z_MPS2 * _G_Z_MPS2 - u * u) * inv_s / 12.0))
    return alpha, beta - alpha * ks


def _fast_rk4(p, v, k, dt_s, h):
    c1, c2 = 0.5 * h, h * h / 12.0
    m1 = _modified_acc(v, k, h)
    q = p - c1 * v - c2 * (GRAVITY_C_MPS2 - k * _speed(v) * v)
    half = 0.5 * dt_s
    v2 = v + half * m1
    m2 = _modified_acc(v2, k, h)
    v3 = v + half * m2
    m3 = _modified_acc(v3, k, h)
    v4 = v + dt_s * m3
    m4 = _modified_acc(v4, k, h)
    w = dt_s / 6.0
    q1 = q + w * (v + 2.0 * (v2 + v3) + v4)
    v1 = v + w * (m1 + 2.0 * (m2 + m3) + m4)
    return q1 + c1 * v1 + c2 * (GRAVITY_C_MPS2 - k * _speed(v1) * v1), v1


def fast_step(p_C_m, v_C_mps, k_per_m, dt_s: float, h_s: float = LAW_STEP_S):
    """The law's state ``dt_s`` (any real, also negative or a fraction of h) after (p, v): one
    RK4 step of the modified equation, for any batch shape (k scalar or (...,)). At a whole
    number of law steps it agrees with ``law_flight`` to the fast model's accuracy."""
    p = np.asarray(p_C_m, dtype=float)
    v = np.asarray(v_C_mps, dtype=float)
    k = np.asarray(k_per_m, dtype=float)[..., None]
    return _fast_rk4(p, v, k, float(dt_s), float(h_s))


def fast_step_rows(p_C_m: np.ndarray, v_C_mps: np.ndarray, k_col_per_m: np.ndarray,
                   dt_s: float, h_s: float = LAW_STEP_S):  # fmt: skip
    """``fast_step`` for float arrays p, v (B, 3) and k as a column (B, 1), with no argument
    conversion (the estimator's fit steps a batch of 5 flights thousands of times a second)."""
    return _fast_rk4(p_C_m, v_C_mps, k_col_per_m, dt_s, h_s)


def _modified_acc_xyz(vx, vy, vz, k, h):
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    if s > 0.0:
        inv_s = 1.0 / s
        alpha, gamma = _modified_weights(s, inv_s, _G_Z_MPS2 * vz * inv_s, k, h)
        return gamma * vx, gamma * vy, alpha * _G_Z_MPS2 + gamma * vz
    return 0.0, 0.0, _G_Z_MPS2


def fast_step_xyz(p, v, k_per_m: float, dt_s: float, h_s: float = LAW_STEP_S):
    """``fast_step`` of one flight on plain floats (3-sequences in, two 3-tuples out)."""
    px, py, pz = p
    vx, vy, vz = v
    k, dt, h = float(k_per_m), float(dt_s), float(h_s)
    c1, c2 = 0.5 * h, h * h / 12.0
    ks = k * math.sqrt(vx * vx + vy * vy + vz * vz)
    qx, qy = px - c1 * vx + c2 * ks * vx, py - c1 * vy + c2 * ks * vy
    qz = pz - c1 * vz - c2 * (_G_Z_MPS2 - ks * vz)
    m1x, m1y, m1z = _modified_acc_xyz(vx, vy, vz, k, h)
    half = 0.5 * dt
    v2x, v2y, v2z = vx + half * m1x, vy + half * m1y, vz + half * m1z
    m2x, m2y, m2z = _modified_acc_xyz(v2x, v2y, v2z, k, h)
    v3x, v3y, v3z = vx + half * m2x, vy + half * m2y, vz + half * m2z
    m3x, m3y, m3z = _modified_acc_xyz(v3x, v3y, v3z, k, h)
    v4x, v4y, v4z = vx + dt * m3x, vy + dt * m3y, vz + dt * m3z
    m4x, m4y, m4z = _modified_acc_xyz(v4x, v4y, v4z, k, h)
    w = dt / 6.0
    qx += w * (vx + 2.0 * (v2x + v3x) + v4x)
    qy += w * (vy + 2.0 * (v2y + v3y) + v4y)
    qz += w * (vz + 2.0 * (v2z + v3z) + v4z)
    ux = vx + w * (m1x + 2.0 * (m2x + m3x) + m4x)
    uy = vy + w * (m1y + 2.0 * (m2y + m3y) + m4y)
    uz = vz + w * (m1z + 2.0 * (m2z + m3z) + m4z)
    ks = k * math.sqrt(ux * ux + uy * uy + uz * uz)
    return ((qx + c1 * ux - c2 * ks * ux, qy + c1 * uy - c2 * ks * uy,
             qz + c1 * uz + c2 * (_G_Z_MPS2 - ks * uz)), (ux, uy, uz))  # fmt: skip


def law_path_velocity(v_C_mps: np.ndarray, k_per_m, h_s: float = LAW_STEP_S) -> np.ndarray:
    """Slope (m/s) of the smooth curve through the law's positions at a step boundary where the
    velocity is v: v + (h/2) a(v) (to O(h^2)); the tangent a cubic Hermite interpolant between
    fast-model nodes needs. v (..., 3), k scalar or (...,)."""
    v = np.asarray(v_C_mps, dtype=float)
    k = np.asarray(k_per_m, dtype=float)[..., None]
    return v + 0.5 * h_s * (GRAVITY_C_MPS2 - k * _speed(v) * v)
