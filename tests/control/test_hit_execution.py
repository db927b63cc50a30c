"""rigs.hit_execution's comparison of a hit with its plan, on hand-built hits with known errors."""

from __future__ import annotations

import numpy as np
import pytest

from rigs.hit_execution import elevation_deg, hit_row, summarize


class _Plan:
    t_hit_s = 1.0
    face = "forehand"
    n_hit_W = np.array([1.0, 0.0, 0.0])
    v_racket_W_mps = np.array([4.0, 0.0, 0.0])
    v_out_C_mps = np.array([6.0, 0.0, 6.0])  # 45 deg up
    p_hit_C_m = np.array([-2.2, 0.1, 1.3])
    jump_apex_s = float("nan")


class _Hit:
    def __init__(self, n, v_c, v_out, p, t_s=1.002):
        self.t_s = t_s
        self.n_W_x, self.n_W_y, self.n_W_z = n
        self.v_C_W_x, self.v_C_W_y, self.v_C_W_z = v_c
        self.v_out_W_x, self.v_out_W_y, self.v_out_W_z = v_out
        self.p_WS_x, self.p_WS_y, self.p_WS_z = p


def _rot_z(v, deg):
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def test_a_hit_with_known_errors():
    plan = _Plan()
    v_out = np.array([np.cos(np.radians(30.0)), 0.0, np.sin(np.radians(30.0))]) * 7.0
    hit = _Hit(n=-_rot_z(plan.n_hit_W, 10.0),  # the other face's side: the same line
               v_c=_rot_z(plan.v_racket_W_mps, 20.0) * 0.75, v_out=v_out,
               p=plan.p_hit_C_m + [0.0, 0.03, 0.04])
    r = hit_row(hit, plan)
    assert r["normal_error_deg"] == pytest.approx(10.0)
    assert r["racket_direction_error_deg"] == pytest.approx(20.0)
    assert r["racket_speed_mps"] == pytest.approx(3.0)
    assert r["racket_speed_plan_mps"] == pytest.approx(4.0)
    assert r["exit_elevation_plan_deg"] == pytest.approx(45.0)
    assert r["exit_elevation_deg"] == pytest.approx(30.0)
    assert r["exit_speed_mps"] == pytest.approx(7.0)
    assert r["miss_cm"] == pytest.approx(5.0)
    assert r["dt_hit_ms"] == pytest.approx(2.0)
    assert elevation_deg([0.0, 1.0, -1.0]) == pytest.approx(-45.0)


def test_summary_per_outcome():
    plan = _Plan()
    rows = []
    for k, (deg, outcome) in enumerate([(5.0, "success"), (15.0, "net"), (25.0, "success")]):
        v_out = np.array([np.cos(np.radians(45.0 - deg)), 0.0, np.sin(np.radians(45.0 - deg))])
        hit = _Hit(n=plan.n_hit_W, v_c=_rot_z(plan.v_racket_W_mps, deg), v_out=6.0 * v_out,
                   p=plan.p_hit_C_m)
        rows.append({"serve_index": k, **hit_row(hit, plan), "outcome": outcome})
    s = summarize(rows)
    assert s["all"]["hits"] == 3 and s["net"]["hits"] == 1 and s["success"]["hits"] == 2
    assert s["all"]["racket_direction_error_deg"]["median"] == pytest.approx(15.0)
    assert s["net"]["exit_elevation_error_deg"]["median"] == pytest.approx(15.0)  # |-15|
    assert s["success"]["racket_speed_ratio"]["median"] == pytest.approx(1.0)
    assert summarize([]) == {"all": {"hits": 0}}
