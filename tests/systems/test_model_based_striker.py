"""ModelBasedStriker: ports and limits, the stance standing, and one scripted serve hit."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from hb_drake.config import load_config
from hb_drake.control.stance_gains import apply_stance_gains, stance_gains
from hb_drake.models.drake_plant import add_g1_racket, set_home_state
from hb_drake.models.robot_table import NUM_JOINTS, robot_table
from hb_drake.physics.serve_solver import solve_launch_velocity
from hb_drake.physics.serves import ServeRecord
from hb_drake.systems.model_based_striker import ModelBasedStriker
from hb_drake.systems.rally_referee import Outcome, Stroke
from rigs.striker_harness import build_bench, run_bench


@pytest.fixture(scope="module")
def cfg():
    return load_config()


@pytest.fixture(scope="module")
def striker_setup(cfg):
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    handles = add_g1_racket(plant, sg, cfg)
    apply_stance_gains(plant, handles, cfg.striker)
    plant.Finalize()
    crossing_only = load_config(overrides={"striker": {"hit_search_step_s": 0.0}})
    return plant, handles, ModelBasedStriker(plant, handles, crossing_only)


def test_stance_gains_applied(cfg, striker_setup):
    plant, handles, _ = striker_setup
    kp, kd = stance_gains(cfg.striker)
    table = robot_table()
    assert np.allclose(kp[:12], table.kp_Nm_per_rad()[:12] * cfg.striker.leg_kp_scale)
    for i, a in enumerate(handles.actuators):
        g = a.get_controller_gains()
        assert g.p == pytest.approx(kp[i]) and g.d == pytest.approx(kd[i])
    with pytest.raises(RuntimeError, match="before plant.Finalize"):
        apply_stance_gains(plant, handles, cfg.striker)


def test_ports_shapes_limits_and_plan(cfg, striker_setup):
    plant, handles, striker = striker_setup
    pc = plant.CreateDefaultContext()
    set_home_state(plant, pc, handles, cfg.robot.base_xy_m)
    ctx = striker.CreateDefaultContext()
    x = plant.GetPositionsAndVelocities(pc, handles.model_instance)
    striker.GetInputPort("robot_state").FixValue(ctx, x)
    striker.GetInputPort("predicted_crossing").FixValue(ctx, [np.nan] * 4 + [0.0])
    lo = plant.GetPositionLowerLimits()[handles.joint_position_indices(plant)]
    hi = plant.GetPositionUpperLimits()[handles.joint_position_indices(plant)]
    out = striker.GetOutputPort("desired_state").Eval(ctx)
    assert out.shape == (2 * NUM_JOINTS,)
    assert np.allclose(out[:NUM_JOINTS], robot_table().home_q_rad(), atol=0.03)  # t = 0: home
    # An invalid prediction makes no plan (the periodic events run in a Simulator of the
    # striker alone, inputs fixed).
    sim = Simulator(striker, ctx)
    sim.AdvanceTo(1.0)
    assert striker.plan(ctx).n_plans == 0
    # A valid one 1.2 s ahead, in front of the right shoulder: one plan, timed for the crossing.
    base = np.asarray(cfg.robot.base_xy_m)
    p_cross = [base[0] + 0.35, base[1] - 0.25, 1.35]
    striker.GetInputPort("predicted_crossing").FixValue(ctx, [2.2, *p_cross, 1.0])
    sim.AdvanceTo(1.01)
    plan = striker.plan(ctx)
    assert plan.n_plans == 1 and plan.swing and plan.face == "forehand"
    assert plan.t_hit_s == pytest.approx(2.2 - cfg.striker.timing_lead_s)
    assert plan.ik_info["position_error_m"] <= cfg.striker.max_ik_error_m
    for t in np.linspace(1.0, 4.5, 70):
        out = striker.command_at(ctx, t)
        assert np.all(np.isfinite(out))
        assert np.all(out[:NUM_JOINTS] >= lo - 1e-9) and np.all(out[:NUM_JOINTS] <= hi + 1e-9)
    # At the hit time the command is the IK posture, moving.
    assert np.linalg.norm(striker.command_at(ctx, plan.t_hit_s)[NUM_JOINTS:]) > 1.0
    # The output holds the command sampled by the last 200 Hz update, at the mean time of the
    # plant steps it is held for (t + (period + dt) / 2 for the 1 kHz plant).
    sim.AdvanceTo(plan.t_hit_s + 1e-4)  # the last update was at t_hit (a multiple of 5 ms)
    period = 1.0 / cfg.striker.command_rate_hz
    t_last = np.floor(ctx.get_time() / period + 1e-9) * period
    held = striker.GetOutputPort("desired_state").Eval(ctx)
    np.testing.assert_allclose(held, striker.command_at(ctx, t_last + 0.5 * (period + 1e-3)),
                               atol=1e-12)  # fmt: skip
    assert np.linalg.norm(held[NUM_JOINTS:]) > 1.0
    # The per-plan table of tick commands is the trajectory itself at those ticks (and off the
    # ticks the trajectory is evaluated directly).
    table = striker.plan(ctx).table
    ticks = t_last + 0.5 * (period + 1e-3) + period * np.arange(-40, 200)
    for t in ticks:
        q_tab, v_tab = table.lookup(t)
        assert q_tab is not None
        q_dir, v_dir = striker.plan(ctx).sample(t)
        np.testing.assert_allclose(q_tab, q_dir, atol=1e-12)
        np.testing.assert_allclose(v_tab, v_dir, atol=1e-12)
    assert table.lookup(ticks[0] + 1e-4) == (None, None)


@pytest.mark.slow  # seconds of simulated stance or swing
def test_stance_stands(cfg):
    bench = build_bench(cfg, [])
    bench.simulator.AdvanceTo(4.0)
    pc = bench.plant.GetMyContextFromRoot(bench.simulator.get_context())
    p = bench.plant.EvalBodyPoseInWorld(pc, bench.handles.pelvis).translation()
    assert p[2] > 0.75
    assert np.linalg.norm(p[:2] - np.asarray(cfg.robot.base_xy_m)) < 0.03


@pytest.mark.slow  # seconds of simulated stance or swing
def test_table_gains_fall_without_stance(cfg):
    """The control case: the table's 10 Hz PD (scale 1) does not hold the stance."""
    soft = load_config(overrides={"striker": {"leg_kp_scale": 1.0, "leg_kd_scale": 1.0,
                                              "waist_kp_scale": 1.0, "waist_kd_scale": 1.0}})
    bench = build_bench(soft, [])
    bench.simulator.AdvanceTo(3.0)
    pc = bench.plant.GetMyContextFromRoot(bench.simulator.get_context())
    assert bench.plant.EvalBodyPoseInWorld(pc, bench.handles.pelvis).translation()[2] < 0.6


