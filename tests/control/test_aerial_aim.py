"""The in-flight aim of a jump return: off on the floor, zero on a body already on its path,
a bounded step that takes out most of a racket miss on the ballistic body, the face normal
held, and weights without steps."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.math import SpatialVelocity

from hb_drake.config import load_config
from hb_drake.control.aerial_aim import AerialAim, AerialAimParams
from hb_drake.models.drake_plant import set_home_state
from hb_drake.physics.drag import GRAVITY_C_MPS2


@pytest.fixture(scope="module")
def rig(drake_plant):
    plant, _, handles, _ = drake_plant
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, handles, base_xy_m=load_config().robot.base_xy_m)
    aim = AerialAim(plant, handles, AerialAimParams(window_s=0.12))
    return plant, handles, ctx, aim


def _state(plant, handles, ctx, rise_m: float, v_z_mps: float) -> np.ndarray:
    """The home stance raised by ``rise_m`` and rising at ``v_z_mps`` (the instance's q, v)."""
    work = ctx.Clone()
    X = plant.EvalBodyPoseInWorld(work, handles.pelvis)
    X.set_translation(X.translation() + np.array([0.0, 0.0, rise_m]))
    plant.SetFreeBodyPose(work, handles.pelvis, X)
    plant.SetFreeBodySpatialVelocity(work, handles.pelvis,
                                     SpatialVelocity(np.zeros(3), np.array([0.0, 0.0, v_z_mps])))
    return plant.GetPositionsAndVelocities(work, handles.model_instance)


def _racket_at(plant, handles, ctx, x, q_joints, shift=np.zeros(3)) -> np.ndarray:
    work = ctx.Clone()
    plant.SetPositionsAndVelocities(work, handles.model_instance, x)
    q = plant.GetPositions(work)
    q[handles.joint_position_indices(plant)] = q_joints
    plant.SetPositions(work, q)
    return plant.EvalBodyPoseInWorld(work, handles.racket).translation() + shift


def test_no_correction_with_a_foot_on_the_floor(rig):
    plant, handles, ctx, aim = rig
    x = plant.GetPositionsAndVelocities(ctx, handles.model_instance)
    q = plant.GetPositions(ctx)[handles.joint_position_indices(plant)]
    target = _racket_at(plant, handles, ctx, x, q) + np.array([0.05, 0.0, 0.0])
    assert aim.correction(x, q, target, 0.1) is None


def test_a_racket_on_the_ballistic_path_needs_no_correction(rig):
    plant, handles, ctx, aim = rig
    x = _state(plant, handles, ctx, 0.15, 1.0)
    q = plant.GetPositions(ctx)[handles.joint_position_indices(plant)]
    dt = 0.1
    work = ctx.Clone()
    plant.SetPositionsAndVelocities(work, handles.model_instance, x)
    v_com = plant.CalcCenterOfMassTranslationalVelocityInWorld(work, [handles.model_instance])
    shift = v_com * dt + 0.5 * GRAVITY_C_MPS2 * dt * dt
    assert shift[2] == pytest.approx(0.1 - 0.5 * 9.81 * 0.01, abs=5e-3)
    target = _racket_at(plant, handles, ctx, x, q, shift)
    dq = aim.correction(x, q, target, dt)
    assert dq is not None
    assert np.max(np.abs(dq)) < 1e-9


def test_the_step_takes_out_most_of_a_miss_on_the_swing_joints_only(rig):
    plant, handles, ctx, aim = rig
    x = _state(plant, handles, ctx, 0.15, 0.0)
    q = plant.GetPositions(ctx)[handles.joint_position_indices(plant)]
    miss = np.array([0.04, -0.03, 0.05])
    target = _racket_at(plant, handles, ctx, x, q) + miss
    dq = aim.correction(x, q, target, 0.0)
    assert dq is not None
    assert np.all(dq[:12] == 0.0)  # the legs are the jump's
    residual = np.linalg.norm(target - _racket_at(plant, handles, ctx, x, q + dq))
    assert residual < 0.3 * np.linalg.norm(miss)
    # A miss beyond max_miss_m is taken out only that far: the step stays bounded.
    far = _racket_at(plant, handles, ctx, x, q) + np.array([0.0, 0.0, 0.5])
    dq_far = aim.correction(x, q, far, 0.0)
    moved = np.linalg.norm(_racket_at(plant, handles, ctx, x, q + dq_far)
                           - _racket_at(plant, handles, ctx, x, q))
    assert 0.5 * aim.params.max_miss_m < moved < 1.2 * aim.params.max_miss_m


def _normal_at(plant, handles, ctx, x, q_joints) -> np.ndarray:
    work = ctx.Clone()
    plant.SetPositionsAndVelocities(work, handles.model_instance, x)
    q = plant.GetPositions(work)
    q[handles.joint_position_indices(plant)] = q_joints
    plant.SetPositions(work, q)
    return plant.EvalBodyPoseInWorld(work, handles.racket).rotation().matrix()[:, 2]


def test_the_step_holds_the_planned_face_normal(rig):
    plant, handles, ctx, aim = rig
    x = _state(plant, handles, ctx, 0.15, 0.0)
    q = plant.GetPositions(ctx)[handles.joint_position_indices(plant)]
    n0 = _normal_at(plant, handles, ctx, x, q)
    miss = np.array([0.04, -0.03, 0.05])
    target = _racket_at(plant, handles, ctx, x, q) + miss
    turn = {}
    for name, n_want in (("free", None), ("held", n0)):
        dq = aim.correction(x, q, target, 0.0, n_want, "forehand")
        residual = np.linalg.norm(target - _racket_at(plant, handles, ctx, x, q + dq))
        assert residual < 0.4 * np.linalg.norm(miss)
        turn[name] = np.degrees(np.arccos(np.clip(
            _normal_at(plant, handles, ctx, x, q + dq) @ n0, -1.0, 1.0)))
    assert turn["held"] < 0.5 * turn["free"]
    assert turn["free"] > 2.0  # the position alone does turn the face


def test_the_correction_is_weighted_in_and_out_without_steps(rig):
    plant, handles, ctx, aim = rig
    window = aim.params.window_s
    command = np.zeros(58)
    dq = np.zeros(29)
    dq[20] = 0.1
    lo, hi = np.full(29, -10.0), np.full(29, 10.0)
    t_hit = 5.0
    ts = np.linspace(t_hit - 1.5 * window, t_hit + 1.5 * window, 301)
    w = np.array([aim.apply(command, dq, t, t_hit, lo, hi)[20] / 0.1 for t in ts])
    assert np.all(w[np.abs(ts - t_hit) >= window] == 0.0)
    assert w.max() == pytest.approx(1.0, abs=1e-3)
    assert np.max(np.abs(np.diff(w))) < 0.05  # no step anywhere
    assert aim.opens(t_hit - 0.5 * window, t_hit) and not aim.opens(t_hit + 0.01, t_hit)
    assert not aim.opens(t_hit - 1.5 * window, t_hit)


def test_a_longer_fade_out_holds_the_correction_through_the_landing(rig):
    plant, handles, ctx, _ = rig
    held = AerialAim(plant, handles, AerialAimParams(window_s=0.12, fade_out_s=0.4))
    command, dq = np.zeros(58), np.zeros(29)
    dq[20] = 0.1
    lo, hi = np.full(29, -10.0), np.full(29, 10.0)
    w = [held.apply(command, dq, 5.0 + d, 5.0, lo, hi)[20] / 0.1 for d in (0.1, 0.2, 0.39, 0.4)]
    assert w[0] > w[1] > w[2] > 0.0 == w[3]
    assert w[1] == pytest.approx(0.5)  # half-way through the 0.4 s fade
