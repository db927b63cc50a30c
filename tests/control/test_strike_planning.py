"""Strike planning: the return solve against an independent flight integration, the impact
inversion against the forward string-bed model, and the ankle law's sign and bounds."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hb_drake.control.balance import ankle_pitch_update
from hb_drake.control.strike_planning import racket_for_exit, return_velocity, speed_along
from hb_drake.models.string_bed import StringBedParams
from hb_drake.physics.impact import impact_velocity

PARAMS = StringBedParams(restitution=0.5, friction=0.3, net_radius_m=0.1,
                         net_half_thickness_m=0.0075, shuttle_radius_m=0.014)


def _land_solve_ivp(p0, v0, k):
    def f(t, y):
        v = y[3:]
        return np.r_[v, np.array([0, 0, -9.81]) - k * np.linalg.norm(v) * v]

    floor = lambda t, y: y[2]  # noqa: E731
    floor.terminal, floor.direction = True, -1
    net = lambda t, y: y[0]  # noqa: E731
    sol = solve_ivp(f, (0, 5), np.r_[p0, v0], events=[floor, net], rtol=1e-10, atol=1e-10)
    return sol.y_events[0][0][:3], sol.t_events[0][0], sol.y_events[1][0][2]


@pytest.mark.parametrize("z", [1.0, 1.6])
def test_return_lands_at_target_over_the_net(z):
    p = np.array([-2.15, -0.3, z])
    r = return_velocity(p, (1.5, 0.0), 1.3, 0.225, 1.524, 0.2)
    land, t_land, z_net = _land_solve_ivp(p, r.v_out_C_mps, 0.225)
    assert np.linalg.norm(land[:2] - [1.5, 0.0]) < 0.02
    assert t_land == pytest.approx(r.flight_time_s, abs=0.02)
    assert z_net - 1.524 == pytest.approx(r.net_height_margin_m, abs=0.02)
    assert r.net_height_margin_m >= 0.2


def test_impact_inversion_reproduces_exit():
    v_in = np.array([-4.0, 0.3, -3.0])
    v_out = np.array([6.0, 0.4, 4.0])
    s = racket_for_exit(v_in, v_out, PARAMS, 12.0)
    assert np.linalg.norm(s.n_W) == pytest.approx(1.0)
    assert np.allclose(impact_velocity(v_in, s.v_racket_W_mps, s.n_W, PARAMS), v_out, atol=1e-6)
    # Along the same normal the 1-D speed search finds the same speed.
    assert speed_along(s.n_W, v_in, v_out, PARAMS, 12.0) == pytest.approx(s.speed_mps, abs=1e-4)


def test_ankle_law_leans_back_when_the_capture_point_is_ahead():
    # Positive ankle pitch leans the G1 back: a capture point ahead (+x) raises the offset.
    assert ankle_pitch_update(0.0, 0.05, 0.7, 0.2, 0.2) == pytest.approx(0.2 * 0.05 / 0.7)
    assert ankle_pitch_update(0.0, -0.05, 0.7, 0.2, 0.2) < 0.0
    assert ankle_pitch_update(0.19, 1.0, 0.7, 0.2, 0.2) == 0.2  # bounded


def test_predicted_landing_is_the_impact_model_then_the_flight():
    from hb_drake.config import load_config
    from hb_drake.control import strike_planning as sp
    from hb_drake.models.string_bed import default_string_bed_params

    cfg = load_config()
    params = default_string_bed_params(cfg)
    p_hit, v_in, k = np.array([-2.2, -0.3, 1.3]), np.array([-5.0, 0.2, -2.0]), 0.2
    n = np.array([0.9, 0.0, 0.44]) / np.linalg.norm([0.9, 0.0, 0.44])
    land, z_net = sp.predicted_landing(p_hit, v_in, n, 4.0, params, k)
    v_out = impact_velocity(v_in, 4.0 * n, n, params)
    np.testing.assert_allclose(land, sp.landing_point(p_hit, v_out, k, dt_s=0.025))
    assert z_net == sp.net_crossing_height(p_hit, v_out, k, dt_s=0.025)
    # A faster racket sends it further: the landing moves along +x.
    assert sp.predicted_landing(p_hit, v_in, n, 5.0, params, k)[0][0] > land[0]


def test_planning_flights_step_the_fast_model_exactly():
    """``fly`` (one flight or a batch), ``landing_point`` and ``net_crossing_height`` step on
    floats; they must equal the NumPy fast model stepped the same way, to the bit."""
    from hb_drake.control.strike_planning import fly, landing_point, net_crossing_height
    from hb_drake.physics.flight import fast_step

    rng = np.random.default_rng(3)
    for _ in range(20):
        p0 = np.array([-2.0, 0.0, 1.2]) + 0.3 * rng.normal(size=3)
        v0 = np.array([8.0, 0.0, 5.0]) + 2.0 * rng.normal(size=3)
        k, T, dt = rng.uniform(0.12, 0.25), rng.uniform(0.1, 1.8), 0.025
        n = int(np.floor(T / dt))
        P, V = np.vstack([p0, p0 + 0.01]), np.vstack([v0, v0 - 0.1])
        p, v, Pb, Vb = p0, v0, P, V
        for _ in range(n):
            p, v = fast_step(p, v, k, dt)
            Pb, Vb = fast_step(Pb, Vb, k, dt)
        p, v = fast_step(p, v, k, T - n * dt)
        Pb, Vb = fast_step(Pb, Vb, k, T - n * dt)
        got = fly(p0, v0, k, T, dt)
        assert np.array_equal(got[0], p) and np.array_equal(got[1], v)
        got = fly(P, V, k, T, dt)
        assert got[0].shape == (2, 3)
        assert np.array_equal(got[0], Pb) and np.array_equal(got[1], Vb)
        # The landing and the net crossing by the same steps, interpolated linearly.
        p, v, z_net, land = p0, v0, -np.inf, None
        while land is None:
            p1, v1 = fast_step(p, v, k, dt)
            if p[0] < 0.0 <= p1[0] and z_net == -np.inf:
                z_net = p[2] + (-p[0] / (p1[0] - p[0])) * (p1[2] - p[2])
            if p1[2] <= 0.0:
                land = p + (p[2] / (p[2] - p1[2])) * (p1 - p)
            p, v = p1, v1
        assert np.array_equal(landing_point(p0, v0, k, dt_s=dt), land)
        assert net_crossing_height(p0, v0, k, dt_s=dt) == z_net
