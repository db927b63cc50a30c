"""rigs.hit_execution's comparison of a hit with its plan, on hand-built hits with known errors."""

from __future__ import annotations

import numpy as np
import pytest

from rigs.hit_execution import arm_tracking, elevation_deg, hit_row, summarize


class _Plan:
    t_hit_s = 1.0
    face = "forehand"
    n_hit_W = np.array([1.0, 0.0, 0.0])
    v_racket_W_mps = np.array([4.0, 0.0, 0.0])
    v_out_C_mps = np.array([6.0, 0.0, 6.0])  # 45 deg up
    p_hit_C_m = np.array([-2.2, 0.1, 1.3])
    jump_apex_s = float("nan")
    t_planned_s = 0.7
    ik_info = {"predicted_net_margin_m": 0.42}


class _Hit:
    def __init__(self, n, v_c, v_out, p, t_s=1.002):
        self.t_s = t_s
        self.n_W_x, self.n_W_y, self.n_W_z = n
        self.v_C_W_x, self.v_C_W_y, self.v_C_W_z = v_c
        self.v_out_W_x, self.v_out_W_y, self.v_out_W_z = v_out
        self.p_WS_x, self.p_WS_y, self.p_WS_z = p


def _rot_z(v, deg):
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def test_a_hit_with_known_errors():
    plan = _Plan()
    v_out = np.array([np.cos(np.radians(30.0)), 0.0, np.sin(np.radians(30.0))]) * 7.0
    hit = _Hit(n=-_rot_z(plan.n_hit_W, 10.0),  # the other face's side: the same line
               v_c=_rot_z(plan.v_racket_W_mps, 20.0) * 0.75, v_out=v_out,
               p=plan.p_hit_C_m + [0.0, 0.03, 0.04])
    r = hit_row(hit, plan)
    assert r["normal_error_deg"] == pytest.approx(10.0)
    assert r["racket_direction_error_deg"] == pytest.approx(20.0)
    assert r["racket_speed_mps"] == pytest.approx(3.0)
    assert r["racket_speed_plan_mps"] == pytest.approx(4.0)
    assert r["exit_elevation_plan_deg"] == pytest.approx(45.0)
    assert r["exit_elevation_deg"] == pytest.approx(30.0)
    assert r["exit_speed_mps"] == pytest.approx(7.0)
    assert r["miss_cm"] == pytest.approx(5.0)
    assert r["dt_hit_ms"] == pytest.approx(2.0)
    assert r["plan_age_ms"] == pytest.approx(302.0)  # the plan in force was made at 0.7 s
    assert r["predicted_net_margin_m"] == pytest.approx(0.42)
    assert elevation_deg([0.0, 1.0, -1.0]) == pytest.approx(-45.0)


def test_summary_per_outcome():
    plan = _Plan()
    rows = []
    for k, (deg, outcome) in enumerate([(5.0, "success"), (15.0, "net"), (25.0, "success")]):
        v_out = np.array([np.cos(np.radians(45.0 - deg)), 0.0, np.sin(np.radians(45.0 - deg))])
        hit = _Hit(n=plan.n_hit_W, v_c=_rot_z(plan.v_racket_W_mps, deg), v_out=6.0 * v_out,
                   p=plan.p_hit_C_m)
        rows.append({"serve_index": k, **hit_row(hit, plan), "outcome": outcome,
                     "lagging_joint": "right_elbow_joint", "lagging_joint_mps": 0.1 * k})
    s = summarize(rows)
    assert s["all"]["hits"] == 3 and s["net"]["hits"] == 1 and s["success"]["hits"] == 2
    assert s["all"]["racket_direction_error_deg"]["median"] == pytest.approx(15.0)
    assert s["net"]["exit_elevation_error_deg"]["median"] == pytest.approx(15.0)  # |-15|
    assert s["success"]["racket_speed_ratio"]["median"] == pytest.approx(1.0)
    assert "lagging_joint" not in s["all"]
    assert s["all"]["lagging_joint_mps"]["median"] == pytest.approx(0.1)
    assert summarize([]) == {"all": {"hits": 0}}


class _RefPlan:
    """A plan whose joint reference moves joint 0 at 2 rad/s and holds the rest."""

    def reference(self, t_s):
        q, v = np.zeros(29), np.zeros(29)
        q[0], v[0] = 2.0 * t_s, 2.0
        return q, v, np.zeros(29)


