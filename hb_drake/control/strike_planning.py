"""Pure strike-planning functions of the model-based striker (no Drake systems here).

Everything in the court frame C (= Drake's world frame W in this project), SI units.

  1. :func:`return_velocity` — the shuttle exit velocity that lands a return at a target point in
     the opponent's singles region, over the net, under the shuttle's step law (its fast model,
     ``hb_drake.physics.flight.fast_step``: within 1 mm of the law at these steps).
  2. :func:`predicted_landing` — where a stroke lands (the string-bed model forward, then the
     return's flight): the striker closes its aim on it.

The string-bed model inverted (the face normal and racket speed for an exit velocity) is in
:mod:`hb_drake.control.racket_inversion`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hb_drake.models.string_bed import StringBedParams
from hb_drake.physics.drag import GRAVITY_C_MPS2
from hb_drake.physics.flight import fast_step_xyz
from hb_drake.physics.impact import impact_velocity

_FLIGHT_DT_S = 0.005  # fast-model step of the planning roll-outs (~0.03 mm from the law over 1.5 s)


def _fly_one(p, v, k: float, duration_s: float, dt_s: float):
    """``fly`` of one flight on plain floats (3-tuples in and out)."""
    n = int(np.floor(duration_s / dt_s))
    for _ in range(n):
        p, v = fast_step_xyz(p, v, k, dt_s)
    rest = duration_s - n * dt_s
    if rest > 1e-12:
        p, v = fast_step_xyz(p, v, k, rest)
    return p, v


def fly(p0_C_m, v0_C_mps, k_per_m: float, duration_s: float, dt_s: float = _FLIGHT_DT_S):
    """(p, v) after ``duration_s`` of the law's flight (fast-model steps of ``dt_s``, the last
    one shortened); p0, v0 (3,) or a batch (N, 3) of flights (one k).

    The planner flies one to four flights at a time, where NumPy's per-call cost on (3,)
    arrays is ~8x the arithmetic: each flight is stepped on floats
    (``hb_drake.physics.flight.fast_step_xyz``, the same operations as ``fast_step`` in the
    same order, so the result is the same to the bit)."""
    p0, v0 = np.asarray(p0_C_m, float), np.asarray(v0_C_mps, float)
    k, T, dt = float(k_per_m), float(duration_s), float(dt_s)
    if p0.ndim == 1 and v0.ndim == 1:
        p, v = _fly_one(tuple(p0), tuple(v0), k, T, dt)
        return np.array(p), np.array(v)
    P0, V0 = np.broadcast_arrays(np.atleast_2d(p0), np.atleast_2d(v0))
    rows = [_fly_one(tuple(a), tuple(b), k, T, dt) for a, b in zip(P0, V0)]
    return np.array([r[0] for r in rows]), np.array([r[1] for r in rows])


_REFINE = 10  # sub-steps that re-step the coarse step in which an event falls


def _bracket(p, v, k: float, dt: float, t_max_s: float, past, alive=lambda p: True):
    """(p_a, p_b): positions one step apart around the first event ``past(p_a, p_b)`` (None if
    none before ``t_max_s`` or while ``alive(p)``). The coarse step it falls in is re-stepped
    in ``_REFINE`` sub-steps, so a straight line between p_a and p_b locates the event to
    ~0.1 mm even at the planner's 0.1 s steps (a 0.1 s chord of a falling flight is ~1 cm
    off)."""
    t = 0.0
    while t < t_max_s and alive(p):
        p1, v1 = fast_step_xyz(p, v, k, dt)
        if past(p, p1):
            h = dt / _REFINE
            for _ in range(_REFINE - 1):
                q1, w1 = fast_step_xyz(p, v, k, h)
                if past(p, q1):
                    return p, q1
                p, v = q1, w1
            return p, p1
        p, v, t = p1, v1, t + dt
    return None


def net_crossing_height(p0_C_m, v0_C_mps, k_per_m: float, t_max_s: float = 3.0,
                        dt_s: float = _FLIGHT_DT_S) -> float:  # fmt: skip
    """Height (m) at which a flight from (p0, v0) crosses the net plane x = 0 (-inf if it does
    not reach it before landing or ``t_max_s``); stepped on floats as in :func:`fly`."""
    ab = _bracket(tuple(map(float, p0_C_m)), tuple(map(float, v0_C_mps)), float(k_per_m),
                  float(dt_s), t_max_s, lambda p, p1: p[0] < 0.0 <= p1[0],
                  lambda p: p[2] > 0.0)  # fmt: skip
    if ab is None:
        return -np.inf
    p, p1 = ab
    return float(p[2] + (-p[0] / (p1[0] - p[0])) * (p1[2] - p[2]))


def landing_point(p0_C_m, v0_C_mps, k_per_m: float, t_max_s: float = 4.0,
                  dt_s: float = _FLIGHT_DT_S) -> np.ndarray:  # fmt: skip
    """Where (x, y, 0) a flight from (p0, v0) meets the floor (linear interpolation); stepped
    on floats as in :func:`fly`."""
    ab = _bracket(tuple(map(float, p0_C_m)), tuple(map(float, v0_C_mps)), float(k_per_m),
                  float(dt_s), t_max_s, lambda p, p1: p1[2] <= 0.0)  # fmt: skip
    if ab is None:
        return np.full(3, np.nan)
    a, b = np.array(ab[0]), np.array(ab[1])
    return a + (a[2] / (a[2] - b[2])) * (b - a)


# Coarse fast-model steps of the return solve (a return needs centimetres). The RK4 step of the
# drag law loses accuracy, then stability, as k |v| dt grows (measured against 1 ms steps over
# 1 s at k = 0.25: 0.3 mm at k|v|dt = 0.25, 7 mm at 0.5, 0.24 m at 1.0), so the step is sized to
# the flight's speed: 0.1 s for the usual 6-14 m/s returns (within 2 mm), shorter above.
_PLAN_DT_S = 0.1
_PLAN_KVDT = 0.25


def plan_step_s(v_C_mps, k_per_m: float) -> float:
    """The return solve's step (s) for a flight starting at ``v_C_mps``: ``_PLAN_DT_S``, or less
    so that k |v| dt <= ``_PLAN_KVDT`` (the speed only falls under drag, apart from gravity's
    pull toward the terminal speed)."""
    kv = float(k_per_m) * float(np.linalg.norm(v_C_mps))
    return _PLAN_DT_S if kv * _PLAN_DT_S <= _PLAN_KVDT else _PLAN_KVDT / kv


def launch_velocity(p0_C_m, target_C_m, flight_time_s: float, k_per_m: float,
                    tol_m: float = 1e-4, max_iterations: int = 10) -> np.ndarray:
    """v0 with fly(p0, v0, k, T) = target (to ``tol_m``), by Newton's method from the drag-free
    answer.

    The serve solver (``hb_drake.physics.serve_solver.solve_launch_velocity``) solves the same
    problem to 1e-8 m with 5 ms steps (~0.1 s here); a return only needs centimetres and this
    runs inside the 50 Hz planner, so RK4 steps of up to 0.1 s are used (:func:`plan_step_s`
    of the iterate); an iteration flies the nominal flight, and the Jacobian's three
    forward-difference flights only when the nominal one misses (~3 iterations). A step that
    leaves the finite numbers ends the iteration at the last finite iterate.
    """
    p0 = np.asarray(p0_C_m, float)
    target = np.asarray(target_C_m, float)
    v = (target - p0 - 0.5 * GRAVITY_C_MPS2 * flight_time_s**2) / flight_time_s
    eps = 1e-5  # m/s: forward-difference step (the landing moves ~T eps: far above rounding)
    offsets = eps * np.eye(3)
    p0s = np.broadcast_to(p0, (3, 3))
    for _ in range(max_iterations):
        dt = plan_step_s(v, k_per_m)
        p = fly(p0, v, k_per_m, flight_time_s, dt)[0]
        r = p - target
        if np.linalg.norm(r) < tol_m:
            break  # the Jacobian's flights are flown only when another step follows
        P = fly(p0s, v[None, :] + offsets, k_per_m, flight_time_s, dt)[0]
        J = (P - p).T / eps  # J[i, j] = d p_i / d v0_j
        try:
            with np.errstate(all="ignore"):
                v_next = v - np.linalg.solve(J, r)
        except np.linalg.LinAlgError:
            break
        if not np.all(np.isfinite(v_next)):
            break
        v = v_next
    return v


@dataclass(frozen=True)
class ReturnPlan:
    """Exit velocity of a planned return and what it achieves under the nominal drag.

    Attributes:
        v_out_C_mps: shuttle velocity just after the hit (3,).
        landing_C_m: predicted landing point (3,).
        net_height_margin_m: predicted height over the net tape at x = 0 (m).
        flight_time_s: planned hit-to-landing time (s).
    """

    v_out_C_mps: np.ndarray
    landing_C_m: np.ndarray
    net_height_margin_m: float
    flight_time_s: float


def return_velocity(p_hit_C_m, target_xy_m, flight_time_s: float, k_per_m: float,
                    net_height_m: float, clearance_m: float) -> ReturnPlan:  # fmt: skip
    """Exit velocity landing a return at ``target_xy_m`` (z = 0) after about ``flight_time_s``,
    clearing the net tape by ``clearance_m``.

    Tries the given flight time and up to five longer ones (a higher arc) until the net is
    cleared; returns the last candidate if none clears it (the caller sees the margin).
    """
    target = np.array([target_xy_m[0], target_xy_m[1], 0.0])
    plan = None
    for i in range(6):
        T = flight_time_s * (1.0 + 0.15 * i)
        v0 = launch_velocity(p_hit_C_m, target, T, k_per_m)
        dt = plan_step_s(v0, k_per_m)
        margin = net_crossing_height(p_hit_C_m, v0, k_per_m, dt_s=dt) - net_height_m
        plan = ReturnPlan(v0, landing_point(p_hit_C_m, v0, k_per_m, dt_s=dt),
                          float(margin), T)  # fmt: skip
        if margin >= clearance_m:
            break
    return plan


def predicted_landing(p_hit_C_m, v_in_W_mps, n_W, speed_mps: float, params: StringBedParams,
                      k_per_m: float) -> tuple[np.ndarray, float]:  # fmt: skip
    """(landing point (3,), height (m) at the net plane x = 0) of the return from a racket at
    ``p_hit_C_m`` moving at ``speed_mps`` along its face normal ``n_W`` (the string-bed model,
    then the flight under drag k)."""
    n = np.asarray(n_W, float) / np.linalg.norm(n_W)
    v_out = impact_velocity(np.asarray(v_in_W_mps, float), speed_mps * n, n, params)
    dt = plan_step_s(v_out, k_per_m)
    return (landing_point(p_hit_C_m, v_out, k_per_m, dt_s=dt),
            net_crossing_height(p_hit_C_m, v_out, k_per_m, dt_s=dt))


# A stroke predicted into the net scores above any that crosses it: this much, plus
# NET_DEFICIT_WEIGHT metres per metre it is predicted short of the net margin.
NET_MISS_PENALTY_M = 10.0
NET_DEFICIT_WEIGHT = 10.0


def aim_score_m(miss_xy_m, net_margin_m: float) -> float:
    """A stroke's aim score (m, lower is better) from its predicted landing miss ``miss_xy_m``
    (2,) and its predicted height over the net's margin ``net_margin_m`` (m; < 0: into it).

    A stroke that crosses scores its landing miss. One predicted into the net scores
    ``NET_MISS_PENALTY_M`` plus ``NET_DEFICIT_WEIGHT`` times its shortfall, whatever its
    landing miss: the landing of a flight through the net means nothing, and ranking such
    strokes by it preferred the flatter, deeper aims that pass lower still. Among strokes that
    all fail to cross, the one nearest to crossing wins. A stroke with no predicted landing (a
    flight that does not come down within the prediction's horizon) scores inf: below every
    other, where NaN would compare false against them and could be kept."""
    if net_margin_m < 0.0:
        return NET_MISS_PENALTY_M + NET_DEFICIT_WEIGHT * float(-net_margin_m)
    miss = float(np.hypot(miss_xy_m[0], miss_xy_m[1]))
    return miss if np.isfinite(miss) else float("inf")
