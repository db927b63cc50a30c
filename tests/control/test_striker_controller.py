"""StrikerController driven without Drake's systems framework, the plan's immutability, Context
cloning, and the one string-bed parameter set."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hb_drake.config import load_config
from hb_drake.control.striker_controller import StrikerController
from hb_drake.models.robot_table import NUM_JOINTS
from hb_drake.systems.model_based_striker import ModelBasedStriker
from tests.control.striker_fixtures import CROSSING_ONLY, crossing_ahead, home_plant


@pytest.fixture(scope="module")
def cfg():
    return load_config(overrides=CROSSING_ONLY)


@pytest.fixture(scope="module")
def setup(cfg):
    plant, handles, x = home_plant(cfg)
    return plant, handles, ModelBasedStriker(plant, handles, cfg), x


def _landing_miss_m(plan) -> float:
    """The floor distance (m) from a swing's predicted landing to its target."""
    land = np.asarray(plan.ik_info["predicted_landing_xy_m"], float)
    return float(np.hypot(*(land - np.asarray(plan.p_target_C_m[:2], float))))


def _fixed_context(striker, x, crossing):
    ctx = striker.CreateDefaultContext()
    striker.GetInputPort("robot_state").FixValue(ctx, x)
    striker.GetInputPort("predicted_crossing").FixValue(ctx, crossing)
    return ctx


def test_plain_loop_matches_the_leaf_system(cfg, setup):
    """A loop calling the controller (as the MuJoCo side does) gives the LeafSystem's commands."""
    plant, handles, striker, x = setup
    ctl = StrikerController(plant, handles, cfg)
    crossing = crossing_ahead(cfg)
    ctx = _fixed_context(striker, x, [np.nan] * 4 + [0.0])
    sim = Simulator(striker, ctx)
    plan, delta = ctl.initial_plan(0.0), 0.0
    per_plan = int(round(ctl.planning_period_s / ctl.command_period_s))
    n_ticks = int(round(2.6 / ctl.command_period_s))
    swung = False
    for k in range(n_ticks):
        t = k * ctl.command_period_s
        if k == 100:  # the prediction arrives at 0.5 s
            striker.GetInputPort("predicted_crossing").FixValue(ctx, crossing)
        c = crossing if k >= 100 else np.array([np.nan] * 4 + [0.0])
        if k % per_plan == 0:
            plan = ctl.update_plan(plan, t, c, x)
        delta, command = ctl.command_tick(plan, t, delta, x)
        sim.AdvanceTo(t + 1e-4)  # the system's events at t are done
        np.testing.assert_allclose(striker.GetOutputPort("desired_state").Eval(ctx), command,
                                   atol=1e-9, err_msg=f"tick {k} (t = {t:.3f} s)")  # fmt: skip
        swung |= plan.swing
    assert swung and plan.n_plans == striker.plan(ctx).n_plans >= 1
    # One decision row for the one serve, with the plan's hit point and target.
    (row,) = striker.decisions(ctx)
    assert row["serve_number"] == 1 and row["swing"]
    np.testing.assert_allclose(row["p_hit_C_m"], crossing[1:4])
    np.testing.assert_allclose(row["p_target_C_m"][:2], cfg.striker.return_target_xy_m)
    arm = striker.GetOutputPort("arm_plan").Eval(ctx)
    np.testing.assert_allclose(arm, np.concatenate(ctl.reference_at(plan, ctx.get_time())),
                               atol=1e-9)  # fmt: skip
    q, v, vdot = ctl.reference_at(plan, plan.t_hit_s)
    assert q.shape == v.shape == vdot.shape == (NUM_JOINTS,) and np.linalg.norm(v) > 1.0


def test_bad_inputs_raise(cfg, setup):
    plant, handles, striker, x = setup
    ctl = striker.controller
    plan = ctl.initial_plan(0.0)
    with pytest.raises(ValueError, match="crossing"):
        ctl.update_plan(plan, 0.0, [1.0, 2.0, 3.0], x)
    with pytest.raises(ValueError, match="x_robot"):
        ctl.update_plan(plan, 0.0, crossing_ahead(cfg), x[:10])


def test_plan_is_immutable(cfg, setup):
    plant, handles, striker, x = setup
    ctl = striker.controller
    plan = ctl.update_plan(ctl.initial_plan(0.0), 1.0, crossing_ahead(cfg), x)
    assert plan.swing
    for arr in (plan.p_cross_C_m, plan.n_hit_W, plan.v_racket_W_mps, plan.v_out_C_mps,
                plan.p_hit_C_m, plan.table.q, plan.table.v, plan.ik_info["q_hit"]):  # fmt: skip
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1.0
    with pytest.raises(TypeError):
        plan.ik_info["face"] = "backhand"
    with pytest.raises(AttributeError):
        plan.t_hit_s = 0.0
    for name in ("shiftRight", "ConcatenateInTime", "AppendCubicHermiteSegment"):
        assert not hasattr(plan.traj, name)
    assert copy.deepcopy(plan) is plan  # sharing is safe because nothing can change


