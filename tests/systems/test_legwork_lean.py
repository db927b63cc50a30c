"""Legwork's lean: a crossing near the centre line gets one, away from it; the crossing and the
shuttle estimate handed to the striker are moved by the body's move still to come (for the
next serve's shuttle, the rest of the way back); the legs are busy until it ends; a lean not
begun is planned again when the estimate moves."""

from __future__ import annotations

import numpy as np
import pytest


def _legwork(connect_estimate: bool = True):
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.config import load_config
    from hb_drake.models.drake_plant import add_runtime_plant, set_home_state
    from hb_drake.systems.legwork import Legwork

    config = load_config()
    plant, _, robot = add_runtime_plant(DiagramBuilder(), config)
    plant.Finalize()
    pctx = plant.CreateDefaultContext()
    set_home_state(plant, pctx, robot, config.robot.base_xy_m, config.robot.base_yaw_rad)
    legwork = Legwork(plant, robot, config, enable_footwork=False, enable_jump=False,
                      enable_lean=True)  # fmt: skip
    sim = Simulator(legwork)
    ctx = sim.get_mutable_context()
    legwork.GetInputPort("robot_state").FixValue(
        ctx, plant.GetPositionsAndVelocities(pctx, robot.model_instance))
    if connect_estimate:
        legwork.GetInputPort("shuttle_estimate").FixValue(ctx, [-3.0, 0.1, 1.4, -8, 0, 1, 1.0])
    pelvis = plant.EvalBodyPoseInWorld(pctx, robot.pelvis).translation()
    return legwork, sim, ctx, pelvis


def _crossing(t_s, pelvis, dy_m, z_m=1.3):
    return np.array([t_s, pelvis[0] + 0.35, pelvis[1] + dy_m, z_m, 1.0])


def test_a_centre_crossing_gets_a_lean_and_the_striker_the_moved_crossing():
    legwork, sim, ctx, pelvis = _legwork()
    c = _crossing(1.5, pelvis, 0.10)  # left of the centre line: the body leans right
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, c)
    sim.AdvanceTo(0.05)
    plan = legwork.state(ctx).plan
    assert plan is not None and plan.kind == "lean" and plan.events["offset_m"] < 0.0
    assert legwork.history(ctx)[-1]["kind"] == "lean"
    # Before the lean begins: the whole planned move; the shuttle estimate moved the same.
    handed = legwork.GetOutputPort("crossing_for_striker").Eval(ctx)
    shift = c[1:4] - handed[1:4]
    from hb_drake.config import load_config

    max_m = load_config().legwork.lean.max_m  # the crossing wants more than that
    assert -max_m < shift[1] < -0.6 * max_m and abs(shift[0]) < 0.01 and handed[0] == c[0]
    est = legwork.GetOutputPort("estimate_for_striker").Eval(ctx)
    np.testing.assert_allclose(np.array([-3.0, 0.1, 1.4]) - est[:3], shift, atol=1e-12)
    np.testing.assert_array_equal(est[3:], [-8, 0, 1, 1.0])
    # Once the body is over: nothing left to make up.
    sim.AdvanceTo(1.45)
    handed = legwork.GetOutputPort("crossing_for_striker").Eval(ctx)
    np.testing.assert_allclose(handed[1:4], c[1:4], atol=5e-3)
    # The legs are busy until the lean ends: a jump's crouch must wait for it.
    free = legwork.GetOutputPort("legs_free_s").Eval(ctx)[0]
    assert free == pytest.approx(plan.end_s + 0.4)  # the config's jump_after_s
    # The next serve's shuttle, planned for while the body shifts back: the rest of the way
    # back is made up (the body ends centred, so the move is +y, toward the centre).
    sim.AdvanceTo(2.0)
    nxt = _crossing(3.5, pelvis, 0.0)
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, nxt)
    back = nxt[1:4] - legwork.GetOutputPort("crossing_for_striker").Eval(ctx)[1:4]
    np.testing.assert_allclose(back, plan.com_p_W[-1] - plan.com_p_W[plan.index(2.0)])
    assert 0.5 * abs(shift[1]) < back[1] < abs(shift[1]) + 5e-3
    # Outside the band: no lean (a new serve).
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, _crossing(4.5, pelvis, 0.4))
    sim.AdvanceTo(2.7)  # the lean has ended (its plan ends at 2.6 s)
    assert legwork.state(ctx).plan is None
    assert legwork.GetOutputPort("legs_free_s").Eval(ctx)[0] == -np.inf
    assert [h["kind"] for h in legwork.history(ctx)] == ["lean"]


def test_a_lean_not_begun_is_decided_again_when_the_estimate_moves():
    legwork, sim, ctx, pelvis = _legwork(connect_estimate=False)
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, _crossing(1.5, pelvis, 0.10))
    sim.AdvanceTo(0.05)
    assert legwork.state(ctx).plan.kind == "lean"
    # Now right of the split (a forehand, no lean by default): the lean is dropped.
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, _crossing(1.5, pelvis, -0.10))
    sim.AdvanceTo(0.1)
    assert legwork.state(ctx).plan is None
    assert [(h["kind"], h.get("dropped")) for h in legwork.history(ctx)] == [("lean", 1.0)]
    # A new serve's lean, once begun, stays whatever the estimate does.
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, _crossing(3.0, pelvis, 0.10))
    sim.AdvanceTo(0.15)
    plan = legwork.state(ctx).plan
    assert plan.kind == "lean" and plan.t_s[0] < 2.5
    sim.AdvanceTo(2.5)
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, _crossing(3.0, pelvis, -0.10))
    sim.AdvanceTo(2.55)
    assert legwork.state(ctx).plan is plan
    assert np.all(np.isnan(legwork.GetOutputPort("estimate_for_striker").Eval(ctx)))
    # No lean for a crossing the standing striker does not swing at (the jump band).
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, _crossing(6.0, pelvis, 0.10, 2.1))
    sim.AdvanceTo(4.5)
    assert legwork.state(ctx).plan is None and len(legwork.history(ctx)) == 2
