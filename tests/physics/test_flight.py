"""The shuttle's step law (hb_drake.physics.flight): the step by hand, its three forms, the fast
model's distance from it, and its distance from the continuous ODE (a property of the 1 ms
discretization, far below the spread of k between shuttles)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hb_drake.physics.drag import drag_acceleration
from hb_drake.physics.flight import (
    LAW_STEP_S, fast_step, fast_step_rows, fast_step_xyz, law_flight, law_path_velocity,
    law_state_at, law_step, law_step_xyz,
)  # fmt: skip

H = LAW_STEP_S


def _launch(speed_mps, elevation_deg, azimuth_deg=180.0):
    e, a = np.radians(elevation_deg), np.radians(azimuth_deg)
    return speed_mps * np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def test_law_step_by_hand():
    p, v, k = np.array([1.0, 2.0, 3.0]), np.array([3.0, 0.0, 4.0]), 0.2  # |v| = 5
    v1 = v + H * np.array([-0.2 * 5 * 3, 0.0, -9.81 - 0.2 * 5 * 4])
    p1 = p + H * v1  # positions move with the NEW velocity (semi-implicit Euler)
    q, w = law_step(p, v, k)
    np.testing.assert_allclose(w, v1, rtol=0, atol=1e-15)
    np.testing.assert_allclose(q, p1, rtol=0, atol=1e-15)
    # explicit Euler (p + h v) would be a different law: the test tells them apart
    assert np.abs(q - (p + H * v)).max() > 1e-6


def test_law_forms_agree():
    rng = np.random.default_rng(3)
    P, V, K = rng.normal(0, 3, (6, 3)), rng.normal(0, 15, (6, 3)), rng.uniform(0.1, 0.35, 6)
    Pb, Vb = law_step(P, V, K)
    for i in range(6):
        p, v = law_step_xyz(P[i], V[i], K[i])
        np.testing.assert_allclose(p, Pb[i], rtol=0, atol=1e-14)
        np.testing.assert_allclose(v, Vb[i], rtol=0, atol=1e-14)
    p, v = law_flight(P, V, K, 30)
    assert p.shape == (31, 6, 3) and np.array_equal(p[0], P)
    q, w = P, V
    for _ in range(30):
        q, w = law_step(q, w, K)
    assert np.array_equal(p[-1], q) and np.array_equal(v[-1], w)


def test_law_state_at_whole_steps_and_inside_a_step():
    p0, v0, k = np.array([4.0, 0.0, 1.5]), np.array([-14.0, 0.3, 12.0]), 0.2
    p, v = law_flight(p0, v0, k, 20)
    q, w = law_state_at(p0, v0, k, 20 * H)
    np.testing.assert_allclose(q, p[20], rtol=0, atol=1e-13)
    np.testing.assert_allclose(w, v[20], rtol=0, atol=1e-13)
    q, w = law_state_at(p0, v0, k, 12.25 * H)  # a quarter into step 12 -> 13: on its segment
    np.testing.assert_allclose(q, p[12] + 0.25 * (p[13] - p[12]), rtol=0, atol=1e-14)
    np.testing.assert_allclose(w, v[13], rtol=0, atol=1e-14)
    with pytest.raises(ValueError):
        law_state_at(p0, v0, k, -1e-3)
    with pytest.raises(ValueError):
        law_flight(p0, v0, k, 5, h_s=0.0)


# The flights the fast model serves: serves and returns (8-30 m/s, the launch's 5-60 ms node
# steps of the estimator / the planners), smashes up to 60 m/s at the 5 ms planning step.
FAST_CASES = [(8.0, 0.15, 75.0, 0.025), (18.0, 0.22, 50.0, 0.025), (30.0, 0.30, 50.0, 0.025),
              (12.0, 0.30, 20.0, 0.06), (30.0, 0.30, 10.0, 0.01), (60.0, 0.30, -10.0, 0.005)]


@pytest.mark.parametrize("speed_mps,k,elevation_deg,dt_s", FAST_CASES)
def test_fast_model_within_1mm_of_the_law_over_1p5s(speed_mps, k, elevation_deg, dt_s):
    p0, v0 = np.array([-4.0, 2.0, 2.5]), _launch(speed_mps, elevation_deg)
    P, V = law_flight(p0, v0, k, 1500)
    m = round(dt_s / H)
    p, v = p0, v0
    worst_p = worst_v = 0.0
    for i in range(1500 // m):
        p, v = fast_step(p, v, k, dt_s)
        worst_p = max(worst_p, float(np.linalg.norm(p - P[(i + 1) * m])))
        worst_v = max(worst_v, float(np.linalg.norm(v - V[(i + 1) * m])))
    print(f"{speed_mps} m/s k={k} dt={dt_s}: {worst_p * 1e3:.4f} mm, {worst_v * 1e3:.4f} mm/s")
    assert worst_p < 1e-3
    assert worst_v < 1e-2


def test_fast_model_is_microns_from_the_law_at_5ms():
    # The modified equation with its leading second-order term: the remaining gap is tens of
    # microns, against the law's 45 mm from the ODE at this speed.
    p0, v0, k = np.array([4.0, 0.3, 1.2]), np.array([-25.0, -0.5, 12.0]), 0.3
    P, _ = law_flight(p0, v0, k, 1500)
    p, v, worst = p0, v0, 0.0
    for i in range(300):
        p, v = fast_step(p, v, k, 0.005)
        worst = max(worst, float(np.linalg.norm(p - P[5 * (i + 1)])))
    assert worst < 5e-5


def test_fast_model_forms_agree_and_any_step_length():
    rng = np.random.default_rng(5)
    for _ in range(50):
        dt = rng.uniform(-0.06, 0.06)
        P, V, K = rng.normal(0, 3, (5, 3)), rng.normal(0, 12, (5, 3)), rng.uniform(0.0, 0.35, 5)
        Pb, Vb = fast_step(P, V, K, dt)
        Pr, Vr = fast_step_rows(P, V, K[:, None], dt)
        np.testing.assert_allclose(Pr, Pb, rtol=0, atol=1e-13)
        np.testing.assert_allclose(Vr, Vb, rtol=0, atol=1e-13)
        p, v = fast_step_xyz(P[0], V[0], K[0], dt)
        np.testing.assert_allclose(p, Pb[0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(v, Vb[0], rtol=0, atol=1e-12)
    # at rest: falls; forward then back returns (reversible to the model's accuracy)
    p, v = fast_step(np.zeros(3), np.zeros(3), 0.2, 0.01)
    assert np.isfinite(p).all() and v[2] < 0.0
    p0, v0 = np.array([3.0, 0.0, 1.5]), np.array([-12.0, 0.4, 8.0])
    p, v = fast_step(*fast_step(p0, v0, 0.25, 0.02), 0.25, -0.02)
    assert np.linalg.norm(p - p0) < 1e-6 and np.linalg.norm(v - v0) < 1e-5


def test_path_velocity_interpolates_between_nodes():
    # A cubic Hermite between law states 25 ms apart with the path slope at both ends lands on
    # the law's intermediate step positions within the interpolant's own h^4 error (tens of
    # microns at 22 m/s, k 0.3); the velocity itself as the slope is off by h/2 a.
    p0, v0, k = np.array([4.0, 0.3, 1.2]), np.array([-20.0, -0.5, 10.0]), 0.3
    P, V = law_flight(p0, v0, k, 25)
    d0, d1 = law_path_velocity(V[0], k), law_path_velocity(V[25], k)
    T = 25 * H
    worst = worst_naive = 0.0
    for i in range(1, 25):
        s = i / 25
        herm = ((2 * s**3 - 3 * s**2 + 1) * P[0] + (s**3 - 2 * s**2 + s) * T * d0
                + (3 * s**2 - 2 * s**3) * P[25] + (s**3 - s**2) * T * d1)  # fmt: skip
        naive = ((2 * s**3 - 3 * s**2 + 1) * P[0] + (s**3 - 2 * s**2 + s) * T * V[0]
                 + (3 * s**2 - 2 * s**3) * P[25] + (s**3 - s**2) * T * V[25])  # fmt: skip
        worst = max(worst, float(np.linalg.norm(herm - P[i])))
        worst_naive = max(worst_naive, float(np.linalg.norm(naive - P[i])))
    assert worst < 5e-5
    assert worst_naive > 2.0 * worst


def _ode(p0, v0, k, t_eval):
    def f(_, y):
        return np.concatenate([y[3:], drag_acceleration(y[3:], k)])

    sol = solve_ivp(f, (0.0, t_eval[-1]), np.concatenate([p0, v0]), t_eval=t_eval,
                    method="DOP853", rtol=1e-12, atol=1e-12)  # fmt: skip
    return sol.y[:3].T


def _law_vs_ode_m(p0, v0, k, h, t_end=1.5):
    n = round(t_end / h)
    P, _ = law_flight(p0, v0, k, n, h)
    return float(np.linalg.norm(P - _ode(p0, v0, k, np.arange(n + 1) * h), axis=1).max())


@pytest.mark.parametrize("speed_mps,k", [(8.0, 0.15), (18.0, 0.22), (30.0, 0.30)])
def test_law_distance_from_the_ode_is_first_order_and_below_the_k_spread(speed_mps, k):
    p0, v0 = np.array([-4.0, 2.0, 2.5]), _launch(speed_mps, 50.0)
    d1 = _law_vs_ode_m(p0, v0, k, H)
    d_half = _law_vs_ode_m(p0, v0, k, H / 2)
    print(f"{speed_mps} m/s k={k}: law vs ODE {d1 * 1e3:.2f} mm (h/2: {d_half * 1e3:.2f} mm)")
    # first order in h: halving the step halves the distance
    assert 1.8 < d1 / d_half < 2.2
    # The ODE flown with a k 1 % larger is farther from the ODE than the law is: the 1 ms
    # discretization is a fraction of a per cent of k, against the +-33 % between shuttles.
    t = np.arange(1501) * H
    d_k = float(np.linalg.norm(_ode(p0, v0, 1.01 * k, t) - _ode(p0, v0, k, t), axis=1).max())
    assert d1 < d_k
    # and it is not zero: the engines do not fly the ODE (millimetres to centimetres)
    assert d1 > 1e-3


def test_law_state_at_one_time_per_flight():
    rng = np.random.default_rng(8)
    P, V, K = rng.normal(0, 2, (4, 3)), rng.normal(0, 12, (4, 3)), rng.uniform(0.1, 0.3, 4)
    T = np.array([0.0, 0.0127, 0.3, 0.91234])
    p, v = law_state_at(P, V, K, T)
    for i in range(4):
        q, w = law_state_at(P[i], V[i], K[i], float(T[i]))  # the plain-float path
        np.testing.assert_allclose(p[i], q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(v[i], w, rtol=0, atol=1e-12)
    assert np.array_equal(p[0], P[0]) and np.array_equal(v[0], V[0])
    flight, _ = law_flight(P[2], V[2], K[2], 300)
    np.testing.assert_allclose(p[2], flight[300], rtol=0, atol=1e-12)
