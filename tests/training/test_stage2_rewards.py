"""Stage 2 reward terms against hand-computed values (tiny batched inputs, no env)."""

from __future__ import annotations

import numpy as np
import pytest

from training.tasks import stage2_rewards as R

T, F = np.array([True]), np.array([False])


def test_hitting_direction_is_unit_and_rises():
    d = R.hitting_direction(np.array([[-2.0, 0.0, 1.5]]), (3.0, 0.0, 0.0), np.pi / 6)
    np.testing.assert_allclose(d, [[np.cos(np.pi / 6), 0.0, 0.5]], atol=1e-12)
    d = R.hitting_direction(np.array([[0.0, 0.0, 1.0]]), (0.0, 4.0, 0.0), 0.0)
    np.testing.assert_allclose(d, [[0.0, 1.0, 0.0]], atol=1e-12)


def test_pre_contact_terms():
    # dy = (0.3 - 0.1) - 0.0 = 0.2 -> exp(-0.04 / 0.25)
    v = R.lateral_alignment(np.array([0.3, 0.3]), np.array([0.1, 0.1]), 0.0, 0.25,
                            np.array([True, False]))  # fmt: skip
    np.testing.assert_allclose(v, [np.exp(-0.16), 0.0])
    # d^2 = 0.3^2 + 0.4^2 = 0.25 -> exp(-1)
    v = R.racket_distance(np.array([[0.0, 0.0, 1.0]]), np.array([[0.3, 0.4, 1.0]]), 0.25, T)
    np.testing.assert_allclose(v, [np.exp(-1.0)])
    # racket moving along +x, hit direction 60 deg up from +x in the x-z plane -> cos 60 = 0.5
    h = np.array([[0.5, 0.0, np.sqrt(3) / 2]])
    p_r, p_s = np.array([[0.0, 0.0, 1.0]]), np.array([[0.5, 0.0, 1.0]])
    v = R.racket_direction(np.array([[3.0, 0.0, 0.0]]), p_r, p_s, h, 1.0, T)
    np.testing.assert_allclose(v, [0.5])
    # too far (0.5 m > radius 0.4) or moving away: 0
    assert R.racket_direction(np.array([[3.0, 0, 0]]), p_r, p_s, h, 0.4, T)[0] == 0.0
    assert R.racket_direction(np.array([[-3.0, 0, 0]]), p_r, p_s, h, 1.0, T)[0] == 0.0


def test_impact_terms():
    v = R.racket_speed(np.array([[3.0, 4.0, 0.0], [30.0, 0, 0]]), np.array([True, True]), 10.0)
    np.testing.assert_allclose(v, [0.5, 1.0])
    assert R.racket_speed(np.array([[3.0, 4.0, 0.0]]), F, 10.0)[0] == 0.0
    n = np.array([[0.0, 0.0, 2.0]])  # not unit: normalized inside
    h = np.array([[0.6, 0.0, 0.8]])
    np.testing.assert_allclose(R.face_alignment(n, h, T), [0.8])
    np.testing.assert_allclose(R.face_alignment(-n, h, T), [0.0])


def test_post_contact_terms():
    v = R.toward_opponent(np.array([[4.0, 1.0, 2.0], [-3.0, 0, 0], [20.0, 0, 0]]),
                          np.array([True, True, True]), 8.0)  # fmt: skip
    np.testing.assert_allclose(v, [0.5, 0.0, 1.0])
    crossed = np.array([True, True, True, False])
    direction = np.array([1.0, -1.0, 1.0, 1.0])
    returned = np.array([True, True, False, True])
    np.testing.assert_array_equal(R.clears_net(crossed, direction, returned), [1, 0, 0, 0])
    land = np.array([[3.0, 2.0, 0.01], [7.0, 0.0, 0.01], [3.0, -2.7, 0.01], [-1.0, 0, 0.01]])
    v = R.lands_in(np.array([True] * 4), land, np.array([True] * 4), 6.7, 5.18)
    np.testing.assert_array_equal(v, [1, 0, 0, 0])


def test_jump_terms():
    v = R.elevated_contact(np.array([2.0, 2.0, 1.0]), np.array([True, True, True]),
                           np.array([True, False, True]), 1.6, 0.8)  # fmt: skip
    np.testing.assert_allclose(v, [0.5, 0.0, 0.0])
    np.testing.assert_allclose(R.upward_motion(np.array([0.5, -1.0]), np.array([True, True]),
                                               2.0), [0.25, 0.0])  # fmt: skip
    air = np.array([[False, False], [True, False]])
    np.testing.assert_array_equal(R.aerial_strike(air, np.array([True, True]),
                                                  np.array([True, True])), [1, 0])  # fmt: skip
    np.testing.assert_array_equal(R.needless_jump(air, np.array([False, False])), [1, 0])
    np.testing.assert_array_equal(R.needless_jump(air, np.array([True, False])), [0, 0])


def test_regularization_terms():
    np.testing.assert_allclose(R.upright(np.array([[0.6, 0.0, -0.8], [0, 0, -1.0]])), [0.36, 0])
    np.testing.assert_allclose(R.base_height(np.array([0.7]), 0.78), [0.0064])
    hit = np.array([True, True, False])
    np.testing.assert_array_equal(R.prolonged_contact(hit, np.array([1, 2, 3])), [0, 1, 0])


def test_weighted_sum():
    v = R.weighted_sum({"a": np.array([1.0, 2.0]), "b": np.array([3.0, 4.0])}, {"a": 2.0, "b": -1})
    np.testing.assert_allclose(v, [-1.0, 0.0])
    with pytest.raises(KeyError):
        R.weighted_sum({"a": np.ones(1)}, {"c": 1.0})
