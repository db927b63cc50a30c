"""Each motion and success metric against a synthetic trajectory with a known answer."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.evaluation.metrics import MotionSums, motion_sums, success_metrics

DT = 0.02  # 50 Hz


def _v_of(fn, t):
    return np.stack([fn(t)] * 3, axis=1)  # three identical joints


def test_cubic_has_constant_jerk():
    c3 = 2.5
    t = np.arange(0, 1.0, DT)
    v = _v_of(lambda t: 3 * c3 * t**2, t)  # q = c3 t^3
    s = motion_sums(v, np.zeros_like(v), DT)
    assert s.means()["jerk_radps3"] == pytest.approx(6 * c3, rel=1e-9)
    assert s.jerk_count == (len(t) - 2) * 3


def test_sine_mean_abs_acceleration():
    A, w = 0.3, 2 * np.pi * 2.0  # 2 Hz, 5 whole periods
    t = np.arange(0, 2.5 + DT / 2, DT)
    v = _v_of(lambda t: A * w * np.cos(w * t), t)
    got = motion_sums(v, np.zeros_like(v), DT).means()["joint_acc_radps2"]
    # mean |q̈| of A sin(w t) over whole periods is (2 / pi) A w^2; the forward difference of q̇
    # is the interval's mean acceleration (sinc(w dt / 2) = 0.9737 of the sample at 2 Hz).
    exact = 2 / np.pi * A * w**2
    assert got == pytest.approx(exact, rel=0.03)
    assert got != pytest.approx(exact * 1.1, rel=0.03)


def test_torque_and_segments():
    tau = np.array([[1.0, -3.0]] * 4)
    v = np.array([[0.0, 0.0], [0.0, 0.0], [10.0, 10.0], [10.0, 10.0]])  # a reset between 1 and 2
    s = motion_sums(v, tau, DT, segment_id=np.array([0, 0, 1, 1]))
    assert s.means()["torque_Nm"] == pytest.approx(2.0)
    assert s.acc_abs_sum == 0.0 and s.acc_count == 4  # one difference per segment per joint
    assert s.jerk_count == 0
    joined = motion_sums(v, tau, DT)
    assert joined.means()["joint_acc_radps2"] > 0.0


def test_sums_merge_exactly():
    rng = np.random.default_rng(0)
    v, tau = rng.normal(size=(40, 29)), rng.normal(size=(40, 29))
    a = motion_sums(v[:20], tau[:20], DT) + motion_sums(v[20:], tau[20:], DT)
    both = MotionSums(*a.as_tuple())
    assert both.acc_count == 2 * 19 * 29 and both.torque_count == 40 * 29


def test_success_metrics():
    out = ["success", "success", "success", "net", "out", "miss", "fall", "success"]
    strokes = ["F", "B", "J", "F", "B", "none", "none", "F"]
    m = success_metrics(out, strokes)
    assert m["serves"] == 8 and m["successes"] == 4
    assert m["sr"] == pytest.approx(0.5)
    assert (m["sr_f"], m["sr_b"], m["sr_j"]) == pytest.approx((2 / 8, 1 / 8, 1 / 8))
    assert m["sr_f"] + m["sr_b"] + m["sr_j"] == pytest.approx(m["sr"])
    # the referee's streaks: 3 (ended by net), then the open 1 (failures open none) -> 2
    assert m["ac"] == pytest.approx(2.0)
    assert success_metrics(["success"] * 12, ["F"] * 12)["ac"] == pytest.approx(6.0)  # 10, 2


def test_landing_error_columns_and_metrics():
    from types import SimpleNamespace

    from hb_drake.evaluation.metrics import landing_error_metrics
    from hb_drake.evaluation.records import CSV_COLUMNS, serve_row

    rec = SimpleNamespace(serve_index=3, t_s=1.0, p0_C_m=[5, 0, 1], v0_C_mps=[-8, 0, 2],
                          target_p_C_m=[-2.2, 0.1, 1.3], k_per_m=0.2, flight_time_s=0.9,
                          needs_jump=False)

    def judged(outcome, land):
        return dict(contact_t_s=1.8, stroke="F", outcome=outcome, landing_x_m=land[0],
                    landing_y_m=land[1], fell=False, predicted=True, racket_speed_mps=2.9,
                    exit_speed_mps=21.0)

    decision = dict(hit_t_s=1.9, hit_p_C_m=[-2.1, 0.1, 1.3], return_target_xy_m=[1.5, 0.0],
                    predicted_landing_xy_m=[1.7, -0.1], predicted_net_margin_m=0.4,
                    planned_speed_mps=3.2, plan="swing")
    rows = [serve_row(rec, 0, (-2.5, 0.0), judged("success", (2.1, 0.8)), MotionSums(), decision),
            serve_row(rec, 0, (-2.5, 0.0), judged("success", (1.5, 0.2)), MotionSums(), decision),
            serve_row(rec, 0, (-2.5, 0.0), judged("out", (8.0, 0.0)), MotionSums(), decision),
            serve_row(rec, 0, (-2.5, 0.0), judged("success", (1.5, 0.2)), MotionSums())]
    assert set(rows[0]) == set(CSV_COLUMNS)
    assert rows[0]["landing_error_m"] == pytest.approx(1.0)
    assert rows[0]["hit_z_m"] == pytest.approx(1.3) and rows[0]["return_target_x_m"] == 1.5
    assert np.isnan(rows[2]["landing_error_m"]) and np.isnan(rows[3]["landing_error_m"])
    assert (rows[0]["predicted_landing_x_m"], rows[0]["predicted_landing_y_m"]) == (1.7, -0.1)
    assert np.isnan(rows[3]["predicted_landing_x_m"])  # no decision: no prediction
    assert rows[0]["predicted_net_margin_m"] == 0.4
    assert np.isnan(rows[3]["predicted_net_margin_m"])
    assert rows[0]["striker_plan"] == "swing" and rows[3]["striker_plan"] == "none"
    assert rows[0]["planned_racket_speed_mps"] == 3.2
    assert np.isnan(rows[3]["planned_racket_speed_mps"])
    assert (rows[0]["racket_speed_mps"], rows[0]["exit_speed_mps"]) == (2.9, 21.0)
    no_speeds = serve_row(rec, 0, (-2.5, 0.0), dict(judged("miss", (1.0, 0.0)),
                                                     racket_speed_mps=np.nan,
                                                     exit_speed_mps=np.nan), MotionSums())
    assert np.isnan(no_speeds["racket_speed_mps"]) and np.isnan(no_speeds["exit_speed_mps"])
    m = landing_error_metrics(rows + [{}])  # a record written before the column: NaN
    assert m["landing_error_n"] == 2
    assert m["landing_error_mean_m"] == pytest.approx(0.6)
    assert m["landing_error_p90_m"] == pytest.approx(np.percentile([1.0, 0.2], 90))
