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
    off = load_config(overrides={"striker": {"hit_search_step_s": 0.0}})
    assert HitPointSearch.from_config(off, indicator) is None
    with pytest.raises(ValueError, match="reachability"):
        HitPointSearch.from_config(cfg)


def test_landing_errors_count_only_successful_returns():
    from hb_drake.control.placement import landing_errors_m

    err = landing_errors_m(["success", "out", "success", "net"],
                           [[1.5, 0.3], [7.0, 0.0], [np.nan, np.nan], [1.0, 0.0]],
                           [[1.5, 0.0], [1.5, 0.0], [1.5, 0.0], [1.5, 0.0]])
    assert err[0] == pytest.approx(0.3)
    assert np.isnan(err[1]) and np.isnan(err[2]) and np.isnan(err[3])


def test_decisions_go_to_the_serve_they_were_planned_in():
    from hb_drake.diagrams.serve_decisions import decision_for_serves

    rows = [dict(t_planned_s=t, t_hit_s=t + 0.5, p_hit_C_m=(-2.0, y, 1.2), swing=y > 0.15,
                 no_swing_reason="" if y > 0.15 else "reach", p_target_C_m=(1.5, y, 0.0))
            for t, y in ((0.2, 0.1), (1.1, 0.2), (1.3, 0.3))]
    out = decision_for_serves([0.0, 1.0, 2.0], rows)
    assert out[0]["hit_t_s"] == pytest.approx(0.7)
    assert out[1]["hit_p_C_m"] == [-2.0, 0.3, 1.2]  # the serve's latest plan wins
    assert out[1]["return_target_xy_m"] == [1.5, 0.3]
    assert out[0]["plan"] == "reach" and out[1]["plan"] == "swing"
    assert np.isnan(out[1]["predicted_net_margin_m"])  # a row without the field
    rows[2]["predicted_net_margin_m"] = -0.2
    assert decision_for_serves([0.0, 1.0, 2.0], rows)[1]["predicted_net_margin_m"] == -0.2
    assert out[2] == {}


def test_rally_log_carries_target_landing_and_hit_point(tmp_path):
    from hb_drake.diagrams.rally_log import RallyLogWriter, load_rally_log

    w = RallyLogWriter(tmp_path / "log.npz", ["a"], with_z=False)
    base = dict(p0_C_m=[0, 0, 1], v0_C_mps=[-1, 0, 0], k_per_m=0.2)
    w.serves = [dict(base, t_s=0.0, outcome="success", landing_xy_m=[2.0, 0.4],
                     return_target_xy_m=[1.5, 0.0], hit_t_s=0.8, hit_p_C_m=[-2.1, 0.0, 1.3]),
                dict(base, t_s=3.0, outcome="net", landing_xy_m=[-0.1, 0.0],
                     return_target_xy_m=[1.5, 0.0], hit_t_s=3.7, hit_p_C_m=[-2.1, 0.1, 1.2],
                     plan="swing", swing_zmp_out_m=-0.05),
                dict(base, t_s=6.0)]
    log = load_rally_log(w.flush())
    assert log["landing_error"][0] == pytest.approx(np.hypot(0.5, 0.4))
    assert np.isnan(log["landing_error"][1]) and np.isnan(log["landing_error"][2])
    np.testing.assert_allclose(log["hit_p"][1], [-2.1, 0.1, 1.2])
    np.testing.assert_allclose(log["return_target"][:2], [[1.5, 0.0], [1.5, 0.0]])
    assert np.isnan(log["hit_t"][2]) and np.all(np.isnan(log["landing_p"][2]))
    assert list(log["striker_plan"]) == ["none", "swing", "none"]  # "none": no plan field
    assert log["swing_zmp_out"][1] == -0.05  # the support check's figure, as given
    assert np.isnan(log["swing_zmp_out"][0]) and np.isnan(log["swing_zmp_out"][2])


