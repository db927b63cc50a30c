"""Sliding-window fit of the shuttle's flight (the step law, ``hb_drake.physics.flight``) to
noisy position samples.

Unknowns: the state at the window's first sample (p_a (3), v_a (3)) and the shuttle's drag k
(1/m), which varies by +-33% between shuttles and changes a 0.3 s prediction by decimetres, so it
is estimated rather than assumed; a Gaussian prior on k (the configured range's middle, std a
quarter of the range) keeps it defined on short windows. Residuals: (model - measurement) / sigma
for every sample, plus the prior term. Solved by Gauss-Newton with a forward-difference Jacobian
whose perturbed flights (v_a and k; p_a enters linearly) are propagated with the nominal one as one
batch of 5, warm-started from the previous window's solution (usually one iteration per new
sample). The flights are the law's fast model (``fast_step_rows``: within ~10 um of the law over
a window), so the fit describes the path the engines fly, not the continuous ODE (millimetres
to centimetres away from it).

Hand-written Gauss-Newton rather than scipy.optimize.least_squares: the estimator calls it at the
mocap rate (120 Hz) and scipy's per-call overhead and unbatched finite differences cost ~10x
more; ``tests/physics/test_trajectory_fit.py`` checks it against least_squares on the same data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hb_drake.physics.drag import GRAVITY_C_MPS2
from hb_drake.physics.flight import LAW_STEP_S, fast_step_xyz

# Longest single fast-model step of ``propagate_theta``, and ``_flights``' node spacing for fast
# flights (its fixed spacing before it became per-window; a gap from dropped frames is split).
_MAX_STEP_S = 0.025
# ``_flights``' longest node spacing, for slow flights (see ``_window_node_spacing_s``).
_MAX_NODE_S = 0.06
# Target of the flight model's position error over a 0.5 s window (m): 100x below the noise.
_NODE_TOL_M = 1e-5
# Forward-difference steps for p (m), v (m/s), k (1/m).
_FD_STEPS = np.array([1e-5, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5, 1e-6])
# The fit's batch as offsets from theta: the nominal flight, then v_a (3) and k perturbed.
_FD_BATCH_OFFSETS = np.zeros((5, 7))
_FD_BATCH_OFFSETS[np.arange(1, 5), np.arange(3, 7)] = _FD_STEPS[3:]


@dataclass(frozen=True)
class DragFit:
    """Result of :func:`fit_drag_trajectory`.

    Attributes:
        theta: (p_a (3) m, v_a (3) m/s, k 1/m): the law's state at the first sample time.
        p_last_C_m, v_last_C_mps: the fitted state at the last sample time.
        rms_m: RMS position residual over the samples (m).
        iterations: Gauss-Newton iterations taken.
    """

    theta: np.ndarray
    p_last_C_m: np.ndarray
    v_last_C_mps: np.ndarray
    rms_m: float
    iterations: int


def _node_plan(t_s: np.ndarray, max_step_s: float):
    """Where ``_flights`` puts its fast-model nodes on the sample times t_s (N,): nodes at most
    ``max_step_s`` apart (a gap of dropped frames longer than that is split into equal steps).

    Returns:
        (steps: [(j, n, dt_s)] per node after the first: its sample index, model steps, span;
        nodes: the sample index of each node after the first (the steps' j);
        inner, lo, hi: sample indices between nodes and their segment's node sample indices;
        seg_dt: the segment lengths (s) per inner sample; all but steps as arrays, for indexing).
    """
    t = t_s.tolist()  # Python floats: a scalar loop
    n_s = len(t)
    steps, inner, lo, hi, seg_dt = [], [], [], [], []
    i = 0
    while i < n_s - 1:
        j = i + 1
        while j + 1 < n_s and t[j + 1] - t[i] <= max_step_s + 1e-12:
            j += 1
        dt = t[j] - t[i]
        steps.append((j, max(1, math.ceil(dt / max_step_s - 1e-9)), dt))
        if j > i + 1:
            inner += range(i + 1, j)
            lo += [i] * (j - i - 1)
            hi += [j] * (j - i - 1)
            seg_dt += [dt] * (j - i - 1)
        i = j
    nodes = np.array([j for j, _, _ in steps], dtype=np.intp)
    return (steps, nodes, np.array(inner, dtype=np.intp), np.array(lo, dtype=np.intp),
            np.array(hi, dtype=np.intp), np.array(seg_dt, dtype=float))


def _window_node_spacing_s(theta: np.ndarray) -> float:
    """Fast-model node spacing (s) for a window whose flight starts at theta (p, v, k): the
    longest in [``_MAX_STEP_S``, ``_MAX_NODE_S``] whose position error over 0.5 s stays near
    ``_NODE_TOL_M``.

    Measured against solve_ivp (a grid of speeds 3-19 m/s and k 0.1-0.35 1/m, random
    directions), the error of 50 ms nodes over a 0.5 s window is <= 2.4x
    exp(-16.58) s^4.45 k^3.39 (m) with s = max(|v|, sqrt(g/k)): the speed only falls above the
    terminal speed sqrt(g/k) and stays below it otherwise, so s bounds the whole window. With 3x
    that as the bound and the error ~ h^4: fast serves keep 25 ms, a shuttle slowed to ~6 m/s
    gets ~50 ms, half the steps. The model error is then <= ~10 um (<= ~25 um in the first
    0.2 s of the fastest serves, as with the fixed 25 ms), 40-100x below the 1 mm mocap noise.
    The law's fast model is RK4 on a small perturbation of that ODE, so the same error model
    holds against the law (checked in ``tests/physics/test_trajectory_fit.py``)."""
    k = float(theta[6])
    if k <= 0.0:  # a parabola: RK4 and the cubic interpolant are exact
        return _MAX_NODE_S
    vx, vy, vz = theta[3:6].tolist()
    s = max(math.sqrt(vx * vx + vy * vy + vz * vz), math.sqrt(9.81 / k))
    err_50ms_m = 3.0 * math.exp(-16.58) * s**4.45 * k**3.39
    h = 0.05 * (_NODE_TOL_M / err_50ms_m) ** 0.25
    return min(max(h, _MAX_STEP_S), _MAX_NODE_S)


def _flights(theta_batch: np.ndarray, t_s: np.ndarray, max_step_s: float | None = None,
             law_step_s: float = LAW_STEP_S):  # fmt: skip
    """Positions (B, N, 3) of a batch of law flights theta (B, 7) at the sample times ``t_s``
    (N,) (theta is the law's state at t_s[0]), and the velocities at the last sample (B, 3).

    Fast-model nodes at most ``max_step_s`` apart on the sample times (default: from the first
    flight's state, ``_window_node_spacing_s``: 25-60 ms); the samples between two nodes come
    from the cubic Hermite interpolant of the nodes' positions and path slopes
    (``law_path_velocity``: v + (h/2) a; error ~ dt^4/384 * |d4p/dt4|, below the model error), a
    third to a seventh of the model steps of one per frame; the in-between samples are one
    vectorized evaluation after the stepping, which flies each flight on floats (``_fly_nodes``).
    """
    if max_step_s is None:  # one spacing for the batch: its finite differences see one grid
        max_step_s = _window_node_spacing_s(theta_batch[0])
    steps, nodes, inner, lo, hi, seg_dt = _node_plan(t_s, max_step_s)
    n_b, n_s = theta_batch.shape[0], len(t_s)
    out = np.empty((n_b, n_s, 3))
    v_at = np.empty_like(out)  # velocities, filled at the nodes only
    k_col = theta_batch[:, 6:7]
    out[:, 0], v_at[:, 0] = theta_batch[:, 0:3], theta_batch[:, 3:6]
    if len(nodes):  # one flight at a time: (B, nodes, 6)
        pv = np.array([_fly_nodes(row, steps, float(law_step_s)) for row in theta_batch.tolist()])
        out[:, nodes], v_at[:, nodes] = pv[:, :, 0:3], pv[:, :, 3:6]
    v = v_at[:, -1]
    if len(inner):
        dt = seg_dt[None, :, None]
        s = ((t_s[inner] - t_s[lo]) / dt[0, :, 0])[None, :, None]
        s2, s3 = s * s, s * s * s
        out[:, inner] = ((2 * s3 - 3 * s2 + 1) * out[:, lo]
                         + (s3 - 2 * s2 + s) * dt * _path_slope(v_at[:, lo], k_col, law_step_s)
                         + (3 * s2 - 2 * s3) * out[:, hi]
                         + (s3 - s2) * dt * _path_slope(v_at[:, hi], k_col,
                                                         law_step_s))  # fmt: skip
    return out, v


def _fly_nodes(theta: list[float], steps, h: float) -> np.ndarray:
    """States (p, v) (len(steps), 6) of flight theta at the nodes of ``steps``: ``fast_step_rows``
    on floats, its operations in order (bit-identical, ``tests/physics/test_trajectory_fit_nodes``;
    ~3 us a step, where a step of the batch of five took ~50)."""
    px, py, pz, vx, vy, vz, k = theta
    hk = h * k  # fast_weights: a1 = b1, b2, b4
    a1, b2, b4 = 0.5 * hk, hk * k, 1.5 * hk * hk * k
    c1, c2, g = 0.5 * h, h * h / 12.0, float(GRAVITY_C_MPS2[2])
    sqrt = math.sqrt

    def acc(vx, vy, vz):  # flight._modified_acc: (s, the modified right-hand side)
        s = sqrt(vx * vx + vy * vy + vz * vz)
        gam = a1 * (vz * (g / (s + 1e-300))) - s * (k + s * (b2 + b4 * s))
        f = 1.0 + a1 * s
        return s, f * 0.0 + gam * vx, f * 0.0 + gam * vy, f * g + gam * vz

    out = []
    for _, n, span in steps:
        dt = span / n
        half, sixth = 0.5 * dt, dt / 6.0  # fast_step_rows' per-step constants
        for _ in range(n):
            s, m1x, m1y, m1z = acc(vx, vy, vz)
            ks = k * s
            qx = px - c1 * vx - c2 * (0.0 - ks * vx)
            qy = py - c1 * vy - c2 * (0.0 - ks * vy)
            qz = pz - c1 * vz - c2 * (g - ks * vz)
            v2x, v2y, v2z = vx + half * m1x, vy + half * m1y, vz + half * m1z
            _, m2x, m2y, m2z = acc(v2x, v2y, v2z)
            v3x, v3y, v3z = vx + half * m2x, vy + half * m2y, vz + half * m2z
            _, m3x, m3y, m3z = acc(v3x, v3y, v3z)
            v4x, v4y, v4z = vx + dt * m3x, vy + dt * m3y, vz + dt * m3z
            _, m4x, m4y, m4z = acc(v4x, v4y, v4z)
            qx += sixth * (vx + 2.0 * (v2x + v3x) + v4x)
            qy += sixth * (vy + 2.0 * (v2y + v3y) + v4y)
            qz += sixth * (vz + 2.0 * (v2z + v3z) + v4z)
            vx += sixth * (m1x + 2.0 * (m2x + m3x) + m4x)
            vy += sixth * (m1y + 2.0 * (m2y + m3y) + m4y)
            vz += sixth * (m1z + 2.0 * (m2z + m3z) + m4z)
            ks = k * sqrt(vx * vx + vy * vy + vz * vz)
            px = qx + c1 * vx + c2 * (0.0 - ks * vx)
            py = qy + c1 * vy + c2 * (0.0 - ks * vy)
            pz = qz + c1 * vz + c2 * (g - ks * vz)
        out.append((px, py, pz, vx, vy, vz))
    return np.array(out)


def _path_slope(v: np.ndarray, k_col: np.ndarray, h_s: float) -> np.ndarray:
    """``law_path_velocity`` of node velocities v (B, M, 3) with k (B, 1)."""
    speed = np.sqrt(np.add.reduce(v * v, axis=-1, keepdims=True))
    return v + (0.5 * h_s) * (GRAVITY_C_MPS2 - k_col[:, None, :] * speed * v)


def initial_guess(t_s: np.ndarray, p_C_m: np.ndarray, k_per_m: float) -> np.ndarray:
    """theta from a per-axis quadratic least-squares fit (p, v at the first sample), for a new
    segment; with fewer than 3 samples a straight line."""
    t = np.asarray(t_s, float) - t_s[0]
    deg = 2 if len(t) >= 3 else 1
    A = np.vander(t, deg + 1, increasing=True)
    coef, *_ = np.linalg.lstsq(A, np.asarray(p_C_m, float), rcond=None)
    return np.concatenate([coef[0], coef[1], [k_per_m]])


# A diverged start can overflow the flights; the fit then returns NaN, which the caller rejects,
# so NumPy's overflow warnings would only be noise in a long evaluation's log.
@np.errstate(over="ignore", invalid="ignore")
def fit_drag_trajectory(t_s, p_C_m, theta0, *, noise_std_m: float, k_prior_per_m: float,
                        k_prior_std_per_m: float, max_iterations: int = 3,
                        tol_m: float = 1e-6,
                        law_step_s: float = LAW_STEP_S) -> DragFit:  # fmt: skip
    """Weighted least-squares fit of (p_a, v_a, k) to samples p_C_m (N, 3) at times t_s (N,)
    (on the law's step grid: what a discrete plant's frames are stamped with).

    Args:
        theta0: starting (p_a, v_a, k) at t_s[0].
        noise_std_m: measurement noise std (m), the residual weight (floored at 0.1 mm).
        k_prior_per_m, k_prior_std_per_m: Gaussian prior on k.
        tol_m: stop when the update moves the fitted positions by less than this (m).
        law_step_s: the law's physics step h (s).
    """
    t = np.asarray(t_s, dtype=float)
    y = np.asarray(p_C_m, dtype=float)
    if len(t) < 2:
        raise ValueError(f"need at least 2 samples to fit a flight, got {len(t)}")
    sigma = max(float(noise_std_m), 1e-4)
    theta = np.asarray(theta0, dtype=float).copy()
    n_s = len(t)
    # Drag depends on v only, so the positions are p_a + f(v_a, k, t): d p_i / d p_a = I exactly
    # and only v_a and k need finite differences (a batch of 5 flights, not 8).
    fd = _FD_STEPS[3:]
    batch = np.empty((5, 7))
    # The Gauss-Newton step solves the normal equations of J = [[I/sigma (tiled over the
    # samples), D], [0, e_k / prior_std]] (D: the 3N x 4 finite-difference block) assembled
    # from D alone: J^T J is 7 x 7 and its identity blocks are sums, where lstsq's SVD of the
    # (3N+1) x 7 J took ~70 us a call. J is well conditioned here (cond ~1e3: the samples span
    # >= 2 frames, the prior pins k), so the normal equations lose nothing against the noise;
    # a singular system falls back to lstsq.
    N = np.zeros((7, 7))
    N[0:3, 0:3] = np.eye(3) * (n_s / sigma**2)
    inv_k_std2 = 1.0 / k_prior_std_per_m**2
    it = 0
    for it in range(1, max_iterations + 1):
        np.add(theta, _FD_BATCH_OFFSETS, out=batch)
        pos, v_end = _flights(batch, t, law_step_s=law_step_s)
        r_pos = (pos[0] - y) / sigma  # (N, 3)
        r_k = (theta[6] - k_prior_per_m) / k_prior_std_per_m
        # d r_pos / d (v_a, k): (4, N, 3)
        D = ((pos[1:] - pos[0][None]) / sigma) / fd[:, None, None]
        Df = D.reshape(4, -1)
        N[0:3, 3:7] = D.sum(axis=1).T / sigma
        N[3:7, 0:3] = N[0:3, 3:7].T
        N[3:7, 3:7] = Df @ Df.T
        N[6, 6] += inv_k_std2
        g = np.empty(7)
        g[0:3] = r_pos.sum(axis=0) / sigma
        g[3:7] = Df @ r_pos.ravel()
        g[6] += r_k / k_prior_std_per_m
        try:
            step = np.linalg.solve(N, -g)
        except np.linalg.LinAlgError:
            step = None
        if step is None or not np.isfinite(step).all():
            if not (np.isfinite(Df).all() and np.isfinite(r_pos).all()):
                # The flights overflowed (a diverged start): a NaN fit, which the caller rejects
                # (lstsq's SVD raises on a non-finite J).
                theta = np.full(7, np.nan)
                p_last, v_last, res = np.full(3, np.nan), np.full(3, np.nan), np.full((n_s, 3),
                                                                                    np.nan)
                break
            J = np.zeros((3 * n_s + 1, 7))
            J[:-1, 0:3] = np.tile(np.eye(3), (n_s, 1)) / sigma
            J[:-1, 3:7] = Df.T
            J[-1, 6] = 1.0 / k_prior_std_per_m
            step, *_ = np.linalg.lstsq(J, -np.append(r_pos.ravel(), r_k), rcond=None)
        theta = theta + step
        # The fitted end state and residuals to first order in the step (the step is the last
        # Gauss-Newton correction, so the neglected term is second order: far below the noise);
        # this saves one more flight per call.
        moved = step[0:3] / sigma + (step[3:7] @ Df).reshape(-1, 3)  # J step, (N, 3)
        dp_end = step[0:3] + ((pos[1:, -1] - pos[0, -1]) / fd[:, None]).T @ step[3:7]
        dv_end = ((v_end[1:] - v_end[0]) / fd[:, None]).T @ step[3:7]
        p_last, v_last = pos[0, -1] + dp_end, v_end[0] + dv_end
        res = (r_pos + moved) * sigma
        theta[6] = max(theta[6], 0.0)  # k is physical only >= 0; the next iteration adapts
        # Size of the update in position space: how much the fitted samples move.
        if np.abs(moved).max() * sigma < tol_m:
            break
    rms = float(np.sqrt(np.mean(np.sum(res**2, axis=1))))
    return DragFit(theta=theta, p_last_C_m=p_last, v_last_C_mps=v_last, rms_m=rms,
                   iterations=it)


def propagate_theta(theta: np.ndarray, dt_s: float,
                    law_step_s: float = LAW_STEP_S) -> np.ndarray:  # fmt: skip
    """theta moved forward (or back, dt < 0) by ``dt_s`` along its own law flight (the fast
    model)."""
    p, v, k = theta[0:3].tolist(), theta[3:6].tolist(), float(theta[6])
    n = max(1, math.ceil(abs(dt_s) / _MAX_STEP_S - 1e-9))
    for _ in range(n):
        p, v = fast_step_xyz(p, v, k, dt_s / n, law_step_s)
    return np.array([*p, *v, k])