@pytest.mark.slow  # seconds of simulated stance or swing
def test_scripted_serve_is_hit(cfg):
    base = np.asarray(cfg.robot.base_xy_m)
    target = np.array([base[0] + 0.35, base[1] - 0.2, 1.45])
    p0 = np.array([4.0, -0.3, 1.5])
    k, T = 0.22, 1.1
    rec = ServeRecord(t_s=1.5, p0_C_m=p0, v0_C_mps=solve_launch_velocity(p0, target, T, k),
                      k_per_m=k, target_p_C_m=target, flight_time_s=T, needs_jump=False)
    bench = build_bench(cfg, [rec])
    res = run_bench(bench, cfg)
    (o,) = res["outcomes"]
    assert res["falls"] == 0
    assert o.outcome in (Outcome.SUCCESS, Outcome.OUT, Outcome.NET), o
    assert o.stroke == Stroke.F
    # The contact comes where the plan put it along the flight (the crossing of the striker's
    # plane, or a point later along the flight when the stroke there is predicted into the net):
    # when the serve's flight reaches the planned hit point.
    from hb_drake.control.strike_planning import fly

    p, v, t_reach = p0, rec.v0_C_mps, 0.0
    while p[0] > o.p_hit_C_m[0]:
        (p, v), t_reach = fly(p, v, k, 0.002, 0.002), t_reach + 0.002
    assert abs(o.result.contact_t_s - (rec.t_s + t_reach)) < 0.05
    assert rec.t_s + T - 0.15 < o.result.contact_t_s < rec.t_s + T + 0.35  # cfg hit_search_s
    assert o.racket_speed_mps > 1.0


@pytest.mark.slow  # four serves on the bench
def test_placement_error_on_fixed_serves(cfg):
    """Four fixed serves (forehand and backhand side, three heights, three drags): the
    successful returns land within 0.4 m of the target on average (measured: 2 of 4 returned,
    0.10 m, with the aim closed on the impact model; 3 of 4, 0.95 m, with
    ``striker.aim_iterations`` 0, no re-aim)."""
    base = np.asarray(cfg.robot.base_xy_m)
    serves, t = [], 1.5
    for dy, z, k in ((-0.2, 1.45, 0.22), (-0.35, 1.2, 0.18), (-0.45, 1.35, 0.27),
                     (0.35, 1.3, 0.2)):  # fmt: skip
        target = np.array([base[0] + 0.35, base[1] + dy, z])
        p0, T = np.array([4.0, -0.3, 1.5]), 1.1
        serves.append(ServeRecord(t_s=t, p0_C_m=p0,
                                  v0_C_mps=solve_launch_velocity(p0, target, T, k), k_per_m=k,
                                  target_p_C_m=target, flight_time_s=T, needs_jump=False))
        t += 3.5
    res = run_bench(build_bench(cfg, serves), cfg)
    ok = [o for o in res["outcomes"] if o.outcome == Outcome.SUCCESS]
    assert res["falls"] == 0 and len(ok) >= 2
    assert res["landing_error_mean_m"] < 0.4, [o.landing_error_m for o in ok]