def test_cloned_context_stepped_alone_leaves_the_original(cfg, setup):
    plant, handles, striker, x = setup
    ctx = _fixed_context(striker, x, crossing_ahead(cfg))
    sim = Simulator(striker, ctx)
    sim.AdvanceTo(1.0)
    plan0 = striker.plan(ctx)
    xd0 = [ctx.get_discrete_state(i).get_value().copy()
           for i in range(ctx.num_discrete_state_groups())]  # fmt: skip
    snapshot = (plan0.n_plans, plan0.t_hit_s, plan0.table.q.copy(), plan0.p_cross_C_m.copy())

    clone = ctx.Clone()
    # The clone sees another serve (a new crossing) and is stepped through its swing.
    striker.GetInputPort("predicted_crossing").FixValue(clone, crossing_ahead(cfg, 3.4, -0.3, 1.2))
    Simulator(striker, clone).AdvanceTo(4.0)
    assert striker.plan(clone).n_plans > plan0.n_plans  # the clone did re-plan

    assert ctx.get_time() == pytest.approx(1.0)
    assert striker.plan(ctx) is plan0
    assert (plan0.n_plans, plan0.t_hit_s) == snapshot[:2]
    np.testing.assert_array_equal(plan0.table.q, snapshot[2])
    np.testing.assert_array_equal(plan0.p_cross_C_m, snapshot[3])
    for i, v in enumerate(xd0):
        np.testing.assert_array_equal(ctx.get_discrete_state(i).get_value(), v)


def test_contact_radius_override_reaches_impact_striker_and_bench():
    from rigs.striker_harness import build_bench
    from hb_drake.diagrams.rally_build import build_rally_diagram

    over = load_config(overrides={"shuttle": {"contact_radius_m": 0.021}})
    _, handles = build_rally_diagram(over)
    assert handles.impact.params.shuttle_radius_m == pytest.approx(0.021)
    assert handles.striker.string_bed_params == handles.impact.params
    bench = build_bench(over, [])
    assert bench.striker.string_bed_params == handles.impact.params


def test_high_crossing_is_hit_later_inside_the_reachable_set(setup):
    """A crossing above ``hit_height_range_m`` is not swung at without the search; with it the
    plan hits a later point of the flight, inside the reachable set the striker is given."""
    from hb_drake.control import strike_planning as sp
    from hb_drake.control.hit_point import HitPointSearch

    plant, handles, _, x = setup
    cfg = load_config(overrides={"striker": {"hit_search_s": [-0.1, 0.3],
                                             "hit_search_step_s": 0.05}})
    base = np.asarray(cfg.robot.base_xy_m)
    k, t_now = 0.2, 0.5
    p0, v0 = np.array([base[0] + 0.8, base[1] - 0.3, 2.9]), np.array([-1.5, 0.0, -1.0])
    t_cross = t_now + 0.3
    p_cross = sp.fly(p0, v0, k, t_cross - t_now, 0.025)[0]
    assert p_cross[2] > cfg.striker.hit_height_range_m[1]
    # Reachable: a box in front of the right shoulder, heights 1.2-1.8 m (frame B).
    lo_B, hi_B = np.array([0.0, -0.6, 1.2]), np.array([0.6, 0.1, 1.8])

    def indicator(p_B):
        p_B = np.atleast_2d(p_B)
        return np.all((p_B >= lo_B) & (p_B <= hi_B), axis=1).astype(float)

    est = np.r_[p0, v0, 1.0]
    crossing = np.r_[t_cross, p_cross, 1.0]
    plain = StrikerController(plant, handles, load_config(overrides=CROSSING_ONLY))
    plan0 = plain.initial_plan(0.0)
    assert plain.update_plan(plan0, t_now, crossing, x, est, k_per_m=k) is plan0
    ctl = StrikerController(plant, handles, cfg, reach_indicator=indicator)
    plan = ctl.update_plan(ctl.initial_plan(0.0), t_now, crossing, x, est, k_per_m=k)
    assert plan.swing and plan.t_hit_s > t_cross
    search = HitPointSearch.from_config(cfg, indicator)
    assert search.reach(plan.p_hit_C_m)[0] >= 0.5
    np.testing.assert_allclose(plan.p_hit_C_m, sp.fly(p0, v0, k, plan.t_hit_s - t_now, 0.025)[0],
                               atol=1e-9)  # fmt: skip


