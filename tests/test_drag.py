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
