"""Pure strike-planning functions of the model-based striker (no Drake systems here).

Everything in the court frame C (= Drake's world frame W in this project), SI units.

  1. :func:`return_velocity` — the shuttle exit velocity that lands a return at a target point in
     the opponent's singles region, over the net, under the shuttle's step law (its fast model,
     ``hb_drake.physics.flight.fast_step``: within 1 mm of the law at these steps).
  2. :func:`racket_for_exit` — inverts the string-bed model (``hb_drake.physics.impact``): the
     face normal n and racket speed s (racket point moving at s n) that turn the incoming
     shuttle velocity into that exit velocity.
  3. :func:`speed_along` — the racket speed along the normal the IK reached.
  4. :func:`predicted_landing` — where a stroke lands (the string-bed model forward, then the
     return's flight): the striker closes its aim on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from hb_drake.models.string_bed import StringBedParams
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


def net_crossing_height(p0_C_m, v0_C_mps, k_per_m: float, t_max_s: float = 3.0,
                        dt_s: float = _FLIGHT_DT_S) -> float:  # fmt: skip
    """Height (m) at which a flight from (p0, v0) crosses the net plane x = 0 (-inf if it does
    not reach it before landing or ``t_max_s``); stepped on floats as in :func:`fly`."""
    p, v = tuple(map(float, p0_C_m)), tuple(map(float, v0_C_mps))
    k, dt = float(k_per_m), float(dt_s)
    t = 0.0
    while t < t_max_s and p[2] > 0.0:
        p1, v1 = fast_step_xyz(p, v, k, dt)
        if p[0] < 0.0 <= p1[0]:
            s = -p[0] / (p1[0] - p[0])
            return float(p[2] + s * (p1[2] - p[2]))
        p, v, t = p1, v1, t + dt
    return -np.inf


def landing_point(p0_C_m, v0_C_mps, k_per_m: float, t_max_s: float = 4.0,
                  dt_s: float = _FLIGHT_DT_S) -> np.ndarray:  # fmt: skip
    """Where (x, y, 0) a flight from (p0, v0) meets the floor (linear interpolation); stepped
    on floats as in :func:`fly`."""
    p, v = tuple(map(float, p0_C_m)), tuple(map(float, v0_C_mps))
    k, dt = float(k_per_m), float(dt_s)
    t = 0.0
    while t < t_max_s:
        p1, v1 = fast_step_xyz(p, v, k, dt)
        if p1[2] <= 0.0:
            a, b = np.array(p), np.array(p1)
            return a + (p[2] / (p[2] - p1[2])) * (b - a)
        p, v, t = p1, v1, t + dt
    return np.full(3, np.nan)


_PLAN_DT_S = 0.025  # coarse fast-model step of the return solve: < 0.2 mm from the law over 1.5 s


def launch_velocity(p0_C_m, target_C_m, flight_time_s: float, k_per_m: float,
                    tol_m: float = 1e-4, max_iterations: int = 10) -> np.ndarray:
    """v0 with fly(p0, v0, k, T) = target (to ``tol_m``), by Newton's method from the drag-free
    answer.

    The serve solver (``hb_drake.physics.serve_solver.solve_launch_velocity``) solves the same
    problem to 1e-8 m with 5 ms steps (~0.1 s here); a return only needs centimetres and this
    runs inside the 50 Hz planner, so a 25 ms RK4 step is used; an iteration flies the nominal
    flight, and the Jacobian's three forward-difference flights only when the nominal one
    misses (~3 iterations).
    """
    p0 = np.asarray(p0_C_m, float)
    target = np.asarray(target_C_m, float)
    g = np.array([0.0, 0.0, -9.81])
    v = (target - p0 - 0.5 * g * flight_time_s**2) / flight_time_s
    eps = 1e-5  # m/s: forward-difference step (the landing moves ~T eps: far above rounding)
    offsets = eps * np.eye(3)
    p0s = np.broadcast_to(p0, (3, 3))
    for _ in range(max_iterations):
        p = fly(p0, v, k_per_m, flight_time_s, _PLAN_DT_S)[0]
        r = p - target
        if np.linalg.norm(r) < tol_m:
            break  # the Jacobian's flights are flown only when another step follows
        P = fly(p0s, v[None, :] + offsets, k_per_m, flight_time_s, _PLAN_DT_S)[0]
        J = (P - p).T / eps  # J[i, j] = d p_i / d v0_j
        v = v - np.linalg.solve(J, r)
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
        margin = net_crossing_height(p_hit_C_m, v0, k_per_m, dt_s=_PLAN_DT_S) - net_height_m
        plan = ReturnPlan(v0, landing_point(p_hit_C_m, v0, k_per_m, dt_s=_PLAN_DT_S),
                          float(margin), T)  # fmt: skip
        if margin >= clearance_m:
            break
    return plan


@dataclass(frozen=True)
class RacketStrike:
    """What the racket must do at the hit.

    Attributes:
        n_W: unit face normal, pointing toward the incoming shuttle's side (3,).
        v_racket_W_mps: velocity of the string-bed centre at the hit (3,) (= speed * n_W).
        speed_mps: racket speed along ``n_W`` (m/s).
        exit_error_mps: |impact_velocity(...) - v_out| of the solution (m/s).
    """

    n_W: np.ndarray
    v_racket_W_mps: np.ndarray
    speed_mps: float
    exit_error_mps: float


def _unit(theta_phi):
    th, ph = theta_phi
    return np.array([np.cos(ph) * np.cos(th), np.cos(ph) * np.sin(th), np.sin(ph)])


def racket_for_exit(v_in_W_mps, v_out_W_mps, params: StringBedParams,
                    max_speed_mps: float) -> RacketStrike:  # fmt: skip
    """Face normal n and racket speed s (racket moving at s n) so that the string-bed model maps
    the incoming shuttle velocity to ``v_out`` (least squares over n's two angles and s).

    The impulse on the shuttle is along n when the contact sticks, so the initial guess is
    n = unit(v_out - v_in); ``impact_velocity`` itself is what is inverted (friction included).
    """
    v_in = np.asarray(v_in_W_mps, float)
    v_out = np.asarray(v_out_W_mps, float)
    d = v_out - v_in
    n0 = d / max(np.linalg.norm(d), 1e-9)
    e = params.restitution
    s0 = np.clip(((v_out @ n0) + e * (v_in @ n0)) / (1.0 + e), 0.0, max_speed_mps)
    x0 = np.array([np.arctan2(n0[1], n0[0]), np.arcsin(np.clip(n0[2], -1, 1)), s0])

    def resid(x):
        n = _unit(x[:2])
        return impact_velocity(v_in, x[2] * n, n, params) - v_out

    sol = least_squares(resid, x0, bounds=([-np.inf, -np.pi / 2, 0.0],
                                           [np.inf, np.pi / 2, max_speed_mps]),
                        xtol=1e-8, ftol=1e-10, max_nfev=200)  # fmt: skip
    n = _unit(sol.x[:2])
    return RacketStrike(n, sol.x[2] * n, float(sol.x[2]), float(np.linalg.norm(sol.fun)))


def speed_along(n_W, v_in_W_mps, v_out_W_mps, params: StringBedParams,
                max_speed_mps: float) -> float:  # fmt: skip
    """Best racket speed s along a fixed normal ``n_W`` for the wanted exit velocity (1-D)."""
    n = np.asarray(n_W, float) / np.linalg.norm(n_W)
    v_in = np.asarray(v_in_W_mps, float)
    v_out = np.asarray(v_out_W_mps, float)
    sol = least_squares(lambda s: impact_velocity(v_in, s[0] * n, n, params) - v_out,
                        [1.0], bounds=([0.0], [max_speed_mps]))  # fmt: skip
    return float(sol.x[0])


def predicted_landing(p_hit_C_m, v_in_W_mps, n_W, speed_mps: float, params: StringBedParams,
                      k_per_m: float) -> tuple[np.ndarray, float]:  # fmt: skip
    """(landing point (3,), height (m) at the net plane x = 0) of the return from a racket at
    ``p_hit_C_m`` moving at ``speed_mps`` along its face normal ``n_W`` (the string-bed model,
    then the flight under drag k)."""
    n = np.asarray(n_W, float) / np.linalg.norm(n_W)
    v_out = impact_velocity(np.asarray(v_in_W_mps, float), speed_mps * n, n, params)
    return (landing_point(p_hit_C_m, v_out, k_per_m, dt_s=_PLAN_DT_S),
            net_crossing_height(p_hit_C_m, v_out, k_per_m, dt_s=_PLAN_DT_S))