def test_return_is_planned_with_the_estimated_drag(setup):
    """The fitted k changes the planned exit velocity (a draggier shuttle is hit harder); off by
    ``plan_with_estimated_drag`` the nominal k plans it whatever the estimate."""
    plant, handles, _, x = setup
    cfg = load_config(overrides=CROSSING_ONLY)
    ctl = StrikerController(plant, handles, cfg)
    c = crossing_ahead(cfg)
    lo, hi = cfg.shuttle.drag_k_range_per_m
    v = [np.linalg.norm(ctl.update_plan(ctl.initial_plan(0.0), 0.5, c, x, k_per_m=k).v_out_C_mps)
         for k in (lo, hi)]
    assert v[1] > v[0] + 0.3
    off = StrikerController(plant, handles, load_config(overrides={
        "striker": {"plan_with_estimated_drag": False, "hit_search_step_s": 0.0}}))
    a, b = (off.update_plan(off.initial_plan(0.0), 0.5, c, x, k_per_m=k).v_out_C_mps
            for k in (lo, hi))
    np.testing.assert_allclose(a, b)


def test_hit_point_is_chosen_by_the_predicted_landing(setup):
    """Just left of the body's centre line at 1.7 m the crossing's swing is predicted to land
    ~1 m off the target (neither face reaches the wanted normal there); with
    ``hit_choose_by_aim`` a later point of the flight is planned too and the swing landing
    nearest the target is kept. The predicted landing is in the plan and the decision row."""
    from hb_drake.control import strike_planning as sp
    from hb_drake.systems.model_based_striker import DecisionLog

    plant, handles, _, x = setup
    base = np.asarray(load_config().robot.base_xy_m)
    lo_B, hi_B = np.array([0.0, -0.6, 0.9]), np.array([0.7, 0.6, 1.9])

    def indicator(p_B):
        p_B = np.atleast_2d(p_B)
        return np.all((p_B >= lo_B) & (p_B <= hi_B), axis=1).astype(float)

    k, t_now, v0 = 0.2, 0.5, np.array([-5.0, 0.0, -2.0])
    p0 = np.array([base[0] + 0.35, base[1] - 0.05, 1.7]) - 0.4 * v0
    t_cross, p_cross = t_now + 0.4, sp.fly(p0, v0, k, 0.4, 0.025)[0]
    est, crossing = np.r_[p0, v0, 1.0], np.r_[t_cross, p_cross, 1.0]
    plans = {}
    for on in (False, True):
        cfg = load_config(overrides={"striker": {"hit_search_s": [-0.1, 0.3],
                                                 "hit_search_step_s": 0.05,
                                                 "hit_choose_by_aim": on}})
        ctl = StrikerController(plant, handles, cfg, reach_indicator=indicator)
        plans[on] = ctl.update_plan(ctl.initial_plan(0.0), t_now, crossing, x, est, k_per_m=k)
        assert plans[on].swing
    tol = load_config().striker.aim_tolerance_m
    assert plans[False].t_hit_s == pytest.approx(t_cross - load_config().striker.timing_lead_s)
    assert _landing_miss_m(plans[False]) > 5 * tol
    assert plans[True].t_hit_s > plans[False].t_hit_s
    assert _landing_miss_m(plans[True]) < tol
    row = DecisionLog().with_plan(plans[True]).rows[0]
    np.testing.assert_allclose(row["predicted_landing_xy_m"],
                               plans[True].ik_info["predicted_landing_xy_m"])  # fmt: skip
    assert np.hypot(*(np.asarray(row["predicted_landing_xy_m"])
                      - np.asarray(row["p_target_C_m"][:2]))) < tol


def test_hit_waist_yaw_stays_within_its_travel_of_the_ready_posture():
    """``ik_waist_yaw_travel_rad`` bounds the hit posture's waist yaw around the ready one, and
    the follow-through stays inside too: on a crossing whose unbounded posture twists the waist
    0.7 rad, a 0.6 rad travel gives a posture (and a whole swing) inside it."""
    from hb_drake.models.robot_table import JOINT_NAMES

    wy = JOINT_NAMES.index("waist_yaw_joint")
    waist = {}
    for travel in (6.0, 0.6):
        cfg = load_config(overrides={"striker": {"hit_search_step_s": 0.0,
                                                 "ik_waist_yaw_travel_rad": travel}})
        plant, handles, x = home_plant(cfg)
        ctl = StrikerController(plant, handles, cfg)
        plan = ctl.update_plan(ctl.initial_plan(0.0), 1.2, crossing_ahead(cfg, dy=0.3, z=1.3), x)
        assert plan.swing
        ts = np.linspace(plan.traj.start_time(), plan.traj.end_time(), 200)
        waist[travel] = (plan.traj.value(plan.t_hit_s)[wy],
                         np.array([plan.traj.value(t)[wy] for t in ts]), ctl.q_ready[wy])
    hit_free, _, ready = waist[6.0]
    assert abs(hit_free - ready) > 0.65  # the bound below bites on this crossing
    hit, path, ready = waist[0.6]
    assert abs(hit - ready) <= 0.6 + 1e-6
    assert np.all(np.abs(path - ready) <= 0.6 + 1e-6)


