"""The shared flight model against scipy's solve_ivp."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hb_drake.physics.drag import drag_acceleration, drag_force_N, propagate


def test_drag_acceleration_hand_computed():
    a = drag_acceleration(np.array([3.0, 0.0, 4.0]), 0.2)  # |v| = 5
    np.testing.assert_allclose(a, [-0.2 * 5 * 3, 0.0, -9.81 - 0.2 * 5 * 4])
    np.testing.assert_allclose(drag_force_N(np.array([3.0, 0.0, 4.0]), 0.2, 0.005),
                               0.005 * np.array([-3.0, 0.0, -4.0]))  # fmt: skip


@pytest.mark.parametrize("k", [0.15, 0.2, 0.3])
def test_rk4_flight_matches_solve_ivp_to_1mm(k):
    p0, v0 = np.array([4.0, 0.3, 1.2]), np.array([-12.0, -0.5, 6.0])
    t, p, v = propagate(p0, v0, k, 1.5)

    def f(_, y):
        return np.concatenate([y[3:], drag_acceleration(y[3:], k)])

    ref = solve_ivp(f, (0, 1.5), np.concatenate([p0, v0]), t_eval=t, rtol=1e-10, atol=1e-12)
    assert np.abs(ref.y[:3].T - p).max() < 1e-3
    # terminal speed sqrt(g/k) bounds the late descent speed
    assert np.linalg.norm(v[-1]) < np.linalg.norm(v0)


def test_fast_rk4_forms_are_bit_identical_to_rk4_step():
    from hb_drake.physics.drag import rk4_step, rk4_step_rows, rk4_step_xyz

    rng = np.random.default_rng(7)
    for _ in range(200):
        dt = rng.uniform(-0.03, 0.03)
        p, v, k = rng.normal(0, 3, 3), rng.normal(0, 10, 3), rng.uniform(0.0, 0.4)
        p1, v1 = rk4_step(p, v, k, dt)
        q1, w1 = rk4_step_xyz(p, v, k, dt)
        assert np.array_equal(p1, q1) and np.array_equal(v1, w1)
        P, V, K = rng.normal(0, 3, (5, 3)), rng.normal(0, 10, (5, 3)), rng.uniform(0, 0.4, 5)
        P1, V1 = rk4_step(P, V, K, dt)
        Q1, W1 = rk4_step_rows(P, V, K[:, None], dt)
        assert np.array_equal(P1, Q1) and np.array_equal(V1, W1)
    # no drag: RK4 is exact for the free-fall parabola
    (x, y, z), (vx, vy, _vz) = rk4_step_xyz((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, 0.1)
    assert (x, y, vx, vy) == (0.0, 0.0, 0.0, 0.0) and np.isclose(z, 1.0 - 0.5 * 9.81 * 0.01)
