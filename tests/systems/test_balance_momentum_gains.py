"""BalanceController's optional momentum_gains input: NaN keeps the config's angular gains, a
value replaces them for the tick (a jump's push: the pelvis free, the angular momentum held)."""

from __future__ import annotations

import numpy as np

from hb_drake.config import load_config


def _tick(gains):
    from pydrake.math import RigidTransform, RollPitchYaw
    from pydrake.multibody.plant import MultibodyPlant

    from hb_drake.models.drake_plant import add_g1_racket, set_home_state
    from hb_drake.models.robot_table import robot_table
    from hb_drake.systems.balance_controller import BalanceController

    plant = MultibodyPlant(1e-3)
    h = add_g1_racket(plant)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, h)
    X = plant.GetFreeBodyPose(ctx, h.pelvis)
    # The pelvis pitched forward 0.1 rad about its own origin: an orientation error to hold.
    plant.SetFreeBodyPose(ctx, h.pelvis, RigidTransform(
        RollPitchYaw(0.0, 0.1, 0.0).ToRotationMatrix() @ X.rotation(), X.translation()))
    plant.SetFreeBodyPose(ctx, h.shuttle, RigidTransform([6.0, 0.0, 3.0]))
    ctrl = BalanceController(plant, h, load_config().balance)
    cctx = ctrl.CreateDefaultContext()
    ctrl.GetInputPort("robot_state").FixValue(cctx, plant.GetPositionsAndVelocities(
        ctx, h.model_instance))
    home = robot_table().home_q_rad().astype(float)
    ctrl.GetInputPort("desired_state").FixValue(cctx, np.concatenate([home, np.zeros(29)]))
    if gains is not None:
        ctrl.GetInputPort("momentum_gains").FixValue(cctx, gains)
    state = ctrl.AllocateDiscreteVariables()
    ctrl.CalcForcedDiscreteVariableUpdate(cctx, state)
    cctx.SetDiscreteState(state)
    return np.array(ctrl.GetOutputPort("actuation").Eval(cctx))


def test_nan_gains_keep_the_config_and_values_replace_it():
    cfg = load_config().balance
    unconnected = _tick(None)
    np.testing.assert_allclose(_tick([np.nan] * 3), unconnected, atol=1e-9)
    same = _tick([cfg.k_ang_per_s, cfg.kp_rot_per_s2, cfg.kd_rot_per_s])
    np.testing.assert_allclose(same, unconnected, atol=1e-9)
    free = _tick([cfg.k_ang_per_s, 0.0, 0.0])  # the pelvis's pitch error no longer corrected
    assert np.abs(free[:12] - unconnected[:12]).max() > 0.5