def test_a_replan_keeps_to_the_last_swings_hit_time():
    """Replans choose among the points near the previous swing's hit time (nearest first) and
    fall back to the whole flight only when none is near."""
    from hb_drake.control.hit_choice import near_previous_hit as _near_previous_hit

    cands = [(t, np.array([0.0, 0.0, t]), np.zeros(3)) for t in (2.00, 1.95, 2.05, 2.10, 2.30)]
    near = _near_previous_hit(cands, 2.09, 0.06)
    assert [round(x[0], 2) for x in near] == [2.10, 2.05]
    assert _near_previous_hit(cands, 3.0, 0.06) is cands


def test_the_hit_choice_takes_a_swing_that_crosses_the_net_over_one_landing_nearer():
    """Among the flight's candidates the swing predicted to cross the net wins, though another
    is predicted to land nearer the target through the net (its landing ranked it first); of
    two predicted into the net, the nearer to crossing."""
    from types import SimpleNamespace

    from hb_drake.control import strike_planning as sp
    from hb_drake.control.hit_choice import aim_score_m, best_swing

    target = np.array([1.5, 0.0, 0.0])

    def swing(landing_x_m, net_margin_m):
        miss = np.array([landing_x_m - target[0], 0.0])
        return SimpleNamespace(swing=True, p_target_C_m=target, ik_info=dict(
            predicted_landing_xy_m=(landing_x_m, 0.0), predicted_net_margin_m=net_margin_m,
            aim_score_m=sp.aim_score_m(miss, net_margin_m - 0.15)))

    class Stroke:
        def __init__(self, plans):
            self.plans = plans

        def make_plan(self, plan, t, t_hit, *args, **kwargs):
            return self.plans[int(t_hit)]

    cfg = SimpleNamespace(hit_choose_by_aim=True, aim_tolerance_m=0.1)
    cands = [(i, np.zeros(3), np.zeros(3)) for i in range(3)]

    def choose(plans):
        return best_swing(Stroke(plans), cfg, cands, None, 0.0, None, None, None, False,
                          target, None, 0.2)

    into, crosses = swing(1.45, 0.05), swing(2.1, 0.6)
    assert _landing_miss_m(into) < _landing_miss_m(crosses)
    assert choose([into, crosses, swing(0.5, -0.4)]) is crosses
    nearer = swing(1.0, 0.1)
    assert choose([swing(1.5, -0.3), nearer, swing(1.4, 0.0)]) is nearer
    assert aim_score_m(nearer) > sp.NET_MISS_PENALTY_M


def test_a_serve_is_replanned_only_when_its_crossing_moves_and_before_the_commit(cfg):
    """The replan gate: the same serve's crossing replans when it moved or was retimed, not
    after the commit time, not twice within the minimum interval; another serve's crossing waits
    for the follow-through; a first plan is always made."""
    import dataclasses

    from hb_drake.control.hit_choice import replan_wanted
    from hb_drake.control.strike_plan import JointTrajectory, StrikePlan

    c = cfg.striker
    q = np.zeros(NUM_JOINTS)
    rest = StrikePlan(JointTrajectory.rest_to_rest(q, q, 0.0, 1.0))
    p = np.array([-2.0, 0.2, 1.2])
    assert replan_wanted(rest, 0.5, 1.5, p, c, 0.3) == (True, False)
    plan = dataclasses.replace(rest, t_hit_s=1.5, t_cross_s=1.5, p_cross_C_m=p, t_planned_s=1.0)
    t = 1.0 + c.replan_min_interval_s
    moved = p + [0.0, 0.0, 2 * c.replan_position_m]
    assert replan_wanted(plan, t, 1.5, moved, c, 0.3) == (True, True)
    assert replan_wanted(plan, t, 1.5 + 2 * c.replan_time_s, p, c, 0.3) == (True, True)
    assert replan_wanted(plan, t, 1.5, p, c, 0.3) == (False, True)  # nothing changed
    assert replan_wanted(plan, 1.0 + 0.5 * c.replan_min_interval_s, 1.5, moved, c, 0.3)[0] is False
    assert replan_wanted(plan, 1.5 - 0.5 * c.commit_before_hit_s, 1.5, moved, c, 0.3)[0] is False
    t_next = 1.5 + 1.0  # the next serve's crossing
    assert replan_wanted(plan, 1.5 + 0.5 * c.follow_through_s, t_next, p, c, 0.3) == (False,
                                                                                       False)
    assert replan_wanted(plan, 1.5 + 1.1 * c.follow_through_s, t_next, p, c, 0.3) == (True, False)
