"""Legwork's jump decision (the config's legwork.jump): a crossing in the band gets a jump plan
and the momentum gains of its phases; a plan whose crossing leaves the band before the crouch
is dropped, and planned again if it comes back."""

from __future__ import annotations

import numpy as np


def _jump_params():
    import dataclasses

    from hb_drake.config import load_config
    from hb_drake.control.jump import JumpParams

    return JumpParams(**dataclasses.asdict(load_config().legwork.jump))


SWING_MAX_M = 2.05  # the striker's highest planned crossing in these tests


def _legwork_standing(crossing, swing_max_m=SWING_MAX_M):
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.config import load_config
    from hb_drake.models.drake_plant import add_runtime_plant, set_home_state
    from hb_drake.systems.legwork import Legwork

    config = load_config(overrides={"striker": {"hit_height_range_m": [0.7, swing_max_m]}})
    plant, _, robot = add_runtime_plant(DiagramBuilder(), config)
    plant.Finalize()
    pctx = plant.CreateDefaultContext()
    set_home_state(plant, pctx, robot, config.robot.base_xy_m, config.robot.base_yaw_rad)
    legwork = Legwork(plant, robot, config, enable_footwork=False)
    sim = Simulator(legwork)
    ctx = sim.get_mutable_context()
    legwork.GetInputPort("robot_state").FixValue(
        ctx, plant.GetPositionsAndVelocities(pctx, robot.model_instance))
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, crossing)
    return legwork, sim, ctx


def test_jump_is_planned_and_dropped_when_the_crossing_leaves_the_band():
    jp = _jump_params()
    high = np.array([1.5, -2.2, 0.0, jp.band_m[0] + 0.05, 1.0])
    legwork, sim, ctx = _legwork_standing(high)
    sim.AdvanceTo(0.05)
    plan = legwork.state(ctx).plan
    assert plan is not None and plan.kind == "jump"
    assert np.all(np.isnan(legwork.GetOutputPort("momentum_gains").Eval(ctx)))  # not started
    # Lowered for the striker by the share of the rise the pelvis reaches.
    lowered = legwork.GetOutputPort("crossing_for_striker").Eval(ctx)
    assert 0.0 < high[3] - lowered[3] < plan.events["rise_m"]
    low = high.copy()
    low[3] = jp.band_m[0] - 0.3
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, low)
    sim.AdvanceTo(0.1)
    assert legwork.state(ctx).plan is None
    assert legwork.history(ctx)[-1]["dropped"]
    legwork.GetInputPort("predicted_crossing").FixValue(ctx, high)  # back in the band: again
    sim.AdvanceTo(0.15)
    assert legwork.state(ctx).plan is not None
    assert len([h for h in legwork.history(ctx) if not h.get("dropped")]) == 1


def test_the_crouch_and_push_carry_the_push_gains():
    jp = _jump_params()
    legwork, sim, ctx = _legwork_standing(np.array([1.5, -2.2, 0.0, jp.band_m[0] + 0.05, 1.0]))
    sim.AdvanceTo(0.05)
    plan = legwork.state(ctx).plan
    sim.AdvanceTo(plan.events["t_start_s"] + 0.05)  # in the crouch
    np.testing.assert_allclose(legwork.GetOutputPort("momentum_gains").Eval(ctx),
                               [jp.push_k_ang_per_s, jp.push_kp_rot_per_s2,
                                jp.push_kd_rot_per_s])  # fmt: skip


def test_no_jump_under_a_ball_the_striker_will_not_swing_at():
    jp = _jump_params()
    legwork, sim, ctx = _legwork_standing(np.array([1.5, -2.2, 0.0, jp.band_m[0] + 0.05, 1.0]),
                                          swing_max_m=jp.band_m[0] - 0.1)  # fmt: skip
    sim.AdvanceTo(0.05)
    assert legwork.state(ctx).plan is None


