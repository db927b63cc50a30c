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
    ``law_flight`` (the states of n steps), ``law_state_at`` (the state at any time >= 0),
    ``launch_time_s`` (the step boundary a serve scheduled at t launches on).

Its fast model, for searches and fits that need a flight over hundreds of milliseconds in a few
evaluations (the estimator, the plane-crossing search, the serve solver, the strike planner):
    ``fast_step`` (NumPy), ``fast_step_rows`` ((B, 3) rows, k as a column) and
    ``fast_step_xyz`` (plain floats): one RK4 step of any length dt of the law's modified
    equation, law state in, law state out (``fast_weights``: its coefficients for one k);
    ``law_path_velocity``: the slope of the law's path at a step boundary (for interpolating
    between fast-model nodes).

The modified equation: the law's velocities are explicit Euler on v' = a(v), which follow (to
O(h^3)) the exact flow of v' = a - (h/2) J a + h^2 (J J a / 3 + a''(a, a) / 12), J = da/dv; with
Q = p - (h/2) v - (h^2/12) a(v) the positions obey Q' = v to the same order. For a = g - k|v|v
the right-hand side is a combination of g and v with scalar weights of |v| and v_z alone
(``_Weights``, which keeps the terms that matter), so a fast-model stage costs about twice an
RK4 stage of the continuous ODE. The fast model stays within ~0.03 mm of the law over 1.5 s at
5-10 ms steps up to 60 m/s, within 0.17 mm at 25 ms and 30 m/s (``tests/physics/test_flight.py``
checks the 1 mm bound the estimator and the planners rely on); docs/shuttle-flight.md gives the
law's distance from the continuous ODE.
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


def law_state_at(p0_C_m, v0_C_mps, k_per_m, t_s, h_s: float = LAW_STEP_S):
    """The law's state ``t_s`` >= 0 after a launch at (p0, v0): the whole steps, then the
    fraction tau of the next step along its segment (p_n + tau v_{n+1}; the velocity inside a
    step is the step's v_{n+1}). Batched over the leading axes of v0; ``t_s`` a scalar or one
    time per flight (those axes). A single flight ((3,), scalar t) steps on plain floats."""
    h = _check_step(h_s)
    t = np.asarray(t_s, dtype=float)
    if not (np.isfinite(t).all() and (t >= 0.0).all()):
        raise ValueError(f"t_s must be finite and >= 0, got {t_s!r}")
    v = np.asarray(v0_C_mps, dtype=float)
    p = np.broadcast_to(np.asarray(p0_C_m, dtype=float), v.shape).copy()
    n_at = np.floor(t / h + 1e-9).astype(int)
    tau = np.maximum(t - n_at * h, 0.0)
    if v.shape == (3,) and t.ndim == 0:
        k = float(k_per_m)
        pt, vt = tuple(p.tolist()), tuple(v.tolist())
        for _ in range(int(n_at)):
            pt, vt = law_step_xyz(pt, vt, k, h)
        if tau > 1e-12 * h:
            _, vt = law_step_xyz(pt, vt, k, h)
            pt = tuple(a + float(tau) * b for a, b in zip(pt, vt))
        return np.array(pt), np.array(vt)
    n_at = np.broadcast_to(n_at, v.shape[:-1])
    tau = np.broadcast_to(tau, v.shape[:-1])
    k = np.asarray(k_per_m, dtype=float)
    p_out, v_out = np.empty_like(p), np.empty_like(v)
    for i in range(int(n_at.max(initial=0)) + 1):
        p1, v1 = law_step(p, v, k, h)
        at = n_at == i
        if at.any():
            inside = at & (tau > 1e-12 * h)
            p_out[at], v_out[at] = p[at], v[at]
            p_out[inside] = p[inside] + tau[inside][:, None] * v1[inside]
            v_out[inside] = v1[inside]
        p, v = p1, v1
    return p_out, v_out


