"""The sliding-window fit against scipy.optimize.least_squares on the same data; its flights
against the step law."""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from hb_drake.physics.flight import LAW_STEP_S, law_flight
from hb_drake.physics.trajectory_fit import fit_drag_trajectory, initial_guess, propagate_theta

# Frames at 120 Hz as a 1 kHz discrete plant's frames are stamped: on the law's step grid.
STAMPED_T_S = np.ceil((np.arange(60) / 120.0 + 0.00036) / LAW_STEP_S - 1e-9) * LAW_STEP_S


def _flight(p0, v0, k, t):
    """The law's states [p, v] (N, 6) at the step-grid times t (N,), launched at t[0]."""
    n = np.round((np.asarray(t) - t[0]) / LAW_STEP_S).astype(int)
    p, v = law_flight(p0, v0, k, int(n[-1]))
    return np.hstack([p[n], v[n]])


def test_fit_equals_least_squares_optimum_and_recovers_k():
    rng = np.random.default_rng(4)
    t = STAMPED_T_S[:30]
    k_true, sigma = 0.27, 1e-3
    y_true = _flight(np.array([3.0, 0.2, 2.0]), np.array([-15.0, 0.3, 4.0]), k_true, t)
    meas = y_true[:, :3] + rng.normal(0, sigma, (len(t), 3))
    prior, prior_std = 0.225, 0.0375
    fit = fit_drag_trajectory(t, meas, initial_guess(t, meas, prior), noise_std_m=sigma,
                              k_prior_per_m=prior, k_prior_std_per_m=prior_std,
                              max_iterations=8, tol_m=1e-9)  # fmt: skip

    def residual(theta):
        y = _flight(theta[:3], theta[3:6], theta[6], t)[:, :3]
        return np.concatenate([((y - meas) / sigma).ravel(), [(theta[6] - prior) / prior_std]])

    ref = least_squares(residual, initial_guess(t, meas, prior), xtol=1e-12, ftol=1e-12)
    np.testing.assert_allclose(fit.theta[:3], ref.x[:3], atol=2e-5)
    np.testing.assert_allclose(fit.theta[3:6], ref.x[3:6], atol=2e-4)
    assert abs(fit.theta[6] - ref.x[6]) < 1e-3
    assert abs(fit.theta[6] - k_true) < 0.02  # the data pins k, not the prior
    np.testing.assert_allclose(fit.p_last_C_m, y_true[-1, :3], atol=2e-3)
    np.testing.assert_allclose(fit.v_last_C_mps, y_true[-1, 3:], atol=0.05)
    assert 0.5 * np.sqrt(3) * sigma < fit.rms_m < 1.5 * np.sqrt(3) * sigma


def test_flight_model_node_spacing_keeps_the_error_far_below_the_noise():
    """_flights' per-window node spacing (25 ms for fast serves, up to 60 ms for a slowed
    shuttle) against the step law over random flights (0.5 s window of 120 Hz frames): within
    10 um of the law or no worse than 1.5x the fixed 25 ms nodes (the fastest, high-drag
    serves, ~35 um), so 30x below the 1 mm noise; a slowed shuttle gets the long spacing."""
    from hb_drake.physics.trajectory_fit import _flights, _window_node_spacing_s

    t = STAMPED_T_S
    rng = np.random.default_rng(1)
    worst_m = 0.0
    for _ in range(60):
        d = rng.normal(size=3)
        theta = np.concatenate([[0.0, 0.0, 3.0], rng.uniform(0.5, 19.0) * d / np.linalg.norm(d),
                                [rng.uniform(0.0, 0.35)]])  # fmt: skip
        ref = _flight(theta[:3], theta[3:6], theta[6], t)[:, :3]
        err_m = np.abs(_flights(theta[None], t)[0][0] - ref).max()
        err_25ms_m = np.abs(_flights(theta[None], t, 0.025)[0][0] - ref).max()
        assert err_m <= max(10e-6, 1.5 * err_25ms_m)
        worst_m = max(worst_m, err_m)
    assert worst_m < 40e-6
    assert _window_node_spacing_s(np.array([0, 0, 3, -18.0, 0, 6.0, 0.3])) == 0.025
    assert _window_node_spacing_s(np.array([0, 0, 3, -5.0, 0, -1.0, 0.225])) > 0.045


def test_propagate_theta_is_the_law():
    theta = np.array([4.0, 0.3, 1.5, -18.0, 0.5, 7.0, 0.28])
    y = _flight(theta[:3], theta[3:6], theta[6], np.arange(901) * LAW_STEP_S)
    moved = propagate_theta(theta, 0.9)
    assert np.linalg.norm(moved[:3] - y[-1, :3]) < 1e-4
    assert np.linalg.norm(moved[3:6] - y[-1, 3:]) < 1e-3 and moved[6] == theta[6]
    back = propagate_theta(moved, -0.9)
    assert np.linalg.norm(back[:3] - theta[:3]) < 1e-5
