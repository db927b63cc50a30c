"""Target, regularization and composition terms against hand-computed values."""

import math

import numpy as np
import pytest

from training.rewards import composition, regularization, target

ID = np.array([1.0, 0.0, 0.0, 0.0])


def test_racket_position_and_velocity():
    p = np.array([[1.0, 0.0, 1.5]])
    t = np.array([[1.1, 0.0, 1.5]])
    np.testing.assert_allclose(target.racket_position(p, t, 0.01), [math.exp(-1.0)])
    v = np.array([[3.0, 0.0, 0.0]])
    vt = np.array([[4.0, 1.0, 0.0]])
    np.testing.assert_allclose(target.racket_velocity(v, vt, 2.0), [math.exp(-1.0)])


def test_racket_face_forehand_backhand_and_angle():
    # Identity racket: forehand normal +z, backhand normal -z.
    q = np.stack([ID, ID, ID])
    sign = np.array([1.0, -1.0, 1.0])
    n_t = np.array([[0.0, 0.0, 2.0], [0.0, 0.0, -1.0],
                    [math.sin(0.5), 0.0, math.cos(0.5)]])  # fmt: skip
    r = target.racket_face(q, sign, n_t, 0.25)
    np.testing.assert_allclose(r, [1.0, 1.0, math.exp(-1.0)], rtol=1e-9)
    # Wrong face: 180 deg off.
    np.testing.assert_allclose(target.racket_face(ID[None], np.array([-1.0]),
                                                  np.array([[0, 0, 1.0]]), math.pi**2),
                               [math.exp(-1.0)])  # fmt: skip


def test_action_rate():
    a = np.array([[1.0, 2.0], [0.0, 0.0]])
    b = np.array([[0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(regularization.action_rate(a, b), [5.0, 0.0])


def test_joint_limits_soft_range():
    lo = np.array([-1.0, 0.0])
    hi = np.array([1.0, 2.0])
    # soft 0.9: [-0.9, 0.9] and [0.1, 1.9]
    q = np.array([[0.95, 1.0], [0.0, 0.0], [-2.0, 2.5]])
    np.testing.assert_allclose(regularization.joint_limits(q, lo, hi, 0.9),
                               [0.05, 0.1, 1.1 + 0.6], atol=1e-12)  # fmt: skip
    with pytest.raises(ValueError):
        regularization.joint_limits(q, lo, hi, 0.0)


def test_self_collision_proxy():
    a = np.array([[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]])
    b = np.array([[[0.05, 0.0, 0.0], [1.0, 0.0, 0.0]]])
    np.testing.assert_allclose(regularization.self_collision_proxy(a, b, np.array([0.1, 0.2])),
                               [0.05])  # fmt: skip


def test_air_time_and_rapid_stepping():
    dt = 0.02
    air = np.zeros((1, 2))
    # Foot 0 lifts for 2 ticks and lands (flight 3 ticks = 0.06 s); foot 1 stays down.
    contacts = [[False, True], [False, True], [True, True]]
    landed = None
    for c in contacts:
        air, touchdown, landed = regularization.advance_air_time(air, np.array([c]), dt)
    np.testing.assert_array_equal(touchdown, [[True, False]])
    np.testing.assert_allclose(landed, [[0.04 + dt, 0.0]])
    np.testing.assert_allclose(air, [[0.0, 0.0]])
    # min air 0.1 s -> penalty 0.1 - 0.06 = 0.04; a long step gives none.
    np.testing.assert_allclose(regularization.rapid_stepping(touchdown, landed, 0.1), [0.04])
    np.testing.assert_allclose(regularization.rapid_stepping(touchdown, landed, 0.05), [0.0])


def test_hit_window_mask():
    tick = np.array([8, 10, 13, 5, 5])
    hits = np.array([[10, -1], [10, 30], [10, 30], [-1, -1], [3, 7]])
    np.testing.assert_array_equal(composition.hit_window_mask(tick, hits, 2),
                                  [True, True, False, False, True])  # fmt: skip


def test_compose_reward_switches_on_window_and_sums_parts():
    track = {"a": np.array([1.0, 1.0]), "b": np.array([0.5, 0.5])}
    tgt = {"c": np.array([0.2, 0.2])}
    reg = {"d": np.array([2.0, 0.0])}
    total, parts = composition.compose_reward(
        track, tgt, reg, np.array([False, True]), {"a": 2.0, "b": 1.0}, {"c": 10.0}, {"d": 0.5},
        reg_scale=0.1)
    # world 0: 2*1 + 0.5 - 0.1*0.5*2 = 2.4; world 1: 10*0.2 - 0 = 2.0
    np.testing.assert_allclose(total, [2.4, 2.0])
    np.testing.assert_allclose(sum(parts.values()), total)
    assert set(parts) == {"track/a", "track/b", "target/c", "reg/d"}
    with pytest.raises(KeyError, match="do not match"):
        composition.weighted_sum({"a": np.ones(1)}, {"b": 1.0})