@pytest.mark.slow  # a few dozen whole-body IK solves
def test_reachability_map_is_solved_once_then_read_from_the_cache(tmp_path, monkeypatch):
    """The standing map the hit-point search reads: the first call solves every grid column,
    the second solves none (a count of IK column solves, not a timing)."""
    from hb_drake.verification import reachability as rm

    monkeypatch.setenv("HB_DRAKE_CACHE", str(tmp_path))
    cfg = load_config(overrides={"verification": {
        "grid_x_range_m": [0.2, 0.4], "grid_y_range_m": [-0.4, -0.2],
        "grid_z_range_m": [1.2, 1.4], "grid_step_m": 0.2, "workers": 1}})
    solved = []
    real = rm._solve_column
    monkeypatch.setattr(rm, "_solve_column", lambda task: solved.append(task[1:3]) or real(task))
    first, hit1 = rm.compute_reachability(cfg, apex_com_height_m=1.0, progress=False,
                                          modes=("standing",))  # fmt: skip
    assert not hit1 and len(solved) == 4  # 2 x 2 columns
    second, hit2 = rm.compute_reachability(cfg, apex_com_height_m=1.0, progress=False,
                                           modes=("standing",))  # fmt: skip
    assert hit2 and len(solved) == 4
    np.testing.assert_array_equal(first.reachable["standing"], second.reachable["standing"])
    assert first.reachable["standing"].any()  # in front of the right shoulder: reachable


def test_hit_times_are_the_shuttles_and_the_lead_is_left_to_the_plan():
    """A candidate's time is when the shuttle is at its point; ``timing_lead_s`` moves only the
    commanded hit (the stroke planner subtracts it once)."""
    from hb_drake.control.hit_point import hit_candidates

    cfg = load_config(overrides={"striker": {"hit_search_s": [-0.1, 0.1],
                                             "hit_search_step_s": 0.05, "timing_lead_s": 0.05}})
    base = np.asarray(cfg.robot.base_xy_m)
    k, t_now, t_cross = 0.2, 0.0, 0.55
    p0, v0 = np.array([base[0] + 4.0, base[1] - 0.25, 1.6]), np.array([-7.0, 0.0, 3.0])
    p_cross = sp.fly(p0, v0, k, t_cross, 0.025)[0]
    search = HitPointSearch.from_config(cfg, lambda p: np.ones(len(np.atleast_2d(p))))
    cands = hit_candidates(cfg.striker, search, t_now, t_cross, p_cross, np.r_[p0, v0, 1.0], k,
                           lambda *a: np.zeros(3))  # fmt: skip
    assert len(cands) >= 2 and cands[0][0] == t_cross
    for t_hit, p, _ in cands:
        np.testing.assert_allclose(p, sp.fly(p0, v0, k, t_hit - t_now, 0.025)[0], atol=1e-9)


def test_jump_candidates_are_out_of_standing_reach_and_inside_the_risen_one():
    """A descending high ball and a standing set that ends at 1.9 m: the jump candidates are the
    flight points above it that a 0.12 m rise brings inside, handed back lowered by the rise,
    none of them reachable standing, none too soon for the jump's crouch."""
    cfg = load_config(overrides={"striker": {"hit_search_s": [-0.1, 0.3],
                                             "hit_search_step_s": 0.05}})
    base = np.asarray(cfg.robot.base_xy_m)
    k, rise, lead = 0.2, 0.12, 0.3
    p0, v0 = np.array([base[0] + 3.0, base[1], 2.6]), np.array([-6.0, 0.0, 1.0])
    t_now, t_cross = 0.0, 0.5  # 1.94 m up there, 0.67 m in front of the stance, coming down

    def indicator(p_B):  # reachable standing: within 0.8 m of the stance, at most 1.9 m up
        p_B = np.atleast_2d(p_B)
        return ((np.linalg.norm(p_B[:, :2], axis=1) < 0.8) & (p_B[:, 2] <= 1.9)).astype(float)

    search = HitPointSearch.from_config(cfg, indicator)
    est = np.r_[p0, v0, 1.0]
    jc = search.jump_candidates(t_now, t_cross, est, k, rise, lead)
    assert jc, "a 0.12 m rise opens part of the flight above 1.9 m"
    for t_hit, p_low, v in jc:
        assert t_hit - t_now >= lead
        p, v_fly = sp.fly(p0, v0, k, t_hit - t_now, 0.025)
        np.testing.assert_allclose(p_low, p - [0.0, 0.0, rise], atol=1e-9)
        np.testing.assert_allclose(v, v_fly, atol=1e-9)
        assert search.reach(p)[0] < 0.5 or p[2] > cfg.striker.hit_height_range_m[1]
        assert search.reach(p_low)[0] >= 0.5 and 1.9 < p[2] <= 1.9 + rise + 1e-9
    # No rise, no jump candidates; the standing search keeps to the points below 1.9 m.
    assert search.jump_candidates(t_now, t_cross, est, k, 0.0, lead) == []
    assert all(p[2] <= 1.9 for _, p, _ in search.candidates(t_now, t_cross, est, k))