def test_arm_tracking_reads_the_lag_the_rate_and_the_saturation():
    limits = np.full(29, 10.0)
    samples = []
    for k in range(12):  # 5 ms apart up to 5 ms past the hit at 1.0 s
        t = 0.95 + 0.005 * k
        q, v, tau = np.zeros(29), np.zeros(29), np.zeros(29)
        q[0], v[0] = 2.0 * t - 0.1, 1.5  # 0.1 rad behind, at 3/4 of the planned rate
        tau[0] = 10.0 if k >= 8 else 5.0  # at the limit from 0.99 s
        samples.append((t, q, v, tau))
    r = arm_tracking(samples, _RefPlan(), 1.0, [0, 1], limits)
    assert r["arm_q_error_rad"] == pytest.approx(0.1)
    assert r["arm_rate_ratio"] == pytest.approx(0.75)
    assert r["arm_saturated_share"] == pytest.approx(3 / 11)  # 0.99, 0.995, 1.0 of 0.95..1.0
    assert arm_tracking(samples, _RefPlan(), 1.0, [1], limits)["arm_saturated_share"] == 0.0
    with pytest.raises(ValueError, match="after the hit"):
        arm_tracking(samples[:5], _RefPlan(), 1.0, [0], limits)


def test_the_bases_share_of_the_racket_velocity(drake_plant):
    """A pelvis turning at 1 rad/s about z with the joints still moves a racket point at
    w x r, all of it the base's; an elbow rate with the base still is all the joints'."""
    from pydrake.multibody.math import SpatialVelocity

    from hb_drake.models.drake_plant import set_home_state
    from hb_drake.models.robot_table import JOINT_NAMES
    from rigs.hit_execution import racket_velocity_parts

    plant, _, h, _ = drake_plant
    ctx = plant.CreateDefaultContext()
    set_home_state(plant, ctx, h)
    p_W = plant.EvalBodyPoseInWorld(ctx, h.racket).translation() + [0.0, 0.0, 0.3]
    v0 = int(h.pelvis.floating_velocities_start_in_v())
    base = np.arange(v0, v0 + 6)
    plant.SetFreeBodySpatialVelocity(ctx, h.pelvis, SpatialVelocity([0, 0, 1.0], [0, 0, 0]))
    r = p_W - plant.EvalBodyPoseInWorld(ctx, h.pelvis).translation()
    w_x_r = np.cross([0.0, 0.0, 1.0], r)
    d = racket_velocity_parts(plant, ctx, h.racket, p_W, base, w_x_r)
    assert d["base_along_stroke_mps"] == pytest.approx(np.linalg.norm(w_x_r), rel=1e-9)
    assert d["racket_speed_joints_mps"] == pytest.approx(0.0, abs=1e-9)
    assert racket_velocity_parts(plant, ctx, h.racket, p_W, base, -w_x_r)[
        "base_along_stroke_mps"] == pytest.approx(-np.linalg.norm(w_x_r), rel=1e-9)
    plant.SetVelocities(ctx, np.zeros(plant.num_velocities()))
    v = np.zeros(plant.num_velocities())
    v[h.joint_velocity_indices(plant)[JOINT_NAMES.index("right_elbow_joint")]] = 2.0
    plant.SetVelocities(ctx, v)
    d = racket_velocity_parts(plant, ctx, h.racket, p_W, base, [1.0, 0.0, 0.0])
    assert d["base_along_stroke_mps"] == pytest.approx(0.0, abs=1e-12)
    assert d["racket_speed_joints_mps"] > 0.1
    # Planned: the elbow and the shoulder pitch at 2 rad/s; only the elbow moves: the shoulder
    # lags, costing its column's share of the stroke direction.
    names = ("right_shoulder_pitch_joint", "right_elbow_joint")
    cols = h.joint_velocity_indices(plant)[[JOINT_NAMES.index(n) for n in names]]
    from pydrake.multibody.tree import JacobianWrtVariable

    W = plant.world_frame()
    p_R = plant.EvalBodyPoseInWorld(ctx, h.racket).inverse().multiply(p_W)
    J = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV,
                                                h.racket.body_frame(), p_R, W, W)
    u = J[:, cols[0]] / np.linalg.norm(J[:, cols[0]])  # the stroke along the shoulder's column
    d = racket_velocity_parts(plant, ctx, h.racket, p_W, base, u, cols, [2.0, 2.0], names)
    assert d["lagging_joint"] == "right_shoulder_pitch_joint"
    assert d["lagging_joint_mps"] == pytest.approx(2.0 * np.linalg.norm(J[:, cols[0]]))
