"""The serve solver against the step law's own flight (``law_state_at``: whole 1 ms steps, not
the fast model the solver shoots with)."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.physics.flight import LAW_STEP_S, law_state_at
from hb_drake.physics.serve_solver import ServeSolveError, solve_launch_velocity


def _law_end(p0, v0, k, t_end):
    return law_state_at(p0, v0, k, t_end)[0]


@pytest.mark.parametrize("k,flight_time_s,target", [
    (0.15, 0.9, [-2.15, -0.4, 1.2]),
    (0.30, 1.3, [-2.15, 0.5, 1.8]),
    (0.22, 1.1, [-1.50, 0.0, 2.3]),   # a high (jump) ball
    (0.21, 1.0437, [-2.15, 0.1, 1.4]),  # a flight time inside a step
    (0.0, 1.0, [-2.0, 0.2, 1.5]),     # no drag: the law's own ballistic solution
])  # fmt: skip
def test_solved_launch_reaches_target_on_the_law(k, flight_time_s, target):
    p0 = np.array([4.2, 0.6, 1.4])
    v0 = solve_launch_velocity(p0, target, flight_time_s, k)
    end = _law_end(p0, v0, k, flight_time_s)
    assert np.linalg.norm(end - target) < 1e-6  # 1 um: the polish on the law converged
    if k == 0.0:
        # The law in free fall: p_n = p0 + t v0 + g t^2 / 2 + h g t / 2 at t = n h (the
        # positions move with the updated velocity), not the ODE's parabola.
        g = np.array([0, 0, -9.81])
        T = flight_time_s
        expected = (np.asarray(target) - p0 - 0.5 * g * T**2 - 0.5 * LAW_STEP_S * g * T) / T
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
        assert np.linalg.norm(_law_end(p0[i], v[i], k[i], T[i]) - target[i]) < 1e-6
    with pytest.raises(ValueError, match="k must be >= 0"):
        solve_launch_velocities(p0[:2], target[:2], T[:2], [0.2, -0.1])