def launch_time_s(scheduled_t_s: float, h_s: float = LAW_STEP_S) -> float:
    """The physics-step boundary a launch scheduled at ``scheduled_t_s`` happens on: the first
    n h >= t (a time within 1e-6 h above a boundary counts as on it). A launch sets the state
    of that boundary, so the flight is the law counted from it in both engines: Drake's plant
    applies its step update at n h after the runner's launch there, MuJoCo (the env) steps from
    the launch state at the start of step n."""
    h = _check_step(h_s)
    return math.ceil(float(scheduled_t_s) / h - 1e-6) * h


# ---- the fast model ----------------------------------------------------------------------------

class _Weights:
    """Coefficients of the modified right-hand side for a drag k (scalar or column) and step h.

    With s = |v| and the drag along v, the second-order modified equation is alpha g + gamma v
    (J u = -k (s u + (v.u / s) v), sigma = v.a / s = u - k s^2, u = g_z v_z / s;
    J a = -k (s a + sigma v), J J a = k^2 s^2 a + 3 k^2 s sigma v,
    a''(a, a) = -k (2 sigma a + |a_perp|^2 / s v), |a_perp|^2 = g_z^2 - u^2):
        alpha = 1 + (h k / 2) s [+ (h^2 k^2 / 2) s^2 - (h^2 k / 6) u]
        gamma = -k s + (h k / 2) u - h k^2 s^2 - (3/2) h^2 k^3 s^3
                [+ (7/6) h^2 k^2 s u - (h^2 k / 12) |a_perp|^2 / s]
    Of the h^2 terms only -(3/2) h^2 k^3 s^3 v matters at shuttle speeds (the drag's own
    correction: 0.18 -> 0.03 mm over 1.5 s at 30 m/s, 0.75 -> 0.03 mm at 60 m/s); the bracketed
    ones move a 1.5 s flight by ~10 um at most and are left out, so a stage costs few NumPy
    calls on (B, 1) columns (``tests/physics/test_flight.py`` bounds the result against the
    law)."""

    def __init__(self, k, h: float):
        hk = h * k
        self.k = k
        self.a1 = self.b1 = 0.5 * hk
        self.b2, self.b4 = hk * k, 1.5 * hk * hk * k


def _modified_acc(v: np.ndarray, w: _Weights):
    """(s, the modified right-hand side) for v (..., 3) (``_Weights``: k as (..., 1) columns)."""
    s = _speed(v)
    u = v[..., 2:3] * (_G_Z_MPS2 / (s + 1e-300))  # v = 0: u multiplies a zero v
    gamma = w.b1 * u - s * (w.k + s * (w.b2 + w.b4 * s))
    return s, (1.0 + w.a1 * s) * GRAVITY_C_MPS2 + gamma * v


def _fast_rk4(p, v, k, dt_s, h, w: _Weights | None = None):
    if w is None:
        w = _Weights(k, h)
    c1, c2 = 0.5 * h, h * h / 12.0
    s, m1 = _modified_acc(v, w)
    q = p - c1 * v - c2 * (GRAVITY_C_MPS2 - k * s * v)
    half = 0.5 * dt_s
    v2 = v + half * m1
    m2 = _modified_acc(v2, w)[1]
    v3 = v + half * m2
    m3 = _modified_acc(v3, w)[1]
    v4 = v + dt_s * m3
    m4 = _modified_acc(v4, w)[1]
    sixth = dt_s / 6.0
    q1 = q + sixth * (v + 2.0 * (v2 + v3) + v4)
    v1 = v + sixth * (m1 + 2.0 * (m2 + m3) + m4)
    return q1 + c1 * v1 + c2 * (GRAVITY_C_MPS2 - k * _speed(v1) * v1), v1


def fast_step(p_C_m, v_C_mps, k_per_m, dt_s: float, h_s: float = LAW_STEP_S):
    """The law's state ``dt_s`` (any real, also negative or a fraction of h) after (p, v): one
    RK4 step of the modified equation, for any batch shape (k scalar or (...,); dt a scalar or
    an array broadcastable as (..., 1): one step length per flight). At a whole number of law
    steps it agrees with ``law_flight`` to the fast model's accuracy."""
    p = np.asarray(p_C_m, dtype=float)
    v = np.asarray(v_C_mps, dtype=float)
    k = np.asarray(k_per_m, dtype=float)[..., None]
    dt = np.asarray(dt_s, dtype=float) if np.ndim(dt_s) else float(dt_s)
    return _fast_rk4(p, v, k, dt, float(h_s))


