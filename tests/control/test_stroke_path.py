"""The stroke's joint path (``hb_drake.control.stroke_path``) and the stroke planner's choice of
where its swing starts."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from hb_drake.config import load_config
from hb_drake.control.stance_gains import apply_stance_gains
from hb_drake.control.striker_controller import StrikerController
from hb_drake.control.stroke_path import approach_speed, stroke_path
from hb_drake.models.drake_plant import add_g1_racket, set_home_state
from hb_drake.models.robot_table import JOINT_NAMES, NUM_JOINTS

T_SWING, T_FOLLOW, T_RECOVER = 0.6, 0.8, 1.5


def _knots(n=NUM_JOINTS, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1.0, 1.0, n) for _ in range(5)]


def test_a_prepared_path_rests_at_the_ready_posture_before_the_hit():
    q0, qd0, q_ready, q_hit, qd_hit = _knots()
    q_f = q_hit + 0.1
    path = stroke_path(0.0, 1.0, (q0, qd0), q_ready, (q_hit, qd_hit), q_f, T_SWING, T_FOLLOW,
                       T_RECOVER, prepared=True)  # fmt: skip
    direct = stroke_path(0.0, 1.0, (q0, qd0), q_ready, (q_hit, qd_hit), q_f, T_SWING, T_FOLLOW,
                         T_RECOVER, prepared=False)  # fmt: skip
    for traj in (path, direct):
        np.testing.assert_allclose(traj.value(0.0), q0, atol=1e-12)
        np.testing.assert_allclose(traj.derivative(0.0), qd0, atol=1e-12)
        np.testing.assert_allclose(traj.value(1.0), q_hit, atol=1e-12)
        np.testing.assert_allclose(traj.derivative(1.0), qd_hit, atol=1e-12)
        np.testing.assert_allclose(traj.value(1.0 + T_FOLLOW), q_f, atol=1e-12)
        np.testing.assert_allclose(traj.value(1.0 + T_FOLLOW + T_RECOVER), q_ready, atol=1e-12)
    np.testing.assert_allclose(path.value(1.0 - T_SWING), q_ready, atol=1e-12)
    np.testing.assert_allclose(path.derivative(1.0 - T_SWING), 0.0, atol=1e-12)
    assert np.abs(direct.value(1.0 - T_SWING) - q_ready).max() > 0.1


def test_the_approach_speed_is_the_fastest_joint_before_the_hit():
    q0 = np.zeros(NUM_JOINTS)
    q_ready = q0.copy()
    q_ready[3] = 1.5  # a rest-to-rest move of 1.5 rad over 0.4 s peaks at 1.5 * 1.5 / 0.4
    path = stroke_path(0.0, 1.0, (q0, q0), q_ready, (q_ready, q0), q_ready, T_SWING, T_FOLLOW,
                       T_RECOVER, prepared=True)  # fmt: skip
    speed, joint, before_s = approach_speed(path, 0.0, 1.0, samples=201)
    assert joint == 3
    assert speed == pytest.approx(1.5 * 1.5 / 0.4, rel=1e-3)
    assert before_s == pytest.approx(0.8, abs=0.01)  # mid-move, 0.2 s after the start


def test_bad_timing_raises():
    q0, qd0, q_ready, q_hit, qd_hit = _knots()
    with pytest.raises(ValueError, match="prepared"):
        stroke_path(0.5, 1.0, (q0, qd0), q_ready, (q_hit, qd_hit), q_hit, T_SWING, T_FOLLOW,
                    T_RECOVER, prepared=True)  # fmt: skip
    with pytest.raises(ValueError, match="after the start"):
        stroke_path(1.0, 1.0, (q0, qd0), q_ready, (q_hit, qd_hit), q_hit, T_SWING, T_FOLLOW,
                    T_RECOVER, prepared=False)  # fmt: skip


def test_a_swing_planned_far_from_the_ready_posture_starts_from_the_command():
    """An arm at rest far from the ready posture (a follow-through) with 0.95 s to the hit:
    reaching the ready posture first would need more than ``max_prep_speed_radps``, so the
    planner swings from the command now (not through the ready posture), inside that speed."""
    cfg = load_config(overrides={"striker": {"hit_search_step_s": 0.0}})
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    handles = add_g1_racket(plant, sg, cfg)
    apply_stance_gains(plant, handles, cfg.striker)
    plant.Finalize()
    pc = plant.CreateDefaultContext()
    set_home_state(plant, pc, handles, cfg.robot.base_xy_m)
    x = plant.GetPositionsAndVelocities(pc, handles.model_instance)
    ctl = StrikerController(plant, handles, cfg)
    c = cfg.striker
    base = np.asarray(cfg.robot.base_xy_m)
    p_hit = np.array([base[0] + 0.35, base[1] - 0.25, 1.35])
    t, t_hit = 3.0, 3.95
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
