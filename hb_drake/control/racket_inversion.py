"""The string-bed model inverted: what the racket must do for a wanted exit velocity.

  - :func:`racket_for_exit`: the face normal n and racket speed s (the racket point moving at
    s n) that turn the incoming shuttle velocity into the wanted exit velocity;
  - :func:`speed_along`: the racket speed along a fixed normal (the one the IK reached).

Both invert ``hb_drake.physics.impact.impact_velocity`` in closed form. With the racket moving
at s n and the shuttle arriving at v (normal part v_n = v . n, tangential part u_t = v - v_n n,
which does not depend on s), the model's exit is

    w = ((1 + e) s - e v_n) n + lam u_t,   lam = max(0, 1 - c (s - v_n) / |u_t|),  c = mu (1 + e)

(restitution e, friction mu; lam = 0 is a sticking contact). So w - lam v is parallel to n: for
a given lam the normal is unit(w - lam v) and the speed follows from the normal part; lam itself
solves one scalar equation on [0, 1] (:func:`_sliding_residual`), bracketed and found by Brent's
method. A bounded least squares on the model (~6 ms a call, and the planner makes a few hundred
per simulated rally) finds the same answer where an exact one exists; it stays as the fallback
where none does (a speed outside [0, max], or a shuttle not approaching the face).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, least_squares

from hb_drake.models.string_bed import StringBedParams
from hb_drake.physics.impact import impact_velocity

_EXACT_MPS = 1e-6  # a closed-form answer is kept when it reproduces the exit this closely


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


def _strike_for(lam: float, v_in, w, e: float):
    """(n, s) with w - lam v_in along n and the exit's normal part matched (None if w = lam v)."""
    d = w - lam * v_in
    m = float(np.linalg.norm(d))
    if m < 1e-12:
        return None
    n = d / m
    vn = float(v_in @ n)
    return n, (m + (lam + e) * vn) / (1.0 + e)


def _sliding_residual(lam: float, v_in, w, e: float, c: float) -> float:
    """lam |u_t| - (|u_t| - c (s - v_n)) at the (n, s) of ``lam``: zero where ``lam`` is the
    model's own tangential factor for a sliding contact (NaN where w = lam v_in)."""
    ns = _strike_for(lam, v_in, w, e)
    if ns is None:
        return float("nan")
    n, s = ns
    vn = float(v_in @ n)
    ut = float(np.sqrt(max(v_in @ v_in - vn * vn, 0.0)))
    return lam * ut - (ut - c * (s - vn))


def _closed_form(v_in, w, params: StringBedParams, max_speed_mps: float):
    """(n, s, exit error m/s) reproducing ``w`` to ``_EXACT_MPS`` with s in [0, max] and the
    shuttle approaching, or None."""
    e = params.restitution
    c = params.friction * (1.0 + e)
    cands = [0.0]  # sticking
    if c > 0.0:
        lams = np.linspace(0.0, 1.0, 11)
        f = [_sliding_residual(x, v_in, w, e, c) for x in lams]
        for a, b, fa, fb in zip(lams[:-1], lams[1:], f[:-1], f[1:]):
            if fa == 0.0:
                cands.append(float(a))
            elif fa * fb < 0.0:  # False with a NaN end: no bracket there
                cands.append(brentq(_sliding_residual, a, b, args=(v_in, w, e, c), xtol=1e-14))
    for lam in cands:
        ns = _strike_for(lam, v_in, w, e)
        if ns is None:
            continue
        n, s = ns
        if not 0.0 <= s <= max_speed_mps or s <= float(v_in @ n):
            continue  # out of the speed range, or the face would not meet the shuttle
        err = float(np.linalg.norm(impact_velocity(v_in, s * n, n, params) - w))
        if err <= _EXACT_MPS:
            return n, float(s), err
    return None


def racket_for_exit(v_in_W_mps, v_out_W_mps, params: StringBedParams,
                    max_speed_mps: float) -> RacketStrike:  # fmt: skip
    """Face normal n and racket speed s (racket moving at s n) so that the string-bed model maps
    the incoming shuttle velocity to ``v_out``: the closed form (module docstring) where an
    exact answer exists in [0, ``max_speed_mps``], else a bounded least squares over n's two
    angles and s from n = unit(v_out - v_in) (the impulse's direction when the contact sticks).
    """
    v_in = np.asarray(v_in_W_mps, float)
    v_out = np.asarray(v_out_W_mps, float)
    exact = _closed_form(v_in, v_out, params, float(max_speed_mps))
    if exact is not None:
        n, s, err = exact
        return RacketStrike(n, s * n, s, err)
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
    """Best racket speed s in [0, ``max_speed_mps``] along a fixed normal ``n_W`` for the wanted
    exit velocity: argmin |impact_velocity(v_in, s n, n) - v_out|.

    With the racket moving along its own normal the string-bed model is piecewise linear in s
    (``hb_drake.physics.impact.impact_velocity``): the normal part of the exit is
    (1 + e) s - e v_n, the tangential part u_t shrinks by mu (1 + e)(s - v_n) until it sticks
    at zero. The squared miss is then a quadratic on each piece, so the minimum is the best of
    the two pieces' clipped vertices (exact; a bounded 1-D least squares cost ~3 ms a call
    here). A shuttle not approaching the face (v_n >= 0) falls back to that search."""
    n = np.asarray(n_W, float) / np.linalg.norm(n_W)
    v_in = np.asarray(v_in_W_mps, float)
    v_out = np.asarray(v_out_W_mps, float)
    vn = float(v_in @ n)
    if vn >= 0.0:
        sol = least_squares(lambda s: impact_velocity(v_in, s[0] * n, n, params) - v_out,
                            [1.0], bounds=([0.0], [max_speed_mps]))  # fmt: skip
        return float(sol.x[0])
    e, c = params.restitution, params.friction * (1.0 + params.restitution)
    ut = v_in - vn * n
    ut_norm = float(np.linalg.norm(ut))
    t_dir = ut / ut_norm if ut_norm > 1e-12 else np.zeros(3)
    s_stick = vn + ut_norm / c if c > 0.0 else np.inf  # the tangential part is gone from here
    smax = float(max_speed_mps)
    pieces = ((0.0, min(s_stick, smax), -e * vn * n + (ut_norm + c * vn) * t_dir,
               (1.0 + e) * n - c * t_dir),
              (max(s_stick, 0.0), smax, -e * vn * n, (1.0 + e) * n))  # fmt: skip
    best_s, best_r = 0.0, np.inf
    for lo, hi, a, b in pieces:  # v_out(s) = a + s b on [lo, hi]
        if lo > hi:
            continue
        s_star = float(np.clip(-((a - v_out) @ b) / (b @ b), lo, hi))
        r = float(np.linalg.norm(impact_velocity(v_in, s_star * n, n, params) - v_out))
        if r < best_r:
            best_s, best_r = s_star, r
    return best_s
