"""Shot placement: where the model-based striker aims its return, and how well it lands.

The target is a point on the floor of the opponent's half (court frame C, z = 0):
``striker.return_target_mode`` = ``fixed`` aims every return at ``striker.return_target_xy_m``;
``per_serve`` draws one target per serve, uniform over ``return_target_x_range_m`` x
``return_target_y_range_m``, from its own seeded stream (seed, serve number), so the same seed
gives the same targets in any engine. The landing error of a successful return is the distance
in the floor plane between where it landed and its target.
"""

from __future__ import annotations

import numpy as np


def return_target_xy(striker_cfg, seed: int, serve_number: int) -> np.ndarray:
    """The return target (2,) m for the ``serve_number``-th serve the striker plans for."""
    if striker_cfg.return_target_mode == "fixed":
        return np.asarray(striker_cfg.return_target_xy_m, float)
    if striker_cfg.return_target_mode != "per_serve":
        raise ValueError(f"unknown return_target_mode {striker_cfg.return_target_mode!r}")
    rng = np.random.default_rng([int(seed), int(serve_number), 7])
    lo = (striker_cfg.return_target_x_range_m[0], striker_cfg.return_target_y_range_m[0])
    hi = (striker_cfg.return_target_x_range_m[1], striker_cfg.return_target_y_range_m[1])
    return rng.uniform(lo, hi)


def landing_error_m(landing_xy_m, target_xy_m) -> float:
    """|landing - target| in the floor plane (m)."""
    d = np.asarray(landing_xy_m, float)[:2] - np.asarray(target_xy_m, float)[:2]
    return float(np.hypot(d[0], d[1]))


def landing_errors_m(outcomes, landing_xy_m, target_xy_m) -> np.ndarray:
    """(S,) :func:`landing_error_m` of each serve whose outcome is ``success`` (NaN for any
    other outcome, or without a landing point or target)."""
    d = (np.asarray(landing_xy_m, float).reshape(-1, 2)
         - np.asarray(target_xy_m, float).reshape(-1, 2))  # fmt: skip
    return np.where(np.asarray(outcomes) == "success", np.hypot(d[:, 0], d[:, 1]), np.nan)


def landing_error_summary(errors_m) -> dict:
    """``landing_error_mean_m``, ``landing_error_p90_m`` (NaN without returns) and the count
    ``landing_error_n`` of the successful returns' landing errors."""
    e = np.asarray([x for x in errors_m if np.isfinite(x)], float)
    return dict(landing_error_mean_m=float(e.mean()) if e.size else float("nan"),
                landing_error_p90_m=float(np.percentile(e, 90)) if e.size else float("nan"),
                landing_error_n=int(e.size))  # fmt: skip
