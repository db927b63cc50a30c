"""When and where a shuttle in flight crosses a plane x = const (court frame C).

Used by the MocapEstimator's prediction and by anything that asks "where will it reach me".
The flight is the shuttle's step law (``hb_drake.physics.flight``), searched with its fast
model (``fast_step_xyz``): the crossing of the smooth curve through the law's step positions,
within ~30 um of the law's own (straight within a step) path for the fastest serves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hb_drake.physics.flight import LAW_STEP_S, fast_step_xyz

# Coarse fast-model step of the search: 30 ms keeps the crossing error near 0.1 mm for a 1 s
# flight at k = 0.3 1/m and 18 m/s (tests/physics/test_plane_crossing.py checks it against the
# law), 200x below the estimator's 2 cm requirement, at a third of the cost of 10 ms steps.
DEFAULT_SEARCH_STEP_S = 0.03


@dataclass(frozen=True)
class PlaneCrossing:
    """Result of :func:`predict_plane_crossing`.

    Attributes:
        found: the shuttle reaches the plane, moving in ``direction``, within the horizon and
            above ``z_floor_m``.
        dt_s: time from the given state to the crossing (s); 0 when not found.
        p_C_m: crossing position (m, C) (3,); the last propagated position when not found.
        v_C_mps: velocity at the crossing (m/s, C) (3,).
    """

    found: bool
    dt_s: float
    p_C_m: np.ndarray
    v_C_mps: np.ndarray


def predict_plane_crossing(p_C_m, v_C_mps, k_per_m: float, x_plane_m: float, *,
                           horizon_s: float = 2.5, direction: float = -1.0,
                           z_floor_m: float = 0.0,
                           step_s: float = DEFAULT_SEARCH_STEP_S,
                           law_step_s: float = LAW_STEP_S) -> PlaneCrossing:  # fmt: skip
    """First crossing of the plane x = ``x_plane_m`` moving along ``direction`` (-1: toward -x,
    i.e. toward the robot's side; +1: toward the opponent).

    Propagates the law flight (physics step ``law_step_s``) from the state (p, v) with
    fast-model steps of ``step_s`` until x passes the plane, then solves the sub-step by Newton
    iterations on the model's step length (x(tau) - x_plane = 0, slope v_x).
    A flight that reaches the floor (z < ``z_floor_m``) first, or no crossing within
    ``horizon_s``, gives ``found=False``.

    Raises:
        ValueError: non-finite state or negative k.
    """
    p = np.asarray(p_C_m, dtype=float).copy()
    v = np.asarray(v_C_mps, dtype=float).copy()
    if not (np.isfinite(p).all() and np.isfinite(v).all() and np.isfinite(k_per_m)):
        raise ValueError(f"non-finite shuttle state p={p}, v={v}, k={k_per_m}")
    if k_per_m < 0.0:
        raise ValueError(f"drag k must be >= 0 1/m, got {k_per_m}")
    side = float(np.sign(direction))
    x_plane_m, step_s, k, h = float(x_plane_m), float(step_s), float(k_per_m), float(law_step_s)

    def ahead(x):  # > 0 while the plane is still ahead of the shuttle along `direction`
        return side * (x_plane_m - x)

    def found(ok, dt_s, p, v):
        return PlaneCrossing(ok, dt_s, np.array(p, dtype=float), np.array(v, dtype=float))

    # Plain-float steps (``fast_step_xyz``): up to ~80 steps per call on one 3-vector, where
    # NumPy's per-operation overhead was the whole cost.
    p, v = tuple(p.tolist()), tuple(v.tolist())
    t = 0.0
    if ahead(p[0]) < 0.0:
        return found(False, 0.0, p, v)
    while t < horizon_s:
        p1, v1 = fast_step_xyz(p, v, k, step_s, h)
        if ahead(p1[0]) <= 0.0:
            tau = step_s * ahead(p[0]) / max(ahead(p[0]) - ahead(p1[0]), 1e-12)
            for _ in range(4):
                pt, vt = fast_step_xyz(p, v, k, tau, h)
                if abs(vt[0]) < 1e-9:
                    break
                tau = min(max(tau + (x_plane_m - pt[0]) / vt[0], 0.0), step_s)
            pt, vt = fast_step_xyz(p, v, k, tau, h)
            if pt[2] < z_floor_m or t + tau > horizon_s:
                return found(False, 0.0, pt, vt)
            return found(True, t + tau, pt, vt)
        if p1[2] < z_floor_m:
            return found(False, 0.0, p1, v1)
        p, v, t = p1, v1, t + step_s
    return found(False, 0.0, p, v)
