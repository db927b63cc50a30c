"""The serve solver against scipy's solve_ivp of the drag ODE (an independent integrator)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hb_drake.physics.drag import drag_acceleration
from hb_drake.physics.serve_solver import ServeSolveError, solve_launch_velocity


def _solve_ivp_end(p0, v0, k, t_end):
    def f(_, y):
        return np.concatenate([y[3:], drag_acceleration(y[3:], k)])

    sol = solve_ivp(f, (0.0, t_end), np.concatenate([p0, v0]), rtol=1e-10, atol=1e-12)
    return sol.y[:3, -1]


@pytest.mark.parametrize("k,flight_time_s,target", [
    (0.15, 0.9, [-2.15, -0.4, 1.2]),
    (0.30, 1.3, [-2.15, 0.5, 1.8]),
    (0.22, 1.1, [-1.50, 0.0, 2.3]),   # a high (jump) ball
    (0.0, 1.0, [-2.0, 0.2, 1.5]),     # no drag: must equal the ballistic solution
])  # fmt: skip
def test_solved_launch_reaches_target_under_solve_ivp(k, flight_time_s, target):
    p0 = np.array([4.2, 0.6, 1.4])
    v0 = solve_launch_velocity(p0, target, flight_time_s, k)
    end = _solve_ivp_end(p0, v0, k, flight_time_s)
    assert np.linalg.norm(end - target) < 1e-3
    if k == 0.0:
        g = np.array([0, 0, -9.81])
        expected = (np.asarray(target) - p0 - 0.5 * g * flight_time_s**2) / flight_time_s
        np.testing.assert_allclose(v0, expected, atol=1e-6)


def test_bad_arguments_raise():
    p0, target = np.array([4.0, 0.0, 1.5]), np.array([-2.0, 0.0, 1.5])
    with pytest.raises(ValueError, match="k must be >= 0"):
        solve_launch_velocity(p0, target, 1.0, -0.1)
    with pytest.raises(ValueError, match="non-finite"):
        solve_launch_velocity([np.nan, 0, 1], target, 1.0, 0.2)
    with pytest.raises(ValueError, match="flight_time_s"):
        solve_launch_velocity(p0, target, 0.0, 0.2)


def test_unreachable_target_raises():
    # 60 m in 0.5 s with k = 2 1/m needs exp(120)-scale speeds: refused, not a silent miss.
    with pytest.raises((ServeSolveError, ValueError)):
        solve_launch_velocity([4.0, 0.0, 1.5], [-56.0, 0.0, 1.5], 0.5, 2.0)


def test_batched_solve_equals_scipy_solve():
    from hb_drake.physics.serve_solver import solve_launch_velocities

    rng = np.random.default_rng(0)
    n = 16
    p0 = np.column_stack([rng.uniform(3, 5, n), rng.uniform(-1, 1, n), rng.uniform(1, 2, n)])
    target = np.column_stack([np.full(n, -2.15), rng.uniform(-0.5, 0.5, n), rng.uniform(1, 2.3, n)])
    T, k = rng.uniform(0.9, 1.3, n), rng.uniform(0.15, 0.3, n)
    v = solve_launch_velocities(p0, target, T, k)
    for i in range(0, n, 5):
        np.testing.assert_allclose(v[i], solve_launch_velocity(p0[i], target[i], T[i], k[i]),
                                   atol=1e-4)  # fmt: skip
        assert np.linalg.norm(_solve_ivp_end(p0[i], v[i], k[i], T[i]) - target[i]) < 1e-3
    with pytest.raises(ValueError, match="k must be >= 0"):
        solve_launch_velocities(p0[:2], target[:2], T[:2], [0.2, -0.1])
