"""Return targets (fixed / per serve), landing-error summary, and hit points along the flight
inside the reachable set."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.config import load_config
from hb_drake.control import strike_planning as sp
from hb_drake.control.hit_point import HitPointSearch
from hb_drake.control.placement import landing_error_summary, return_target_xy


def test_fixed_and_per_serve_targets():
    fixed = load_config().striker
    np.testing.assert_array_equal(return_target_xy(fixed, 0, 5), fixed.return_target_xy_m)
    c = load_config(overrides={"striker": {"return_target_mode": "per_serve"}}).striker
    pts = np.array([return_target_xy(c, 0, j) for j in range(200)])
    assert np.all(pts[:, 0] >= c.return_target_x_range_m[0])
    assert np.all(pts[:, 0] <= c.return_target_x_range_m[1])
    assert np.all(np.abs(pts[:, 1]) <= c.return_target_y_range_m[1])
    assert np.std(pts[:, 1]) > 0.5  # drawn, not fixed
    np.testing.assert_array_equal(pts[7], return_target_xy(c, 0, 7))  # same seed, same target
    assert not np.array_equal(pts[7], return_target_xy(c, 1, 7))


def test_landing_error_summary():
    s = landing_error_summary([0.1, 0.2, np.nan, 0.3, 1.0])
    assert s["landing_error_n"] == 4
    assert s["landing_error_mean_m"] == pytest.approx(0.4)
    assert s["landing_error_p90_m"] == pytest.approx(np.percentile([0.1, 0.2, 0.3, 1.0], 90))
    assert np.isnan(landing_error_summary([])["landing_error_mean_m"])


def test_candidates_lie_inside_the_reachable_set_and_on_the_flight():
    cfg = load_config(overrides={"striker": {"hit_search_s": [-0.2, 0.2],
                                             "hit_search_step_s": 0.05}})
    base = np.asarray(cfg.robot.base_xy_m)
    k = 0.2
    p0, v0 = np.array([base[0] + 4.0, base[1] - 0.25, 1.6]), np.array([-7.0, 0.0, 3.0])
    t_now, t_cross = 0.0, 0.55
    # A synthetic reachable ball in the robot frame around the flight 0.1 s after the crossing.
    centre_B = sp.fly(p0, v0, k, t_cross + 0.1, 0.025)[0] - np.array([base[0], base[1], 0.0])

    def indicator(p_B):
        return (np.linalg.norm(np.atleast_2d(p_B) - centre_B, axis=1) < 0.15).astype(float)

    search = HitPointSearch.from_config(cfg, indicator)
    assert sorted(np.round(search.offsets_s, 9)) == pytest.approx(
        [-0.2, -0.15, -0.1, -0.05, 0.05, 0.1, 0.15, 0.2])
    est = np.r_[p0, v0, 1.0]
    cands = search.candidates(t_now, t_cross, est, k)
    assert 1 <= len(cands) <= 3
    assert cands[0][0] == pytest.approx(t_cross + 0.1)  # the point deepest inside comes first
    for t_hit, p, v in cands:
        assert search.reach(p)[0] >= 0.5
        p_fly, v_fly = sp.fly(p0, v0, k, t_hit - t_now, 0.025)
        np.testing.assert_allclose(p, p_fly, atol=1e-9)
        np.testing.assert_allclose(v, v_fly, atol=1e-9)
    # Nothing reachable: no candidates; too late: none either.
    far = HitPointSearch.from_config(cfg, lambda p: np.zeros(len(np.atleast_2d(p))))
    assert far.candidates(t_now, t_cross, est, k) == []
    assert search.candidates(t_cross, t_cross, est, k) == []
    off = load_config()
    assert HitPointSearch.from_config(off, indicator) is None
    with pytest.raises(ValueError, match="reachability"):
        HitPointSearch.from_config(cfg)
