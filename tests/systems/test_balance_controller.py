"""BalanceController: ports and one tick on the standing robot; on the stance bench at the
table's 1x gains an arm throw topples the robot without it and not with it."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.config import load_config


@pytest.fixture(scope="module")
def config():
    return load_config()


def test_one_tick_on_the_standing_robot_carries_the_weight(config):
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.models.drake_plant import add_g1_racket, set_home_state
    from hb_drake.models.robot_table import robot_table
    from hb_drake.systems.balance_controller import INFO_FIELDS, BalanceController

    plant = MultibodyPlant(1e-3)
    h = add_g1_racket(plant)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, h)
    plant.SetFreeBodyPose(ctx, h.shuttle, RigidTransform([6.0, 0.0, 3.0]))
    ctrl = BalanceController(plant, h, config.balance)
    cctx = ctrl.CreateDefaultContext()
    ctrl.GetInputPort("robot_state").FixValue(cctx, plant.GetPositionsAndVelocities(
        ctx, h.model_instance))
    home = robot_table().home_q_rad().astype(float)
    ctrl.GetInputPort("desired_state").FixValue(cctx, np.concatenate([home, np.zeros(29)]))
    state = ctrl.AllocateDiscreteVariables()
    ctrl.CalcForcedDiscreteVariableUpdate(cctx, state)
    cctx.SetDiscreteState(state)
    info = dict(zip(INFO_FIELDS, ctrl.GetOutputPort("balance_info").Eval(cctx)))
    weight = (plant.CalcTotalMass(ctx, [h.model_instance]) - h.shuttle.default_mass()) * 9.81
    assert info["left_planted"] == 1.0 and info["right_planted"] == 1.0 and info["qp_success"]
    assert abs(info["normal_force_N"] - weight) < 0.05 * weight
    tau = ctrl.GetOutputPort("actuation").Eval(cctx)
    assert tau.shape == (29,) and np.all(np.isfinite(tau))
    # Knees bent at home carry the body: a nonzero knee torque, well inside the limits.
    assert 1.0 < abs(tau[3]) < 0.5 * robot_table().effort_limits_Nm()[3]
    # The support input overrides the foot-height rule: only the left foot planted.
    ctrl.GetInputPort("support").FixValue(cctx, [1.0, 0.0])
    ctrl.CalcForcedDiscreteVariableUpdate(cctx, state)
    cctx.SetDiscreteState(state)
    info = dict(zip(INFO_FIELDS, ctrl.GetOutputPort("balance_info").Eval(cctx)))
    assert info["left_planted"] == 1.0 and info["right_planted"] == 0.0


@pytest.mark.slow
def test_throw_at_table_gains_falls_without_balance_and_not_with_it(config):
    from benchmarks.balance import build_stance_bench, run_stance

    off = run_stance(build_stance_bench(config, 1.0, balance_on=False), config)
    assert off["fell"], off
    on = run_stance(build_stance_bench(config, 1.0, balance_on=True), config)
    assert not on["fell"], on
    assert on["worst_cop_margin_m"] > 0.01, on   # CoP >= 1 cm inside the planted soles
    assert on["max_corner_lift_m"] < 0.003, on   # no heel or toe lifts
