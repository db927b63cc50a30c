"""Legwork's stance return and jump gate: a stance off home refuses the striker's jump (once, and
logged), steps the feet back when no shuttle is on its way, and keeps the striker from swinging
at a shuttle that arrives while the feet move."""

from __future__ import annotations

import numpy as np

from tests.control.stance_fixtures import right_foot_off


def _legwork(dy_right_m: float, gate: bool = True, stance_return: bool = True):
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.config import load_config
    from hb_drake.models.drake_plant import add_runtime_plant
    from hb_drake.systems.legwork import Legwork

    config = load_config()
    plant, _, robot = add_runtime_plant(DiagramBuilder(), config)
    plant.Finalize()
    pctx, _ = right_foot_off(plant, robot, config.robot.base_xy_m, config.robot.base_yaw_rad,
                             dy_right_m)  # fmt: skip
    legwork = Legwork(plant, robot, config, enable_footwork=False,
                      enable_stance_return=stance_return, enable_jump_gate=gate)  # fmt: skip
    sim = Simulator(legwork)
    ctx = sim.get_mutable_context()
    legwork.GetInputPort("robot_state").FixValue(
        ctx, plant.GetPositionsAndVelocities(pctx, robot.model_instance))
    return legwork, sim, ctx


def test_a_stance_off_home_refuses_the_strikers_jump_once():
    legwork, sim, ctx = _legwork(0.05, stance_return=False)
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, [1.5, -2.2, 0.0, 2.1, 1.0])
    legwork.GetInputPort("jump_request").FixValue(ctx, [1.5, 1.0])
    sim.AdvanceTo(0.2)  # ten planning ticks
    assert legwork.state(ctx).plan is None
    refused = [h for h in legwork.history(ctx) if h.get("refused")]
    assert len(refused) == 1 and refused[0]["refused"] == "stance"
    assert refused[0]["dropped"] and refused[0]["t_contact_s"] == 1.5

    ungated, sim, ctx = _legwork(0.05, gate=False, stance_return=False)
    ungated.GetInputPort("predicted_crossing").FixValue(ctx, [1.5, -2.2, 0.0, 2.1, 1.0])
    ungated.GetInputPort("jump_request").FixValue(ctx, [1.5, 1.0])
    sim.AdvanceTo(0.05)
    assert ungated.state(ctx).plan is not None and ungated.state(ctx).plan.kind == "jump"


def test_the_feet_go_home_between_serves_and_the_striker_waits():
    legwork, sim, ctx = _legwork(0.05)
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, [np.nan, 0, 0, 0, 0.0])
    sim.AdvanceTo(0.05)
    plan = legwork.state(ctx).plan
    assert plan is not None and plan.kind == "return"
    assert [s.foot for s in plan.steps] == [1]
    assert legwork.history(ctx)[-1]["kind"] == "return"
    # A shuttle due before the feet are down and settled is not handed to the striker; one due
    # after is.
    settle = 0.1
    early = np.array([plan.end_s + 0.5 * settle, -2.2, -0.2, 1.2, 1.0])
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, early)
    assert legwork.GetOutputPort("crossing_for_striker").Eval(ctx)[4] == 0.0
    late = early.copy()
    late[0] = plan.end_s + 2 * settle
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, late)
    np.testing.assert_allclose(legwork.GetOutputPort("crossing_for_striker").Eval(ctx), late)
    # Within the tolerance no return is planned.
    near, sim, ctx = _legwork(0.01)
    near.GetInputPort("predicted_crossing").FixValue(ctx, [np.nan, 0, 0, 0, 0.0])
    sim.AdvanceTo(0.05)
    assert near.state(ctx).plan is None and near.history(ctx) == []
