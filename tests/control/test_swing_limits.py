"""The swing's wind-up against the joint limits: the cubic Hermite segment's range, and the hit
velocity that leaves out a joint whose wind-up would pass its limit."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.trajectories import PiecewisePolynomial

from hb_drake.config import load_config
from hb_drake.control.strike_plan import hermite_range
from hb_drake.control.striker_controller import StrikerController
from hb_drake.control.stroke_planner import _SWING_JOINTS
from hb_drake.models.drake_plant import set_home_state
from hb_drake.models.robot_table import JOINT_NAMES, NUM_JOINTS
from tests.control.striker_fixtures import home_plant


def test_hermite_range_bounds_the_sampled_segment():
    """Against Drake's own cubic Hermite sampled at 4,001 points: equal to ~1e-6 (the sampling's
    own resolution), and a wind-up from rest to qd1 dips by 4/27 qd1 T."""
    rng = np.random.default_rng(0)
    for _ in range(300):
        q0, qd0, q1, qd1 = rng.normal(size=(4, 5))
        T = float(rng.uniform(0.1, 1.0))
        lo, hi = hermite_range(q0, qd0, q1, qd1, T)
        pp = PiecewisePolynomial.CubicHermite([0.0, T], np.column_stack([q0, q1]),
                                              np.column_stack([qd0, qd1]))  # fmt: skip
        Q = np.array([pp.value(t).ravel() for t in np.linspace(0.0, T, 4001)])
        assert np.all(lo <= Q.min(axis=0) + 1e-12) and np.all(hi >= Q.max(axis=0) - 1e-12)
        np.testing.assert_allclose(lo, Q.min(axis=0), atol=1e-6)
        np.testing.assert_allclose(hi, Q.max(axis=0), atol=1e-6)
    lo, hi = hermite_range([0.0], [0.0], [0.0], [3.0], 0.6)
    assert lo[0] == pytest.approx(-4.0 / 27.0 * 3.0 * 0.6) and hi[0] == 0.0


def _striker(limited: str):
    """(plant, handles, StrikerController, plant context at home) with the switch set to
    ``limited`` ("none", "backhand" or "both")."""
    cfg = load_config(overrides={"striker": {"hit_search_step_s": 0.0,
                                             "hit_velocity_in_limits": limited}})
    plant, handles, _ = home_plant(cfg)
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, handles, cfg.robot.base_xy_m)
    return plant, handles, StrikerController(plant, handles, cfg), ctx


@pytest.fixture(scope="module")
def striker_at_ready():
    return _striker(limited="both")


def _at(plant, handles, ctx, q_joints):
    q = plant.GetPositions(ctx)
    q[handles.joint_position_indices(plant)] = q_joints
    plant.SetPositions(ctx, q)
    J = plant.CalcJacobianTranslationalVelocity(
        ctx, JacobianWrtVariable.kV, handles.racket.body_frame(), np.zeros(3),
        plant.world_frame(), plant.world_frame())[:, handles.joint_velocity_indices(plant)[COLS]]
    z_R = plant.EvalBodyPoseInWorld(ctx, handles.racket).rotation().matrix()[:, 2]
    return J, z_R


COLS = np.array([JOINT_NAMES.index(n) for n in _SWING_JOINTS])
W_INV = np.diag(1.0 / np.array(list(_SWING_JOINTS.values())))


def _plain(J, v):
    """The weighted least-norm velocities of the swing joints with every joint in."""
    return W_INV @ J.T @ np.linalg.solve(J @ W_INV @ J.T + 1e-6 * np.eye(3), v)


def _passes(ctl, q, qd, T):
    lo, hi = hermite_range(q[COLS], np.zeros(len(COLS)), q[COLS], qd, T)
    return ((lo < np.minimum(ctl.q_lo[COLS], q[COLS]) - 1e-6)
            | (hi > np.maximum(ctl.q_hi[COLS], q[COLS]) + 1e-6))  # fmt: skip


def test_a_joint_whose_wind_up_passes_its_limit_keeps_only_what_stays_inside(striker_at_ready):
    """The ready posture holds the wrist pitch and yaw at their commanded limits and the elbow
    near its lower one. A 4 m/s forehand stroke along the face normal from rest there (0.6 s):
    the plain pseudo-inverse winds those joints past their limits (where the command stops, so
    they met the hit at rest). The limited solution holds them at what stays inside, the other
    joints give the racket its velocity within 2 %, every segment stays inside the limits, and
    no joint is faster than the approach's speed gate or the plain solution's fastest. A segment
    too short to wind up keeps the plain solution to the bit."""
    plant, handles, ctl, ctx = striker_at_ready
    q, zero = ctl.q_ready, np.zeros(NUM_JOINTS)
    J, z_R = _at(plant, handles, ctx, q)
    v, T = 4.0 * z_R, 0.6
    plain = _plain(J, v)
    held = _passes(ctl, q, plain, T)
    assert held.any() and not held.all()  # the scenario passes limits

    qd = ctl._stroke._hit_joint_velocity(ctx, v, q, (q, zero, T), "forehand")[COLS]
    assert np.linalg.norm(J @ qd - v) < 0.02 * np.linalg.norm(v)
    assert not _passes(ctl, q, qd, T).any()
    assert np.all(np.abs(qd[held]) < np.abs(plain[held]))
    gate = ctl._stroke._cfg.max_prep_speed_radps
    assert np.max(np.abs(qd)) <= max(np.max(np.abs(plain)), gate) + 1e-9
    short = ctl._stroke._hit_joint_velocity(ctx, v, q, (q, zero, 1e-9), "forehand")[COLS]
    assert short.tobytes() == _plain(J, v).tobytes()


def test_the_plain_hit_velocity_stands_where_the_limited_one_would_not_hold(
        striker_at_ready):
    """With the wrist roll at its lower limit too, the stroke along the face normal that turns it
    up winds it past the limit, and holding it asks the rest of the arm for more than the
    approach's speed gate or sends another joint past its limit: the plain one stands (near
    such singular postures limited solutions asked for up to 98 rad/s in the rally)."""
    plant, handles, ctl, ctx = striker_at_ready
    q, zero = ctl.q_ready.copy(), np.zeros(NUM_JOINTS)
    roll = JOINT_NAMES.index("right_wrist_roll_joint")
    q[roll] = ctl.q_lo[roll]
    J, z_R = _at(plant, handles, ctx, q)
    v = 4.0 * max((z_R, -z_R), key=lambda d: _plain(J, d)[list(COLS).index(roll)])
    plain = _plain(J, v)
    assert _passes(ctl, q, plain, 0.6)[list(COLS).index(roll)]
    qd = ctl._stroke._hit_joint_velocity(ctx, v, q, (q, zero, 0.6), "forehand")[COLS]
    np.testing.assert_allclose(qd, plain, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("setting, limited_faces",
                         [("none", ()), ("backhand", ("backhand",))])  # fmt: skip
def test_the_setting_names_the_strokes_it_limits(setting, limited_faces):
    """The strokes ``hit_velocity_in_limits`` does not name keep the plain pseudo-inverse's hit
    velocity, to the bit, even where its wind-up passes a limit; those it names get one inside
    the limits (the ready posture's stroke along the face normal, as above)."""
    assert load_config().striker.hit_velocity_in_limits == "backhand"  # the default
    plant, handles, ctl, ctx = _striker(limited=setting)
    q, zero = ctl.q_ready, np.zeros(NUM_JOINTS)
    J, z_R = _at(plant, handles, ctx, q)
    v = 4.0 * z_R
    plain = _plain(J, v)
    assert _passes(ctl, q, plain, 0.6).any()
    for face in ("forehand", "backhand"):
        qd = ctl._stroke._hit_joint_velocity(ctx, v, q, (q, zero, 0.6), face)[COLS]
        if face in limited_faces:
            assert not _passes(ctl, q, qd, 0.6).any()
        else:
            assert qd.tobytes() == plain.tobytes()
