"""Tracking terms against hand-computed values on tiny fake batches."""

import math

import numpy as np
import pytest

from training.rewards import tracking
from training.rewards.kernels import exp_kernel
from training.rewards.rotations import yaw_quat

ID = np.array([1.0, 0.0, 0.0, 0.0])


def qz(angle):
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


def qx(angle):
    return np.array([math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0])


def test_exp_kernel_values_and_bad_sigma():
    assert exp_kernel(0.0, 0.5) == 1.0
    assert exp_kernel(0.5, 0.5) == pytest.approx(math.exp(-1.0))
    with pytest.raises(ValueError, match="sigma"):
        exp_kernel(1.0, 0.0)


def test_root_position():
    p = np.array([[0.0, 0.0, 0.8], [0.3, 0.4, 0.8]])
    ref = np.array([[0.0, 0.0, 0.8], [0.0, 0.0, 0.8]])
    r = tracking.root_position(p, ref, sigma_m2=0.25)
    # |d|^2 = 0.09 + 0.16 = 0.25 -> exp(-1)
    np.testing.assert_allclose(r, [1.0, math.exp(-1.0)])


def test_root_orientation_angle_and_double_cover():
    q = np.stack([qz(0.3), -qz(0.3), qx(0.5)])
    ref = np.stack([ID, ID, qx(0.1)])
    r = tracking.root_orientation(q, ref, sigma_rad2=0.1)
    np.testing.assert_allclose(r, np.exp(-np.array([0.09, 0.09, 0.16]) / 0.1), rtol=1e-9)


def test_root_linear_velocity():
    v = np.array([[1.0, 0.0, 0.0]])
    ref = np.array([[0.0, 2.0, 0.0]])
    np.testing.assert_allclose(tracking.root_linear_velocity(v, ref, 5.0), [math.exp(-1.0)])


def test_joint_position_is_mean_over_joints():
    q = np.zeros((1, 4))
    ref = np.array([[0.2, 0.0, 0.0, 0.0]])
    # mean sq = 0.04 / 4 = 0.01
    np.testing.assert_allclose(tracking.joint_position(q, ref, 0.01), [math.exp(-1.0)])


def test_body_relative_position_invariant_to_anchor_pose_and_hand_value():
    # Reference: anchor at origin heading +x; body 0 at (1, 0, 0.5), body 1 at (0, 1, 0).
    ref_b = np.array([[[1.0, 0.0, 0.5], [0.0, 1.0, 0.0]]])
    ref_a = np.zeros((1, 3))
    # Robot: the same shape translated by (2, 3, 0) and turned 90 deg about z: invariant.
    turn = qz(math.pi / 2)
    rob_b = np.array([[[2.0, 4.0, 0.5], [1.0, 3.0, 0.0]]])
    rob_a = np.array([[2.0, 3.0, 0.0]])
    r = tracking.body_relative_position(rob_b, rob_a, turn[None], ref_b, ref_a, ID[None], 0.1)
    np.testing.assert_allclose(r, [1.0], atol=1e-12)
    # Move body 1 by 0.2 m: mean_b |d|^2 = (0 + 0.04) / 2 = 0.02.
    rob_b2 = rob_b.copy()
    rob_b2[0, 1, 2] += 0.2
    r2 = tracking.body_relative_position(rob_b2, rob_a, turn[None], ref_b, ref_a, ID[None], 0.02)
    np.testing.assert_allclose(r2, [math.exp(-1.0)])


def test_body_relative_position_ignores_anchor_tilt():
    # Only the heading of the anchor matters; a pitched anchor with the same yaw changes nothing.
    ref_b = np.array([[[1.0, 0.0, 0.5]]])
    r = tracking.body_relative_position(ref_b, np.zeros((1, 3)), qx(0.4)[None], ref_b,
                                        np.zeros((1, 3)), ID[None], 0.1)  # fmt: skip
    np.testing.assert_allclose(r, [1.0], atol=1e-12)


def test_body_relative_orientation():
    # Robot anchor turned by 90 deg yaw and body turned with it: zero error.
    a = qz(math.pi / 2)[None]
    body = np.stack([qz(math.pi / 2), qz(math.pi / 2)])[None]
    ref_body = np.stack([ID, ID])[None]
    r = tracking.body_relative_orientation(body, a, ref_body, ID[None], 0.1)
    np.testing.assert_allclose(r, [1.0], atol=1e-12)
    # One body additionally rolled by 0.3 rad: mean angle^2 = 0.09 / 2.
    from training.rewards.rotations import quat_multiply

    body2 = body.copy()
    body2[0, 1] = quat_multiply(qz(math.pi / 2), qx(0.3))
    r2 = tracking.body_relative_orientation(body2, a, ref_body, ID[None], 0.045)
    np.testing.assert_allclose(r2, [math.exp(-1.0)], rtol=1e-9)


def test_body_velocities_in_heading_frame():
    # Robot heading +y (yaw 90 deg) moving along +y matches a reference heading +x moving +x.
    v = np.array([[[0.0, 1.0, 0.0]]])
    v_ref = np.array([[[1.0, 0.0, 0.0]]])
    a = yaw_quat(np.array([math.pi / 2]))
    np.testing.assert_allclose(tracking.body_linear_velocity(v, a, v_ref, ID[None], 1.0), [1.0],
                               atol=1e-12)  # fmt: skip
    # Same heading, |dv|^2 = 4 over one body.
    np.testing.assert_allclose(
        tracking.body_linear_velocity(v, ID[None], -v, ID[None], 4.0), [math.exp(-1.0)])
    w = np.array([[[0.0, 0.0, 3.0], [0.0, 0.0, 0.0]]])
    w_ref = np.zeros_like(w)
    # mean over 2 bodies of |dw|^2 = 9 / 2.
    np.testing.assert_allclose(
        tracking.body_angular_velocity(w, ID[None], w_ref, ID[None], 4.5), [math.exp(-1.0)])
