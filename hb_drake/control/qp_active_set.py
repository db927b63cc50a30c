"""A strictly convex QP solved on a guessed active set, with the optimality check that says
whether the guess was right:

    min 1/2 x^T Q x + b^T x   s.t.  G x <= h                    (Q positive definite)

For a working set A of constraints held as equalities, the KKT system

    [ Q    G_A^T ] [ x      ]   [ -b  ]
    [ G_A  0     ] [ lambda ] = [ h_A ]

gives x and the multipliers. If every multiplier is >= 0 and x satisfies the other constraints,
(x, lambda) meets the KKT conditions, which for a strictly convex QP are sufficient: x is THE
optimum, exactly (to rounding), whatever solver would otherwise be used (Nocedal & Wright,
Numerical Optimization, 2nd ed., Theorem 16.4 and the active-set method of Section 16.5).

Why: the balance QP's active set (which sole corners sit at the minimum load, which torques at
their limits) changes rarely from one control tick to the next, so the last tick's active set,
checked this way, answers most ticks with one small linear solve instead of an iterative solve;
when the check fails the caller solves the QP in full.
"""

from __future__ import annotations

import numpy as np

# A constraint whose slack at the guess is within this (in its own units: N, N m) is taken as
# active in the next guess; the check below is what decides optimality.
ACTIVE_SLACK_TOL = 1e-3
# Optimality check tolerances: multipliers >= -MULTIPLIER_TOL, constraints violated by at most
# FEASIBILITY_TOL (relative to 1 + |h|); rounding in a ~30 x 30 solve is ~1e-12 of the data.
MULTIPLIER_TOL = 1e-9
FEASIBILITY_TOL = 1e-9


def active_guess(G: np.ndarray, h: np.ndarray, x: np.ndarray,
                 tol: float = ACTIVE_SLACK_TOL) -> np.ndarray:  # fmt: skip
    """Indices of the constraints (near) tight at ``x``: G_i x >= h_i - tol."""
    return np.flatnonzero(G @ x - h >= -tol)


def solve_on_active_set(Q: np.ndarray, b: np.ndarray, G: np.ndarray, h: np.ndarray,
                        active: np.ndarray) -> np.ndarray | None:  # fmt: skip
    """The optimum x when ``active`` is the optimum's active set (the KKT conditions hold),
    else None (the guess is wrong, or its constraints are linearly dependent)."""
    n, a = len(b), len(active)
    G_A = G[active]
    K = np.zeros((n + a, n + a))
    K[:n, :n] = Q
    K[:n, n:] = G_A.T
    K[n:, :n] = G_A
    rhs = np.concatenate([-b, h[active]])
    try:
        sol = np.linalg.solve(K, rhs)
    except np.linalg.LinAlgError:
        return None
    x, lam = sol[:n], sol[n:]
    if not np.isfinite(sol).all() or (a and lam.min() < -MULTIPLIER_TOL):
        return None
    if (G @ x - h > FEASIBILITY_TOL * (1.0 + np.abs(h))).any():
        return None
    return x
