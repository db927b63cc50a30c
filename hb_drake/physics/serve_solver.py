"""Launch velocity that sends a shuttle (its step law, ``hb_drake.physics.flight``: the engines'
1 kHz semi-implicit Euler of v' = g - k|v|v) through a target point at a given flight time: a
3-equation shooting problem solved with scipy.

The shooting flights are the law's fast model (at most 25 ms steps: <= ~0.05 mm from the law for
serves); the answer is then checked against the law itself (``law_state_at``, the launch on a
step boundary) and corrected by Newton steps until the law's own flight meets the target to a
hundredth of ``tol_m``.

Serves are parameterized by *where and when* they reach the robot (target crossing point and
flight time) so difficulty is controllable; the launch velocity follows from the physics.
Frames: court frame C (metres, seconds).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import root

from hb_drake.physics.drag import GRAVITY_C_MPS2
from hb_drake.physics.flight import LAW_STEP_S, fast_step, law_state_at

# Fast-model step of the shooting integration: 25 ms keeps the end point within ~0.05 mm of the
# law for serves (<= 25 m/s, k <= 0.3 1/m), which the Newton corrections on the law itself then
# remove (tests/physics/test_serve_solver.py checks the launch on the law to 1 um).
_MAX_STEP_S = 0.025
# Launches faster than this are refused as unreachable (the fastest smashes are ~120 m/s).
_MAX_LAUNCH_SPEED_MPS = 200.0
# Forward-difference step of the Jacobian (m/s).
_JAC_STEP_MPS = 1e-6


class ServeSolveError(RuntimeError):
    """The shooting problem has no accurate solution (target unreachable or bad arguments)."""


def flight_end_position(p0_C_m, v0_C_mps, k_per_m: float, flight_time_s: float,
                        n_steps: int | None = None,
                        law_step_s: float = LAW_STEP_S) -> np.ndarray:  # fmt: skip
    """Position (m, C) after ``flight_time_s`` of the law's flight from (p0, v0), batched over
    the leading axes of ``v0_C_mps`` (uniform fast-model steps of at most 25 ms)."""
    if n_steps is None:
        n_steps = max(1, int(np.ceil(flight_time_s / _MAX_STEP_S)))
    dt = flight_time_s / n_steps
    v = np.array(v0_C_mps, dtype=float)
    p = np.broadcast_to(np.asarray(p0_C_m, dtype=float), v.shape).copy()
    for _ in range(n_steps):
        p, v = fast_step(p, v, k_per_m, dt, law_step_s)
    return p


def ballistic_launch_velocity(p0_C_m, target_C_m, flight_time_s: float) -> np.ndarray:
    """Drag-free launch velocity (m/s) reaching ``target`` at ``flight_time_s``: the initial
    guess of the drag solve."""
    p0, target = np.asarray(p0_C_m, float), np.asarray(target_C_m, float)
    return (target - p0 - 0.5 * GRAVITY_C_MPS2 * flight_time_s**2) / flight_time_s


def solve_launch_velocity(p0_C_m, target_C_m, flight_time_s: float, k_per_m: float,
                          tol_m: float = 1e-4, law_step_s: float = LAW_STEP_S) -> np.ndarray:
    """Launch velocity v0 (m/s, C) such that the law's flight from ``p0`` (launched on a step
    boundary) passes through ``target`` exactly ``flight_time_s`` after launch.

    Solved with ``scipy.optimize.root`` (Levenberg-Marquardt; 3 unknowns, 3 residuals: the
    end-point miss) over the law's fast model, started from the drag-free solution scaled up by
    the 1-D drag law's speed loss, then corrected on the law itself (``_polish_on_the_law``).

    Raises:
        ValueError: non-finite arguments, non-positive flight time or negative k.
        ServeSolveError: when the best launch misses the target by more than ``tol_m``.
    """
    p0 = np.asarray(p0_C_m, dtype=float)
    target = np.asarray(target_C_m, dtype=float)
    if p0.shape != (3,) or target.shape != (3,):
        raise ValueError(f"p0 and target must be 3-vectors, got {p0.shape} and {target.shape}")
    if not (np.all(np.isfinite(p0)) and np.all(np.isfinite(target))
            and np.isfinite(flight_time_s) and np.isfinite(k_per_m)):  # fmt: skip
        raise ValueError(f"non-finite serve arguments: p0={p0}, target={target}, "
                         f"flight_time_s={flight_time_s}, k_per_m={k_per_m}")  # fmt: skip
    if flight_time_s <= 0.0:
        raise ValueError(f"flight_time_s must be > 0, got {flight_time_s}")
    if k_per_m < 0.0:
        raise ValueError(f"drag k must be >= 0 1/m, got {k_per_m}")
    n_steps = max(1, int(np.ceil(flight_time_s / _MAX_STEP_S)))

    def miss_and_jacobian(v0):
        # The end point and its forward-difference Jacobian from one batched propagation of 4
        # flights (the Python loop over RK4 steps is the cost; batching makes it one flight).
        v_batch = np.vstack([v0[None, :], v0[None, :] + _JAC_STEP_MPS * np.eye(3)])
        ends = flight_end_position(p0, v_batch, k_per_m, flight_time_s, n_steps, law_step_s)
        return ends[0] - target, ((ends[1:] - ends[0]) / _JAC_STEP_MPS).T

    v_guess = ballistic_launch_velocity(p0, target, flight_time_s)
    # Horizontal distance d covered in time T under 1-D drag: d = ln(1 + k u T) / k, so the
    # drag-free speed d/T needs u = (exp(k d) - 1) / (k T): a much closer start for long serves.
    d = np.linalg.norm((target - p0)[:2])
    if k_per_m > 0.0 and d > 0.0:
        u = np.expm1(min(k_per_m * d, 50.0)) / (k_per_m * flight_time_s)
        v_guess[:2] *= u / (d / flight_time_s)
    if not np.all(np.isfinite(v_guess)) or np.linalg.norm(v_guess) > _MAX_LAUNCH_SPEED_MPS:
        raise ServeSolveError(f"no launch from {p0} reaches {target} in {flight_time_s:.3f} s "
                              f"with k={k_per_m:.3f} 1/m: needs over "
                              f"{_MAX_LAUNCH_SPEED_MPS:.0f} m/s")  # fmt: skip
    sol = root(miss_and_jacobian, v_guess, jac=True, method="lm", tol=1e-10)
    v0, miss = sol.x, sol.fun
    if np.isfinite(miss).all() and float(np.linalg.norm(miss)) <= tol_m:
        _, J = miss_and_jacobian(v0)
        v0, miss = _polish_on_the_law(p0[None], target[None], np.array([flight_time_s]),
                                      np.array([k_per_m]), v0[None], J[None], tol_m,
                                      law_step_s)  # fmt: skip
        v0, miss = v0[0], miss[0]
    err = float(np.linalg.norm(miss))
    if not np.isfinite(err) or err > tol_m:
        raise ServeSolveError(f"no launch from {p0} reaches {target} in {flight_time_s:.3f} s "
                              f"with k={k_per_m:.3f} 1/m (best miss {err:.3g} m)")  # fmt: skip
    return v0


def _polish_on_the_law(p0, target, T, k, v0, J, tol_m, law_step_s):
    """Newton corrections of v0 (N, 3) with the fast model's Jacobians J (N, 3, 3) on the law's
    own end-point miss until it is below a hundredth of ``tol_m`` (the fast model is <= ~5e-5 m
    from the law, so one or two corrections; three are allowed). Returns (v0, law miss)."""

    def law_end(v):
        if len(v) == 1:  # one serve: law_state_at's plain-float stepping (~10x faster)
            return law_state_at(p0[0], v[0], float(k[0]), float(T[0]), law_step_s)[0][None]
        return law_state_at(p0, v, k, T, law_step_s)[0]

    for _ in range(3):
        miss = law_end(v0) - target
        if not np.isfinite(miss).all() or np.all(np.linalg.norm(miss, axis=1) < 0.01 * tol_m):
            break
        v0 = v0 - np.linalg.solve(J, miss[..., None])[..., 0]
    else:
        miss = law_end(v0) - target
    return v0, miss


def solve_launch_velocities(p0_C_m, target_C_m, flight_time_s, k_per_m, tol_m: float = 1e-4,
                            max_iterations: int = 20,
                            law_step_s: float = LAW_STEP_S) -> np.ndarray:  # fmt: skip
    """Batched :func:`solve_launch_velocity` for N serves: p0, target (N, 3), flight time and
    k (N,); returns v0 (N, 3).

    Damped Newton on all N shooting problems at once (each iteration one batched propagation
    of 4 N flights, all with the same number of fast-model steps of length T_i / n), then the
    corrections on the law itself, one batched law flight each. scipy has no
    batched root finder, and solving N serves one by one costs N Python integration loops
    (~20 ms each); ``tests/physics/test_serve_solver.py`` checks this against the scipy solve.

    Raises:
        ValueError: bad shapes, non-finite arguments, non-positive flight times or k < 0.
        ServeSolveError: when any serve misses its target by more than ``tol_m``.
    """
    p0 = np.atleast_2d(np.asarray(p0_C_m, dtype=float))
    target = np.atleast_2d(np.asarray(target_C_m, dtype=float))
    n = p0.shape[0]
    T = np.broadcast_to(np.asarray(flight_time_s, dtype=float), (n,)).copy()
    k = np.broadcast_to(np.asarray(k_per_m, dtype=float), (n,)).copy()
    if p0.shape != (n, 3) or target.shape != (n, 3):
        raise ValueError(f"p0 and target must be (N, 3), got {p0.shape} and {target.shape}")
    if not all(np.all(np.isfinite(a)) for a in (p0, target, T, k)):
        raise ValueError("non-finite serve arguments")
    if np.any(T <= 0.0):
        raise ValueError(f"flight_time_s must be > 0, got {T[T <= 0.0]}")
    if np.any(k < 0.0):
        raise ValueError(f"drag k must be >= 0 1/m, got {k[k < 0.0]}")
    n_steps = max(1, int(np.ceil(T.max() / _MAX_STEP_S)))
    dt = (T / n_steps)[:, None, None]
    v = ballistic_launch_velocity(p0, target, T[:, None])
    d = np.linalg.norm((target - p0)[:, :2], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where((k > 0) & (d > 0), np.expm1(np.minimum(k * d, 50.0)) / (k * d), 1.0)
    v[:, :2] *= scale[:, None]
    too_fast = np.flatnonzero(np.linalg.norm(v, axis=1) > _MAX_LAUNCH_SPEED_MPS)
    if too_fast.size:
        raise ServeSolveError(f"serves {too_fast.tolist()} need over "
                              f"{_MAX_LAUNCH_SPEED_MPS:.0f} m/s")  # fmt: skip
    kb = np.repeat(k[:, None], 4, axis=1)
    eye = _JAC_STEP_MPS * np.eye(3)
    miss = np.full((n, 3), np.inf)
    for _ in range(max_iterations):
        vb = np.concatenate([v[:, None, :], v[:, None, :] + eye[None]], axis=1)  # (N, 4, 3)
        pb = np.repeat(p0[:, None, :], 4, axis=1)
        for _ in range(n_steps):
            pb, vb = fast_step(pb, vb, kb, dt, law_step_s)
        miss = pb[:, 0] - target
        if np.all(np.linalg.norm(miss, axis=1) < 0.01 * tol_m):
            break
        J = np.transpose((pb[:, 1:] - pb[:, :1]) / _JAC_STEP_MPS, (0, 2, 1))  # (N, 3, 3)
        v = v - np.linalg.solve(J, miss[..., None])[..., 0]
    if np.isfinite(miss).all() and np.all(np.linalg.norm(miss, axis=1) <= tol_m):
        J = np.transpose((pb[:, 1:] - pb[:, :1]) / _JAC_STEP_MPS, (0, 2, 1))
        v, miss = _polish_on_the_law(p0, target, T, k, v, J, tol_m, law_step_s)
    err = np.linalg.norm(miss, axis=1)
    if not np.all(np.isfinite(err)) or np.any(err > tol_m):
        bad = np.flatnonzero(~(err <= tol_m))
        raise ServeSolveError(f"serves {bad.tolist()} miss their targets (worst "
                              f"{np.nanmax(err):.3g} m)")  # fmt: skip
    return v
