"""The balance QP under a hand-built arm disturbance: the centre of pressure stays inside the
support polygon (where the same arm acceleration with the body held still would need it
outside), the forces obey the friction pyramid, and the answer satisfies the dynamics."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant

from hb_drake.control.balance_model import DrakeBalanceModel
from hb_drake.control.balance_qp import NUM_BASE_V, BalanceQp, BalanceQpParams
from hb_drake.models.drake_plant import add_g1_racket, set_home_state
from hb_drake.models.robot_table import JOINT_NAMES, robot_table

# A forehand throw's peak: shoulder pitch/roll, elbow and waist yaw accelerating hard.
_THROW_RADPS2 = {"right_shoulder_pitch_joint": -120.0, "right_shoulder_roll_joint": -60.0,
                 "right_elbow_joint": -80.0, "waist_yaw_joint": 40.0}  # fmt: skip


@pytest.fixture(scope="module")
def standing():
    plant = MultibodyPlant(1e-3)
    h = add_g1_racket(plant)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, h)
    plant.SetFreeBodyPose(ctx, h.shuttle, RigidTransform([6.0, 0.0, 3.0]))
    model = DrakeBalanceModel(plant, h)
    return plant, h, ctx, model


def _throw_inputs(model, ctx):
    q_home = robot_table().home_q_rad().astype(float)
    a = np.zeros(len(q_home))
    for name, acc in _THROW_RADPS2.items():
        a[JOINT_NAMES.index(name)] = acc
    c_z = model.com_state(ctx)[0][2]
    # q_d = q and v_d = v: the reference is exactly the throw's acceleration.
    return model.inputs(ctx, q_home, np.zeros(len(q_home)), a, c_z)


def _cop_from_base_wrench(wrench_base: np.ndarray, p_Po_W: np.ndarray) -> np.ndarray:
    """CoP (x, y) on z = 0 of the ground wrench acting as the floating base's generalized force
    [torque about the pelvis origin Po; force] (Drake's free-body v = [w_WP, v_WPo] in W)."""
    tau_Po, F = wrench_base[:3], wrench_base[3:]
    tau_O = tau_Po + np.cross(p_Po_W, F)
    return np.array([-tau_O[1] / F[2], tau_O[0] / F[2]])


def _margin(p_xy, corners_xy):
    from scipy.spatial import ConvexHull

    eq = ConvexHull(corners_xy).equations
    return float(-np.max(eq[:, :2] @ p_xy + eq[:, 2]))


def test_throw_needs_a_cop_outside_when_the_body_is_held(standing):
    """The disturbance is real: holding base and legs still against the throw needs a ground
    wrench whose CoP lies outside the feet (so a stiff statue would tip)."""
    plant, h, ctx, model = standing
    d = _throw_inputs(model, ctx)
    vdot = np.zeros(model.v_idx.size)
    vdot[NUM_BASE_V:] = d.vdot_ref
    vdot[NUM_BASE_V:NUM_BASE_V + 12] = 0.0
    wrench = d.M[:NUM_BASE_V] @ vdot + d.h[:NUM_BASE_V]
    p_Po = plant.EvalBodyPoseInWorld(ctx, h.pelvis).translation()
    cop = _cop_from_base_wrench(wrench, p_Po)
    assert _margin(cop, d.p_c_W[:, :2]) < -0.02, cop


def test_qp_keeps_the_cop_inside_the_support_polygon(standing):
    plant, h, ctx, model = standing
    d = _throw_inputs(model, ctx)
    params = BalanceQpParams()
    sol = BalanceQp(model.v_idx.size, params).solve(d)
    assert sol.success, sol.status
    # CoP of the solved forces, and the same through the dynamics' base rows (independent of
    # the corner weighting): inside the polygon of the planted corners.
    p_Po = plant.EvalBodyPoseInWorld(ctx, h.pelvis).translation()
    cop_dyn = _cop_from_base_wrench(d.J_c[:, :NUM_BASE_V].T @ sol.f_W_N.reshape(-1), p_Po)
    np.testing.assert_allclose(cop_dyn, sol.p_cop_W[:2], atol=1e-6)
    assert _margin(sol.p_cop_W[:2], d.p_c_W[:, :2]) > 0.0
    f = sol.f_W_N
    assert np.all(f[:, 2] >= params.f_min_N - 1e-3)
    assert np.all(np.abs(f[:, :2]) <= params.mu * f[:, 2:3] + 1e-3)
    # The throw is followed exactly; the dynamics hold: M vdot + h = S' tau + J_c' f.
    arm = np.arange(12, 29)
    np.testing.assert_allclose(sol.vdot[NUM_BASE_V + arm], d.vdot_ref[arm], atol=1e-9)
    gen = d.J_c.T @ f.reshape(-1)
    resid = d.M @ sol.vdot + d.h - gen
    np.testing.assert_allclose(resid[:NUM_BASE_V], 0.0, atol=1e-6)
    legs = np.arange(12)
    np.testing.assert_allclose(resid[NUM_BASE_V + legs], sol.tau_Nm[legs], atol=1e-6)
    # Planted feet do not accelerate.
    np.testing.assert_allclose(d.J_feet @ sol.vdot + d.Jdot_v_feet, 0.0, atol=1e-6)


def test_qp_pushes_the_com_toward_the_support_centre(standing):
    """A CoM ahead of the support centre gets a net horizontal ground force pointing back."""
    plant, h, ctx, model = standing
    d = _throw_inputs(model, ctx)
    import dataclasses

    zero = dataclasses.replace(d, vdot_ref=np.zeros_like(d.vdot_ref))
    ahead = dataclasses.replace(zero, c_ref_W=zero.p_com_W - np.array([0.03, 0.0, 0.0]))
    behind = dataclasses.replace(zero, c_ref_W=zero.p_com_W + np.array([0.03, 0.0, 0.0]))
    qp = BalanceQp(model.v_idx.size)
    assert qp.solve(ahead).f_W_N[:, 0].sum() < -5.0
    assert qp.solve(behind).f_W_N[:, 0].sum() > 5.0


def test_flight_has_no_forces_and_bad_sizes_raise(standing):
    plant, h, ctx, model = standing
    d = _throw_inputs(model, ctx)
    air = model.inputs(ctx, robot_table().home_q_rad(), np.zeros(29), np.zeros(29), 0.7,
                       planted=(False, False))  # fmt: skip
    sol = BalanceQp(model.v_idx.size).solve(air)
    assert sol.f_W_N.shape == (0, 3) and np.isnan(sol.p_cop_W).all()
    import dataclasses

    with pytest.raises(ValueError):
        BalanceQp(model.v_idx.size).solve(dataclasses.replace(d, vdot_ref=np.zeros(3)))


def test_a_warm_tick_on_the_last_active_set_is_the_exact_optimum(standing):
    """Started at the last tick's forces, the throw's tick is answered on their active set
    (no OSQP run), and it is the optimum: OSQP run to a tight tolerance agrees with it, closer
    than OSQP at its default tolerance does."""
    from hb_drake.control.balance_qp import ACTIVE_SET_STATUS

    plant, h, ctx, model = standing
    d = _throw_inputs(model, ctx)
    qp = BalanceQp(model.v_idx.size)
    cold = qp.solve(d)
    assert cold.success and cold.status != ACTIVE_SET_STATUS
    warm = qp.solve(d, cold.f_W_N.ravel())
    assert warm.success and warm.status == ACTIVE_SET_STATUS, warm.status
    tight = BalanceQp(model.v_idx.size, osqp_eps=1e-10).solve(d)
    assert tight.success and tight.status != ACTIVE_SET_STATUS
    np.testing.assert_allclose(warm.f_W_N, tight.f_W_N, atol=1e-2)
    np.testing.assert_allclose(warm.tau_Nm, tight.tau_Nm, atol=1e-3)
    assert np.abs(cold.f_W_N - tight.f_W_N).max() > 10 * np.abs(warm.f_W_N - tight.f_W_N).max()
    # Load at the minimum (the active corners) and the torques follow the same affine map.
    p = qp.params
    f = warm.f_W_N
    assert np.all(f[:, 2] >= p.f_min_N - 1e-9)
    assert np.all(np.abs(f[:, :2]) <= p.mu * f[:, 2:3] + 1e-9)
    # A guess of another size (a contact change) is not used: OSQP runs.
    assert qp.solve(d, cold.f_W_N.ravel()[:-3]).status != ACTIVE_SET_STATUS


def test_a_warm_tick_with_active_constraints(standing):
    """With the CoM target 5 cm ahead four heel corners sit at f_min. Started at the optimum's
    forces (tight OSQP) the tick is answered on that non-empty active set and equals it; started
    at default-tolerance OSQP forces (~4 N off, their active set not recognisable) the check
    refuses and OSQP answers, within the constraints to its tolerance."""
    import dataclasses

    from hb_drake.control.balance_qp import ACTIVE_SET_STATUS

    plant, h, ctx, model = standing
    d = _throw_inputs(model, ctx)
    d = dataclasses.replace(d, c_ref_W=d.p_com_W + np.array([0.05, 0.0, 0.0]))
    qp = BalanceQp(model.v_idx.size)
    tight = BalanceQp(model.v_idx.size, osqp_eps=1e-10).solve(d)
    assert int(np.sum(tight.f_W_N[:, 2] < qp.params.f_min_N + 1e-3)) == 4
    warm = qp.solve(d, tight.f_W_N.ravel())
    assert warm.status == ACTIVE_SET_STATUS
    np.testing.assert_allclose(warm.f_W_N, tight.f_W_N, atol=1e-2)
    cold = qp.solve(d)
    again = qp.solve(d, cold.f_W_N.ravel())
    assert again.success and again.status != ACTIVE_SET_STATUS
    assert np.all(again.f_W_N[:, 2] >= qp.params.f_min_N - 1e-2)  # OSQP's tolerance


def test_a_wrong_active_set_is_refused():
    """solve_on_active_set returns None when the guessed set is not the optimum's: a multiplier
    of the wrong sign, or a violated constraint left out of the set."""
    from hb_drake.control.qp_active_set import active_guess, solve_on_active_set

    Q, b = np.eye(2), np.array([-2.0, 0.0])  # unconstrained optimum (2, 0)
    G, h = np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([1.0, 5.0])  # x0 <= 1, x0 >= -5
    np.testing.assert_allclose(solve_on_active_set(Q, b, G, h, np.array([0])), [1.0, 0.0])
    assert solve_on_active_set(Q, b, G, h, np.array([], int)) is None  # x0 = 2 violates row 0
    assert solve_on_active_set(Q, b, G, h, np.array([1])) is None  # pushed to -5: lambda < 0
    np.testing.assert_array_equal(active_guess(G, h, np.array([1.0, 0.0])), [0])


def test_torque_limits_no_forces_can_meet_are_relaxed(standing):
    """Legs' torque limits that no contact forces can keep make the QP infeasible: here a throw
    ten times the forehand's peak with 1 N·m on every joint. The tick is then solved without
    them: the same forces as with no torque limit at all, which still obey the friction
    pyramid, and the torques clipped at the limits. The even-weight fallback is left for a
    solver failure."""
    import dataclasses

    from hb_drake.control.balance_qp import TORQUE_LIMITS_RELAXED_STATUS

    plant, h, ctx, model = standing
    d = _throw_inputs(model, ctx)
    d = dataclasses.replace(d, vdot_ref=10.0 * d.vdot_ref)
    params = BalanceQpParams()
    weak = dataclasses.replace(d, tau_max_Nm=np.full_like(d.tau_max_Nm, 1.0))
    free = dataclasses.replace(d, tau_max_Nm=np.full_like(d.tau_max_Nm, 1e6))
    qp = BalanceQp(model.v_idx.size, params)
    relaxed, unlimited = qp.solve(weak), qp.solve(free)
    assert unlimited.success and unlimited.status != TORQUE_LIMITS_RELAXED_STATUS
    assert relaxed.success and relaxed.status == TORQUE_LIMITS_RELAXED_STATUS, relaxed.status
    np.testing.assert_allclose(relaxed.f_W_N, unlimited.f_W_N, atol=0.5)
    even = -d.mass_kg * 9.81 / len(d.p_c_W)
    assert np.abs(relaxed.f_W_N[:, 2] + even).max() > 5.0  # not the even-weight fallback
    f = relaxed.f_W_N
    assert np.all(f[:, 2] >= params.f_min_N - 1e-2)
    assert np.all(np.abs(f[:, :2]) <= params.mu * f[:, 2:3] + 1e-2)
    legs = np.arange(12)
    assert np.abs(relaxed.tau_Nm[legs]).max() <= params.torque_margin * 1.0 + 1e-9
    assert np.abs(unlimited.tau_Nm[legs]).max() > 10.0  # the limit did bind


def test_a_tick_out_of_iterations_goes_on_to_the_optimum(standing):
    """OSQP stopped after a handful of iterations goes on from its last iterate with ten times as
    many, and reaches the same forces as an unhurried solve: the tick keeps its dynamics instead
    of the even-weight fallback. (Five iterations give fifty, not enough: that tick fails.)"""
    plant, h, ctx, model = standing
    d = _throw_inputs(model, ctx)
    full = BalanceQp(model.v_idx.size).solve(d)
    hurried = BalanceQp(model.v_idx.size, osqp_max_iter=20).solve(d)  # 20, then 200
    assert full.success and hurried.success, (full.status, hurried.status)
    np.testing.assert_allclose(hurried.f_W_N, full.f_W_N, atol=1.0)
    starved = BalanceQp(model.v_idx.size, osqp_max_iter=5).solve(d)
    assert not starved.success and "IterationLimit" in starved.status
    even = -d.mass_kg * 9.81 / len(d.p_c_W)
    np.testing.assert_allclose(starved.f_W_N[:, 2], -even, rtol=1e-6)
