"""The sliding-window drag fit against scipy.optimize.least_squares on the same data."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares

from hb_drake.physics.drag import drag_acceleration
from hb_drake.physics.trajectory_fit import fit_drag_trajectory, initial_guess


def _flight(p0, v0, k, t):
    def f(_, y):
        return np.concatenate([y[3:], drag_acceleration(y[3:], k)])

    return solve_ivp(f, (t[0], t[-1]), np.concatenate([p0, v0]), t_eval=t, rtol=1e-11,
                     atol=1e-12).y.T  # fmt: skip


def test_fit_equals_least_squares_optimum_and_recovers_k():
    rng = np.random.default_rng(4)
    t = np.arange(30) / 120.0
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
    shuttle) against solve_ivp over random flights (0.5 s window of 120 Hz frames): within
    10 um of the truth or no worse than 1.5x the fixed 25 ms nodes (the fastest, high-drag
    serves, ~35 um), so 30x below the 1 mm noise; a slowed shuttle gets the long spacing."""
    from hb_drake.physics.trajectory_fit import _flights, _window_node_spacing_s

    t = np.ceil((np.arange(60) / 120.0 + 0.00036) / 1e-3 - 1e-9) * 1e-3  # stamped frames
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
