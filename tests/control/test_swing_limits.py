"""The swing's wind-up against the joint limits: the cubic Hermite segment's range, and the hit
velocity that leaves out a joint whose wind-up would pass its limit."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder
from pydrake.trajectories import PiecewisePolynomial

from hb_drake.config import load_config
from hb_drake.control.stance_gains import apply_stance_gains
from hb_drake.control.strike_plan import hermite_range
from hb_drake.control.striker_controller import StrikerController
from hb_drake.control.stroke_planner import _SWING_JOINTS
from hb_drake.models.drake_plant import add_g1_racket, set_home_state
from hb_drake.models.robot_table import JOINT_NAMES, NUM_JOINTS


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


@pytest.fixture(scope="module")
def planner_at_ready():
    cfg = load_config(overrides={"striker": {"hit_search_step_s": 0.0}})
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    handles = add_g1_racket(plant, sg, cfg)
    apply_stance_gains(plant, handles, cfg.striker)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, handles, cfg.robot.base_xy_m)
    ctl = StrikerController(plant, handles, cfg)
    # The ready posture with the wrist roll at its lower commanded limit (where a recovery from
    # a backhand can leave it when the next swing starts).
    q_hit = ctl.q_ready.copy()
    roll = JOINT_NAMES.index("right_wrist_roll_joint")
    q_hit[roll] = ctl.q_lo[roll]
    q = plant.GetPositions(ctx)
    q[handles.joint_position_indices(plant)] = q_hit
    plant.SetPositions(ctx, q)
    return plant, handles, ctl, ctx, q_hit


def test_a_joint_whose_wind_up_passes_its_limit_is_left_out_of_the_hit_velocity(planner_at_ready):
    """A swing from rest to a hit posture with the wrist roll at its lower commanded limit: a
    racket velocity whose least-norm joint velocities turn the wrist roll up winds it down past
    that limit first (where the command stops, so the joint met the hit at rest: racket speeds
    of 0.4-0.6 of the plan in the rally's backhands). The hit velocity leaves that joint out,
    still gives the racket its velocity, and every swing joint's segment stays inside the
    limits."""
    plant, handles, ctl, ctx, q_ready = planner_at_ready
    planner = ctl._stroke
    cols = np.array([JOINT_NAMES.index(n) for n in _SWING_JOINTS])
    roll = list(_SWING_JOINTS).index("right_wrist_roll_joint")
    zero = np.zeros(NUM_JOINTS)
    J = plant.CalcJacobianTranslationalVelocity(
        ctx, JacobianWrtVariable.kV, handles.racket.body_frame(), np.zeros(3),
        plant.world_frame(), plant.world_frame())[:, handles.joint_velocity_indices(plant)[cols]]
    Winv = np.diag(1.0 / np.array(list(_SWING_JOINTS.values())))

    def plain(v):  # the weighted least-norm velocities with every joint in
        return Winv @ J.T @ np.linalg.solve(J @ Winv @ J.T + 1e-6 * np.eye(3), v)

    # A 4 m/s stroke along the racket's face normal (the planner's racket velocity), the way
    # whose plain solution turns the wrist roll up, away from its limit.
    z_R = plant.EvalBodyPoseInWorld(ctx, handles.racket).rotation().matrix()[:, 2]
    v = 4.0 * max((z_R, -z_R), key=lambda d: plain(d)[roll])
    assert plain(v)[roll] > 0.0
    T = 0.6
    plain_lo, _ = hermite_range(q_ready[cols], zero[cols], q_ready[cols], plain(v), T)
    assert plain_lo[roll] < ctl.q_lo[cols[roll]] - 0.05  # the scenario passes the limit

    qd = planner._hit_joint_velocity(ctx, v, q_ready, (q_ready, zero, T))
    assert np.linalg.norm(J @ qd[cols] - v) < 0.02 * np.linalg.norm(v)  # within 2 %
    assert 0.0 <= qd[cols[roll]] < 0.5 * plain(v)[roll]
    lo, hi = hermite_range(q_ready[cols], zero[cols], q_ready[cols], qd[cols], T)
    assert np.all(lo >= np.minimum(ctl.q_lo[cols], q_ready[cols]) - 1e-9)
    assert np.all(hi <= np.maximum(ctl.q_hi[cols], q_ready[cols]) + 1e-9)
    # Away from every limit (a short segment barely winds up) the plain solution is kept.
    np.testing.assert_allclose(planner._hit_joint_velocity(ctx, v, q_ready, (q_ready, zero, 1e-9))
                               [cols], plain(v), rtol=1e-12, atol=1e-12)  # fmt: skip
