"""The stroke's joint path (``hb_drake.control.stroke_path``): its knots and its approach
speed."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.control.stroke_path import approach_speed, stroke_path
from hb_drake.models.robot_table import NUM_JOINTS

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
