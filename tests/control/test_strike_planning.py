"""Strike planning: the return solve against an independent flight integration, the planner's
flights against the fast model, and the ankle law's sign and bounds."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hb_drake.control.balance import ankle_pitch_update
from hb_drake.control.strike_planning import return_velocity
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
    dt = sp.plan_step_s(v_out, k)
    np.testing.assert_allclose(land, sp.landing_point(p_hit, v_out, k, dt_s=dt))
    assert z_net == sp.net_crossing_height(p_hit, v_out, k, dt_s=dt)
    # A faster racket sends it further: the landing moves along +x.
    assert sp.predicted_landing(p_hit, v_in, n, 5.0, params, k)[0][0] > land[0]


def test_planning_flights_step_the_fast_model_exactly():
    """``fly`` (one flight or a batch) steps on floats; it must equal the NumPy fast model
    stepped the same way, to the bit."""
    from hb_drake.control.strike_planning import fly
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


@pytest.mark.parametrize("v0", [[9.0, 0.5, 5.0], [14.0, -1.0, 3.0], [6.0, 0.0, 7.0],
                                [4.0, 0.3, 1.0], [30.0, -1.0, 2.0], [45.0, 0.0, 1.0]])  # fmt: skip
def test_planner_steps_locate_the_landing_and_the_net_crossing(v0):
    """At the return solve's speed-sized steps (0.1 s for the usual returns, shorter for fast
    ones) the landing point and the height at the net plane are within 2 mm of the same flight
    at 1 ms steps (a straight chord across a 0.1 s step would be ~1 cm off)."""
    from hb_drake.control.strike_planning import landing_point, net_crossing_height, plan_step_s

    p0, v0, k = np.array([-2.0, 0.1, 1.5]), np.array(v0), 0.25
    dt = plan_step_s(v0, k)
    assert 1e-3 < dt <= 0.1 and (dt == 0.1 or k * np.linalg.norm(v0) * dt <= 0.25 + 1e-12)
    fine_land = landing_point(p0, v0, k, dt_s=1e-3)
    fine_net = net_crossing_height(p0, v0, k, dt_s=1e-3)
    assert np.linalg.norm(landing_point(p0, v0, k, dt_s=dt) - fine_land) < 2e-3
    if np.isfinite(fine_net):
        assert abs(net_crossing_height(p0, v0, k, dt_s=dt) - fine_net) < 2e-3
    else:
        assert net_crossing_height(p0, v0, k, dt_s=dt) == -np.inf


@pytest.mark.parametrize("T", [0.25, 0.4, 1.0])
def test_launch_velocity_reaches_fast_and_slow_targets(T):
    """The Newton solve lands on the target for a slow lob and for flights whose speed needs
    steps far below 0.1 s (an explicit step that large diverges there): finite, within 1 mm."""
    from hb_drake.control.strike_planning import fly, launch_velocity

    p0, target, k = np.array([-2.0, 0.1, 1.5]), np.array([5.0, -1.5, 0.0]), 0.25
    v = launch_velocity(p0, target, T, k)
    assert np.all(np.isfinite(v))
    assert np.linalg.norm(fly(p0, v, k, T, 1e-3)[0] - target) < 1e-3


def test_a_stroke_into_the_net_scores_below_any_that_crosses_and_by_its_shortfall():
    """Crossing strokes score their landing miss; one predicted into the net's margin scores
    worse than any of them whatever its landing, and among those the nearest to crossing wins
    (ranked by the landing, the flatter, deeper aims that pass lower still were kept)."""
    from hb_drake.control.strike_planning import aim_score_m

    assert aim_score_m([0.3, 0.4], 0.2) == pytest.approx(0.5)
    assert aim_score_m([0.3, 0.4], 0.0) == pytest.approx(0.5)
    into = aim_score_m([0.0, 0.0], -0.05)
    assert into > aim_score_m([3.0, 2.0], 0.01)
    assert aim_score_m([2.0, 0.0], -0.05) == pytest.approx(into)  # the landing does not count
    assert aim_score_m([0.0, 0.0], -0.3) > into
    # No predicted landing: below every stroke that lands, and comparable (NaN would not be).
    lost = aim_score_m([np.nan, np.nan], 0.2)
    assert lost == np.inf and lost > aim_score_m([0.0, 0.0], -0.3)
