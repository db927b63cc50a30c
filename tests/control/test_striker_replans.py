"""Replans and the start of a swing: a swing kept when its replan finds none, and a swing that
starts from the command where reaching the ready posture first would be too fast."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.config import load_config
from hb_drake.control.striker_controller import StrikerController
from hb_drake.control.stroke_path import approach_speed, stroke_path
from hb_drake.models.robot_table import JOINT_NAMES, NUM_JOINTS
from tests.control.striker_fixtures import CROSSING_ONLY, crossing_ahead, home_plant


@pytest.fixture(scope="module")
def setup():
    return home_plant(load_config(overrides=CROSSING_ONLY))


def test_a_replan_that_finds_no_swing_keeps_the_swing_under_way(setup):
    """A swing planned for a serve stands when its replan finds none (the crossing moved out of
    reach) and is not replanned again for the same prediction; with ``replan_keeps_swing`` off
    that replan drops it for the rest posture."""
    plant, handles, x = setup
    results = {}
    for keep in (True, False):
        cfg = load_config(overrides={"striker": {**CROSSING_ONLY["striker"],
                                                 "replan_keeps_swing": keep}})
        ctl = StrikerController(plant, handles, cfg)
        plan = ctl.update_plan(ctl.initial_plan(0.0), 1.0, crossing_ahead(cfg), x)
        assert plan.swing
        t = 1.0 + cfg.striker.replan_min_interval_s
        far = crossing_ahead(cfg, dy=-1.5)  # the same serve's crossing, 1.25 m further right
        results[keep] = (ctl, plan, ctl.update_plan(plan, t, far, x), t)
    ctl, plan, kept, t = results[True]
    assert kept.traj is plan.traj and kept.t_hit_s == plan.t_hit_s and kept.swing
    np.testing.assert_array_equal(kept.p_cross_C_m, far[1:4])  # it answers the new prediction
    later = t + cfg.striker.replan_min_interval_s
    assert ctl.update_plan(kept, later, far, x) is kept  # no replan until the crossing moves on
    _, plan, dropped, _ = results[False]
    assert not dropped.swing and dropped.ik_info["no_swing_reason"] == "reach"


def test_a_swing_planned_far_from_the_ready_posture_starts_from_the_command(setup):
    """An arm at rest far from the ready posture (a follow-through) with 0.95 s to the hit:
    reaching the ready posture first would need more than ``max_prep_speed_radps``, so the
    planner swings from the command now (not through the ready posture), inside that speed."""
    plant, handles, x = setup
    cfg = load_config(overrides=CROSSING_ONLY)
    ctl = StrikerController(plant, handles, cfg)
    c = cfg.striker
    t, t_hit = 3.0, 3.95
    p_hit = crossing_ahead(cfg, t_hit)[1:4]
    q_away = ctl.q_ready.copy()
    sp = JOINT_NAMES.index("right_shoulder_pitch_joint")
    q_away[sp] -= 2.4  # 2.4 rad from ready: 1.5 x 2.4 / 0.35 s = 10.3 rad/s to get back first
    zero = np.zeros(NUM_JOINTS)
    plan = ctl._stroke.make_plan(ctl.initial_plan(0.0), t, t_hit, p_hit, x,
                                 np.array([-5.0, 0.0, -2.0]), q_away, zero, q_seed_prev=False,
                                 target_xy_m=c.return_target_xy_m,
                                 crossing=(t_hit, p_hit))  # fmt: skip
    assert plan.swing, plan.ik_info.get("no_swing_reason")
    t_w = t_hit - c.swing_duration_s
    assert abs(plan.traj.value(t_w)[sp] - ctl.q_ready[sp]) > 0.2  # not through the ready posture
    speed, _, _ = approach_speed(plan.traj, t, t_hit)
    assert speed <= c.max_prep_speed_radps
    prepared = stroke_path(t, t_hit, (q_away, zero), ctl.q_ready,
                           (plan.traj.value(t_hit), plan.traj.derivative(t_hit)),
                           plan.traj.value(t_hit + c.follow_through_s), c.swing_duration_s,
                           c.follow_through_s, c.recover_s, prepared=True)  # fmt: skip
    assert approach_speed(prepared, t, t_hit)[0] > c.max_prep_speed_radps