def fast_step_rows(p_C_m: np.ndarray, v_C_mps: np.ndarray, k_col_per_m: np.ndarray,
                   dt_s: float, h_s: float = LAW_STEP_S, weights=None):  # fmt: skip
    """``fast_step`` for float arrays p, v (B, 3) and k as a column (B, 1), with no argument
    conversion (the estimator's fit steps a batch of 5 flights thousands of times a second).
    ``weights``: ``fast_weights(k_col_per_m, h_s)``, computed once for many steps of one k."""
    return _fast_rk4(p_C_m, v_C_mps, k_col_per_m, dt_s, h_s, weights)


def fast_weights(k_per_m, h_s: float = LAW_STEP_S) -> _Weights:
    """The fast model's coefficients for drag ``k_per_m`` (a float, or a (B, 1) column for
    ``fast_step_rows``) and law step ``h_s``: pass them to repeated steps of the same k."""
    return _Weights(k_per_m, float(h_s))


def fast_step_xyz(p, v, k_per_m: float, dt_s: float, h_s: float = LAW_STEP_S):
    """``fast_step`` of one flight on plain floats (3-sequences in, two 3-tuples out). Each
    stage is ``_modified_acc`` written out on floats with the weights as locals
    (a1 = b1 = c): the searches call this ~10^4 times per simulated second."""
    px, py, pz = p
    vx, vy, vz = v
    k, dt, h = float(k_per_m), float(dt_s), float(h_s)
    hk = h * k
    c, b2, b4 = 0.5 * hk, hk * k, 1.5 * hk * hk * k  # _Weights' a1 = b1, b2, b4
    c1, c2 = 0.5 * h, h * h / 12.0
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    ks = k * s
    qx, qy = px - c1 * vx + c2 * ks * vx, py - c1 * vy + c2 * ks * vy
    qz = pz - c1 * vz - c2 * (_G_Z_MPS2 - ks * vz)
    g = c * (vz * (_G_Z_MPS2 / s) if s > 0.0 else 0.0) - s * (k + s * (b2 + b4 * s))
    m1x, m1y, m1z = g * vx, g * vy, (1.0 + c * s) * _G_Z_MPS2 + g * vz
    half = 0.5 * dt
    v2x, v2y, v2z = vx + half * m1x, vy + half * m1y, vz + half * m1z
    s = math.sqrt(v2x * v2x + v2y * v2y + v2z * v2z)
    g = c * (v2z * (_G_Z_MPS2 / s) if s > 0.0 else 0.0) - s * (k + s * (b2 + b4 * s))
    m2x, m2y, m2z = g * v2x, g * v2y, (1.0 + c * s) * _G_Z_MPS2 + g * v2z
    v3x, v3y, v3z = vx + half * m2x, vy + half * m2y, vz + half * m2z
    s = math.sqrt(v3x * v3x + v3y * v3y + v3z * v3z)
    g = c * (v3z * (_G_Z_MPS2 / s) if s > 0.0 else 0.0) - s * (k + s * (b2 + b4 * s))
    m3x, m3y, m3z = g * v3x, g * v3y, (1.0 + c * s) * _G_Z_MPS2 + g * v3z
    v4x, v4y, v4z = vx + dt * m3x, vy + dt * m3y, vz + dt * m3z
    s = math.sqrt(v4x * v4x + v4y * v4y + v4z * v4z)
    g = c * (v4z * (_G_Z_MPS2 / s) if s > 0.0 else 0.0) - s * (k + s * (b2 + b4 * s))
    m4x, m4y, m4z = g * v4x, g * v4y, (1.0 + c * s) * _G_Z_MPS2 + g * v4z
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
