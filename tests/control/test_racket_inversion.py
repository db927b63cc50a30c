"""The string-bed model inverted: the closed forms against the forward model and against a
bounded least-squares search on it."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import least_squares as lsq

from hb_drake.control.racket_inversion import _closed_form, racket_for_exit, speed_along
from hb_drake.models.string_bed import StringBedParams
from hb_drake.physics.impact import impact_velocity

PARAMS = StringBedParams(restitution=0.5, friction=0.3, net_radius_m=0.1,
                         net_half_thickness_m=0.0075, shuttle_radius_m=0.014)


def _params():
    from hb_drake.config import load_config
    from hb_drake.models.string_bed import default_string_bed_params

    return default_string_bed_params(load_config())


def test_impact_inversion_reproduces_exit():
    v_in = np.array([-4.0, 0.3, -3.0])
    v_out = np.array([6.0, 0.4, 4.0])
    s = racket_for_exit(v_in, v_out, PARAMS, 12.0)
    assert np.linalg.norm(s.n_W) == pytest.approx(1.0)
    assert np.allclose(impact_velocity(v_in, s.v_racket_W_mps, s.n_W, PARAMS), v_out, atol=1e-6)
    # Along the same normal the 1-D speed search finds the same speed.
    assert speed_along(s.n_W, v_in, v_out, PARAMS, 12.0) == pytest.approx(s.speed_mps, abs=1e-4)


def test_racket_for_exit_is_exact_where_the_model_can_be_inverted():
    """Over planner-like returns (an incoming shuttle falling toward the robot, an exit toward
    the opponent's court) the closed form answers, within the speed range, and reproduces the
    exit to 1e-6 m/s; the least-squares search it replaces reaches no better."""
    params = _params()
    rng = np.random.default_rng(11)
    exact = 0
    for _ in range(300):
        v_in = np.array([-8.0, 0.0, -3.0]) + rng.normal(size=3) * [3.0, 1.0, 2.0]
        v_out = np.array([9.0, 0.0, 5.0]) + rng.normal(size=3) * [3.0, 1.5, 2.0]
        smax = 12.0
        r = racket_for_exit(v_in, v_out, params, smax)
        assert np.linalg.norm(r.n_W) == pytest.approx(1.0)
        assert 0.0 <= r.speed_mps <= smax
        got = np.linalg.norm(impact_velocity(v_in, r.v_racket_W_mps, r.n_W, params) - v_out)
        assert got == pytest.approx(r.exit_error_mps, abs=1e-12)
        if _closed_form(v_in, v_out, params, smax) is not None:
            exact += 1
            assert got < 1e-6
    assert exact >= 250  # the fallback is the exception


def test_racket_for_exit_falls_back_when_the_speed_is_out_of_range():
    """An exit the racket cannot give below the speed cap: no closed form; the least squares
    gives the best fit at the cap instead of failing."""
    params = _params()
    v_in, v_out = np.array([-6.0, 0.0, -2.0]), np.array([20.0, 0.0, 6.0])
    assert _closed_form(v_in, v_out, params, 3.0) is None
    r = racket_for_exit(v_in, v_out, params, 3.0)
    assert r.speed_mps == pytest.approx(3.0, abs=1e-6) and r.exit_error_mps > 1.0


def test_speed_along_is_the_least_squares_optimum():
    """The closed-form speed along a fixed normal fits the exit at least as well as a bounded
    least-squares search on the string-bed model (and equals its answer where it is unique)."""
    params = _params()
    rng = np.random.default_rng(5)
    for _ in range(200):
        v_in = np.array([-6.0, 0.0, -2.0]) + rng.normal(size=3) * 2.0
        v_out = np.array([8.0, 0.0, 5.0]) + rng.normal(size=3) * 2.0
        n = -v_in / np.linalg.norm(v_in) + 0.5 * rng.normal(size=3)
        n /= np.linalg.norm(n)
        if v_in @ n >= 0.0:
            n = -n
        smax = rng.uniform(3.0, 9.0)
        s = speed_along(n, v_in, v_out, params, smax)
        ref = lsq(lambda x: impact_velocity(v_in, x[0] * n, n, params) - v_out, [1.0],
                  bounds=([0.0], [smax]), xtol=1e-12, ftol=1e-12, gtol=1e-12).x[0]  # fmt: skip
        r = np.linalg.norm(impact_velocity(v_in, s * n, n, params) - v_out)
        r_ref = np.linalg.norm(impact_velocity(v_in, ref * n, n, params) - v_out)
        assert 0.0 <= s <= smax
        assert r <= r_ref + 1e-9
        assert s == pytest.approx(ref, abs=1e-4)
