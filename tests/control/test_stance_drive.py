"""The stance drive: the feet's wrenches carry the wanted body wrench, the leg torques are
symmetric on a symmetric stance and within the effort limits, and the system passes the balance
controller's torques through outside the push and the landing."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.control.stance_drive import DriveGains, _sole_wrenches, stance_torques


@pytest.fixture(scope="module")
def standing():
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.config import load_config
    from hb_drake.control.balance_model import DrakeBalanceModel
    from hb_drake.models.drake_plant import add_runtime_plant, set_home_state

    config = load_config()
    plant, _, robot = add_runtime_plant(DiagramBuilder(), config)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, robot)
    return plant, robot, ctx, DrakeBalanceModel(plant, robot)


def test_sole_wrenches_sum_to_the_body_wrench():
    c = np.array([0.0, 0.0, 0.7])
    s = {0: np.array([0.01, 0.12, 0.0]), 1: np.array([0.01, -0.12, 0.0])}
    R = {0: np.eye(3), 1: np.eye(3)}
    limits = np.array([0.02, 0.07, 0.012])
    F, M = np.array([5.0, -3.0, 400.0]), np.array([12.0, 4.0, 0.5])  # a roll moment
    f, m = _sole_wrenches(F, M, c, s, R, limits, 0.6)
    np.testing.assert_allclose(f[0] + f[1], F, atol=1e-9)
    M_got = sum(np.cross(s[i] - c, f[i]) + m[i] for i in (0, 1))
    np.testing.assert_allclose(M_got, M, atol=1e-9)
    assert f[0][2] > f[1][2] + 50.0  # the roll is held by a load difference, not the soles
    for i in (0, 1):
        assert np.all(np.abs(m[i]) <= limits * f[i][2] + 1e-9)


def test_sole_wrenches_give_up_the_turn_before_the_cop_leaves_the_sole():
    c = np.array([0.0, 0.0, 0.7])
    s = {0: np.array([0.0, 0.12, 0.0]), 1: np.array([0.0, -0.12, 0.0])}
    R = {0: np.eye(3), 1: np.eye(3)}
    limits = np.array([0.02, 0.07, 0.012])
    # 100 N forward at the floor, 0.7 m under the CoM: 70 N m of pitch, more than the soles hold.
    f, m = _sole_wrenches(np.array([100.0, 0.0, 300.0]), np.zeros(3), c, s, R, limits, 0.6)
    for i in (0, 1):
        assert np.all(np.abs(m[i]) <= limits * f[i][2] + 1e-9)
    assert abs(f[0][0] + f[1][0]) < 100.0


def test_standing_push_is_symmetric_and_within_limits(standing):
    plant, robot, ctx, model = standing
    g = DriveGains()
    F = np.array([0.0, 0.0, model.mass_kg * 9.81])
    tau = stance_torques(model, ctx, (True, True), F, np.zeros(3), g)
    tau2 = stance_torques(model, ctx, (True, True), 2.0 * F, np.zeros(3), g)
    pitch = [0, 3, 4]  # hip pitch, knee, ankle pitch
    np.testing.assert_allclose(tau[pitch], tau[[6 + j for j in pitch]], atol=0.5)
    assert tau[3] < 0.0 and tau2[3] < 1.5 * tau[3]  # the knee extends, harder for more force
    assert np.all(np.abs(tau2) <= g.torque_margin * model.tau_max_Nm[:12] + 1e-9)


@pytest.mark.parametrize("push_by_drive", [True, False])
def test_system_passes_the_balance_torques_through_outside_its_phases(standing, push_by_drive):
    plant, robot, _, _ = standing
    from hb_drake.models.drake_plant import set_home_state
    from hb_drake.systems.stance_drive import PHASE_NONE, PHASE_PUSH, StanceDrive

    drive = StanceDrive(plant, robot, 200.0, 0.025, DriveGains(push_by_drive=push_by_drive))
    ctx = drive.CreateDefaultContext()
    pctx = plant.CreateDefaultContext()
    set_home_state(plant, pctx, robot)
    drive.GetInputPort("robot_state").FixValue(
        ctx, plant.GetPositionsAndVelocities(pctx, robot.model_instance))
    u_bal = np.linspace(-1.0, 1.0, 29)
    drive.GetInputPort("balance_actuation").FixValue(ctx, u_bal)
    drive.GetInputPort("com_reference").FixValue(ctx, np.r_[-0.01, 0.0, 0.69, np.zeros(7)])
    drive.GetInputPort("pelvis_pitch").FixValue(ctx, [0.0])
    for phase, same_legs in ((PHASE_NONE, True), (PHASE_PUSH, not push_by_drive)):
        drive.GetInputPort("jump_phase").FixValue(ctx, [phase])
        state = drive.AllocateDiscreteVariables()
        drive.CalcForcedDiscreteVariableUpdate(ctx, state)
        ctx.SetDiscreteState(state)
        u = drive.GetOutputPort("actuation").Eval(ctx)
        np.testing.assert_allclose(u[12:], u_bal[12:])
        assert np.allclose(u[:12], u_bal[:12]) == same_legs
