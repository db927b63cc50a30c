"""The string-bed impact model against hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hb_drake.config import load_config
from hb_drake.models import robot_table
from hb_drake.physics.drag import drag_acceleration
from hb_drake.models.string_bed import StringBedParams, default_string_bed_params
from hb_drake.physics.impact import impact_force_N, impact_velocity, predict_step_hit, swept_hit

P = StringBedParams(restitution=0.5, friction=0.3, net_radius_m=0.1,
                    net_half_thickness_m=0.0075, shuttle_radius_m=0.014)  # fmt: skip
Z = np.array([0.0, 0.0, 1.0])


def test_default_params_come_from_the_table_and_config():
    p = default_string_bed_params()
    t = robot_table()
    assert p.restitution == t.impact_restitution == 0.5
    assert p.friction == t.impact_friction == 0.3
    assert p.net_radius_m == t.racket.net.radius_m
    assert p.net_half_thickness_m == t.racket.net.half_thickness_m
    assert p.shuttle_radius_m == load_config().shuttle.contact_radius_m


def test_normal_impact_static_racket():
    v = impact_velocity([0, 0, -10.0], [0, 0, 0], Z, P)
    np.testing.assert_allclose(v, [0, 0, 5.0])


def test_moving_racket_shuttle_at_rest_leaves_at_one_plus_e():
    v = impact_velocity([0, 0, 0.0], [0, 0, 20.0], Z, P)
    np.testing.assert_allclose(v, [0, 0, 30.0])  # (1 + e) v_R


def test_oblique_sliding_and_sticking():
    # u_t = 5, u_n = -10: friction impulse mu (1+e) 10 = 4.5 < 5 -> slides, u_t' = 0.5.
    np.testing.assert_allclose(impact_velocity([5.0, 0, -10.0], [0, 0, 0], Z, P), [0.5, 0, 5.0])
    # u_t = 1 < 4.5 -> sticks, u_t' = 0.
    np.testing.assert_allclose(impact_velocity([1.0, 0, -10.0], [0, 0, 0], Z, P), [0, 0, 5.0])


def test_receding_shuttle_is_not_changed():
    np.testing.assert_allclose(impact_velocity([1.0, 2.0, 3.0], [0, 0, 0], Z, P), [1, 2, 3])


def test_swept_hit_cannot_tunnel_and_reports_side_and_time():
    slab = P.net_half_thickness_m + P.shuttle_radius_m
    hit, s, side = swept_hit([0.02, 0.0, 0.5], [0.02, 0.0, -0.5], P)  # 1000 m/s at 1 kHz
    assert hit and side == 1.0
    assert s == pytest.approx((0.5 - slab) / 1.0)
    hit, s, side = swept_hit([0.0, 0.0, -0.3], [0.0, 0.0, 0.3], P)
    assert hit and side == -1.0
    assert not swept_hit([0.0, 0.0, 0.3], [0.0, 0.0, 0.5], P)[0]  # receding
    assert not swept_hit([0.15, 0.0, 0.3], [0.15, 0.0, -0.3], P)[0]  # outside the disc
    assert not swept_hit([0.0, 0.0, 0.3], [0.0, 0.0, 0.1], P)[0]  # does not reach the slab


def test_predict_step_hit_is_frame_invariant():
    """The same relative motion, rotated and translated into W, gives the rotated answer."""
    rng = np.random.default_rng(3)
    R = Rotation.random(random_state=rng).as_matrix()
    p_R = rng.normal(size=3)
    w_R = np.array([0.0, 0.0, 0.0])
    dt = 1e-3
    # In R: shuttle 30 mm above the face, moving at -12 m/s along z and 4 m/s along x.
    p_S_R, v_S_R = np.array([0.01, 0.02, 0.03]), np.array([4.0, 0.0, -12.0])
    v_rack_R = np.array([0.0, 0.0, 3.0])
    hit = predict_step_hit(R, p_R, R @ w_R, R @ v_rack_R, p_R + R @ p_S_R, R @ v_S_R, dt, P)
    assert hit.hit and hit.side == 1.0
    expected_R = impact_velocity(v_S_R, v_rack_R, Z, P)
    np.testing.assert_allclose(hit.v_out_W_mps, R @ expected_R, atol=1e-12)
    np.testing.assert_allclose(hit.n_W, R @ Z, atol=1e-12)
    slab = P.net_half_thickness_m + P.shuttle_radius_m
    assert hit.s == pytest.approx((0.03 - slab) / (15.0 * dt))


def test_spinning_racket_contact_point_velocity():
    """Racket spinning about y_R: the face point at x_R = 0.05 moves along z_R at -w_y 0.05;
    a shuttle at rest 1 mm above the slab there is hit by that point only when the face comes
    toward it."""
    w = np.array([0.0, 40.0, 0.0])  # the point (0.05, 0, 0) moves toward -z_R at 2 m/s
    p_S = np.array([0.05, 0.0, 0.0225])  # slab surface at 0.0215
    hit = predict_step_hit(np.eye(3), np.zeros(3), w, np.zeros(3), p_S, np.zeros(3), 1e-3, P)
    assert not hit.hit  # face receding
    hit = predict_step_hit(np.eye(3), np.zeros(3), -w, np.zeros(3), p_S, np.zeros(3), 1e-3, P)
    assert hit.hit
    # v_C = w x r with r = (0.05, 0, h): +z_R at 40 * 0.05 = 2 m/s (plus -x_R at 40 h).
    assert hit.v_C_W_mps[2] == pytest.approx(2.0, rel=1e-2)
    assert hit.v_C_W_mps[0] == pytest.approx(-40.0 * P.net_half_thickness_m, abs=0.05)
    assert hit.v_out_W_mps[2] == pytest.approx((1 + P.restitution) * 2.0, rel=0.01)


def test_batched_prediction_matches_single_calls():
    rng = np.random.default_rng(5)
    n = 64
    R = Rotation.random(n, random_state=rng).as_matrix()
    p_R = rng.normal(size=(n, 3))
    w = rng.normal(scale=20.0, size=(n, 3))
    v_R = rng.normal(scale=10.0, size=(n, 3))
    p_S = p_R + np.einsum("nij,nj->ni", R, rng.uniform([-0.1, -0.1, -0.05], [0.1, 0.1, 0.05],
                                                       size=(n, 3)))  # fmt: skip
    v_S = rng.normal(scale=10.0, size=(n, 3))
    batch = predict_step_hit(R, p_R, w, v_R, p_S, v_S, 1e-3, P)
    assert 0 < batch.hit.sum() < n
    for i in range(n):
        one = predict_step_hit(R[i], p_R[i], w[i], v_R[i], p_S[i], v_S[i], 1e-3, P)
        assert bool(one.hit) == bool(batch.hit[i])
        np.testing.assert_allclose(one.v_out_W_mps, batch.v_out_W_mps[i], atol=1e-12)


def test_impact_force_gives_v_out_after_one_euler_step():
    v_in, v_out = np.array([3.0, -1.0, -12.0]), np.array([9.0, 2.0, 8.0])
    m, dt, k = 0.005, 1e-3, 0.2
    f = impact_force_N(v_in, v_out, m, dt, k)
    v1 = v_in + dt * (f / m + drag_acceleration(v_in, k))  # drag_acceleration includes g
    np.testing.assert_allclose(v1, v_out, atol=1e-12)


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="restitution"):
        StringBedParams(1.5, 0.3, 0.1, 0.0075, 0.014)
    with pytest.raises(ValueError, match="friction"):
        StringBedParams(0.5, -0.1, 0.1, 0.0075, 0.014)