def test_a_requested_jump_is_planned_once_for_its_apex_and_leaves_the_crossing_alone():
    """With the striker's jump_request connected, a valid request plans one jump with its apex
    at the requested time (not again for the same apex), the crossing handed to the striker is
    not lowered (the striker planned for the risen body), and a crossing in the band alone
    plans nothing; a request too soon for the crouch is not planned."""
    jp = _jump_params()
    high = np.array([1.5, -2.2, 0.0, jp.band_m[0] + 0.05, 1.0])
    legwork, sim, ctx = _legwork_standing(high)
    port = legwork.GetInputPort("jump_request")
    port.FixValue(ctx, np.array([0.0, 0.0]))
    sim.AdvanceTo(0.05)
    assert legwork.state(ctx).plan is None  # the band alone: no jump once requests come
    port.FixValue(ctx, np.array([0.3, 1.0]))  # the crouch would start before now
    sim.AdvanceTo(0.1)
    assert legwork.state(ctx).plan is None
    port.FixValue(ctx, np.array([1.6, 1.0]))
    sim.AdvanceTo(0.15)
    plan = legwork.state(ctx).plan
    assert plan is not None and plan.kind == "jump"
    assert plan.events["t_apex_s"] == 1.6 and plan.events["rise_m"] == jp.max_rise_m
    np.testing.assert_array_equal(legwork.GetOutputPort("crossing_for_striker").Eval(ctx), high)
    sim.AdvanceTo(plan.end_s + 0.1)  # played out; the same request does not jump again
    assert legwork.state(ctx).plan is None
    assert sum(h["kind"] == "jump" for h in legwork.history(ctx)) == 1


def test_a_request_changed_or_withdrawn_before_the_crouch_replaces_or_drops_its_jump():
    """The striker replans before the crouch: a new apex replaces the jump (the old one marked
    dropped), a withdrawn request drops it; once the crouch has started the jump stays."""
    legwork, sim, ctx = _legwork_standing(np.array([1.5, -2.2, 0.0, 1.0, 1.0]))
    port = legwork.GetInputPort("jump_request")
    port.FixValue(ctx, np.array([1.8, 1.0]))
    sim.AdvanceTo(0.05)
    first = legwork.state(ctx).plan
    assert first is not None and first.events["t_apex_s"] == 1.8
    port.FixValue(ctx, np.array([1.85, 1.0]))
    sim.AdvanceTo(0.1)
    plan = legwork.state(ctx).plan
    assert plan is not None and plan.events["t_apex_s"] == 1.85
    hist = legwork.history(ctx)
    assert [h.get("dropped", 0.0) for h in hist] == [1.0, 0.0]
    port.FixValue(ctx, np.array([0.0, 0.0]))
    sim.AdvanceTo(0.15)
    assert legwork.state(ctx).plan is None and legwork.history(ctx)[-1]["dropped"]
    port.FixValue(ctx, np.array([1.9, 1.0]))
    sim.AdvanceTo(0.2)
    plan = legwork.state(ctx).plan
    sim.AdvanceTo(plan.events["t_start_s"] + 0.05)  # crouching: the request no longer counts
    port.FixValue(ctx, np.array([0.0, 0.0]))
    sim.AdvanceTo(plan.events["t_start_s"] + 0.1)
    assert legwork.state(ctx).plan is plan


def test_a_restart_drops_the_plan_and_keeps_the_plans_made():
    """After a fall the player restarts: no plan and default commands, the history kept for the
    rally's legwork.json."""
    jp = _jump_params()
    legwork, sim, ctx = _legwork_standing(np.array([1.5, -2.2, 0.0, jp.band_m[0] + 0.05, 1.0]))
    sim.AdvanceTo(0.05)
    assert legwork.state(ctx).plan is not None
    made = legwork.history(ctx)
    legwork.restart(ctx)
    assert legwork.state(ctx).plan is None
    assert legwork.history(ctx) == made and made[-1]["kind"] == "jump"
    np.testing.assert_array_equal(legwork.GetOutputPort("leg_offset").Eval(ctx), 0.0)
