"""Serves (hb_drake.physics.serves) and the ServeMachine: seeded schedule, serve distribution,
records, the launch pattern on the plant."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.config import load_config
from hb_drake.physics.flight import law_state_at
from hb_drake.physics.serves import SERVE_RECORD_SIZE, ServeRecord, sample_serve, serve_rng
from hb_drake.systems.serve_machine import ServeMachine, launch_shuttle


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def test_sample_serve_is_seeded_and_within_ranges(cfg):
    base = (-2.5, 0.3)
    a = sample_serve(serve_rng(7, 3), cfg.serve, cfg.shuttle, base, 1.0, serve_index=3)
    b = sample_serve(serve_rng(7, 3), cfg.serve, cfg.shuttle, base, 1.0, serve_index=3)
    np.testing.assert_array_equal(a.to_vector(), b.to_vector())
    c = sample_serve(serve_rng(8, 3), cfg.serve, cfg.shuttle, base, 1.0)
    assert not np.allclose(a.p0_C_m, c.p0_C_m)
    s = cfg.serve
    for rec in (a, c):
        assert s.launch_x_range_m[0] <= rec.p0_C_m[0] <= s.launch_x_range_m[1]
        assert cfg.shuttle.drag_k_range_per_m[0] <= rec.k_per_m <= cfg.shuttle.drag_k_range_per_m[1]
        assert rec.target_p_C_m[0] == pytest.approx(base[0] + s.target_plane_offset_m)
        assert abs(rec.target_p_C_m[1] - base[1]) <= max(map(abs, s.target_y_offset_range_m))


def test_serve_reaches_its_target_at_its_flight_time(cfg):
    rec = sample_serve(serve_rng(0, 0), cfg.serve, cfg.shuttle, (-2.5, 0.0), 0.0)
    p, _ = law_state_at(rec.p0_C_m, rec.v0_C_mps, rec.k_per_m, rec.flight_time_s)
    assert np.linalg.norm(p - rec.target_p_C_m) < 1e-6  # on the step law's own flight


def test_jump_branch_draws_high_targets(cfg):
    high = load_config(overrides={"serve": {"jump_probability": 1.0}})
    low = load_config(overrides={"serve": {"jump_probability": 0.0}})
    for j in range(3):
        h = sample_serve(serve_rng(1, j), high.serve, high.shuttle, (-2.5, 0.0), 0.0)
        lo = sample_serve(serve_rng(1, j), low.serve, low.shuttle, (-2.5, 0.0), 0.0)
        assert h.needs_jump and not lo.needs_jump
        assert high.serve.jump_target_z_range_m[0] <= h.target_p_C_m[2]
        assert lo.target_p_C_m[2] <= low.serve.target_z_range_m[1]


def test_machine_schedule_outputs_and_record_roundtrip(cfg):
    m = ServeMachine(cfg, seed=3)
    ctx = m.CreateDefaultContext()
    rec_port, k_port = m.GetOutputPort("serve_record"), m.GetOutputPort("drag_k_per_m")
    assert rec_port.size() == SERVE_RECORD_SIZE == 14
    assert rec_port.Eval(ctx)[0] == -1.0 and m.current_record(ctx) is None
    assert k_port.Eval(ctx)[0] == pytest.approx(np.mean(cfg.shuttle.drag_k_range_per_m))
    lo, hi = cfg.serve.interval_range_s
    h = cfg.sim.time_step_s
    times, records = [0.0], []
    for j in range(3):
        t = m.next_serve_time_s(ctx)
        assert abs(t / h - round(t / h)) < 1e-6  # launches on a physics step boundary
        assert lo - h <= t - times[-1] <= hi + h
        ctx.SetTime(t)
        records.append(m.serve(ctx))
        times.append(t)
        assert records[-1].serve_index == j and records[-1].t_s == t
        np.testing.assert_array_equal(rec_port.Eval(ctx), records[-1].to_vector())
        assert k_port.Eval(ctx)[0] == records[-1].k_per_m
    back = ServeRecord.from_vector(records[-1].to_vector())
    assert back.as_log_dict() == records[-1].as_log_dict()
    # Same seed -> same serves in a fresh context; serves depend on the seed, not on history.
    ctx2 = m.CreateDefaultContext()
    ctx2.SetTime(m.next_serve_time_s(ctx2))
    np.testing.assert_array_equal(m.serve(ctx2).to_vector(), records[0].to_vector())


def test_launch_shuttle_sets_plant_state(drake_plant, cfg):
    plant, _, handles, diagram = drake_plant
    ctx = diagram.CreateDefaultContext()
    plant_ctx = plant.GetMyContextFromRoot(ctx)
    rec = sample_serve(serve_rng(0, 1), cfg.serve, cfg.shuttle, (-2.5, 0.0), 0.0)
    launch_shuttle(plant, plant_ctx, handles.shuttle, rec)
    X = plant.EvalBodyPoseInWorld(plant_ctx, handles.shuttle)
    V = plant.EvalBodySpatialVelocityInWorld(plant_ctx, handles.shuttle)
    np.testing.assert_allclose(X.translation(), rec.p0_C_m)
    np.testing.assert_allclose(V.translational(), rec.v0_C_mps)
    np.testing.assert_allclose(V.rotational(), 0.0)


def test_batched_sample_serves_match_sample_serve(cfg):
    from hb_drake.physics.serves import sample_serves

    base = np.array([[-2.5, 0.0], [-2.0, 0.4], [-3.0, -0.3]])
    batch = sample_serves([serve_rng(4, j) for j in range(3)], cfg.serve, cfg.shuttle, base,
                          [1.0, 2.0, 3.0], [0, 1, 2])  # fmt: skip
    for j, rec in enumerate(batch):
        one = sample_serve(serve_rng(4, j), cfg.serve, cfg.shuttle, base[j], 1.0 + j, j)
        assert rec.serve_index == one.serve_index and rec.needs_jump == one.needs_jump
        np.testing.assert_array_equal(rec.p0_C_m, one.p0_C_m)
        np.testing.assert_array_equal(rec.target_p_C_m, one.target_p_C_m)
        np.testing.assert_allclose(rec.v0_C_mps, one.v0_C_mps, atol=1e-4)
    assert sample_serves([], cfg.serve, cfg.shuttle, np.zeros((0, 2)), []) == []


def test_launch_times_are_step_boundaries_and_the_schedule_does_not_drift(cfg):
    from hb_drake.physics.serves import serve_wait_s

    m = ServeMachine(cfg, seed=11)
    ctx = m.CreateDefaultContext()
    h = cfg.sim.time_step_s
    scheduled = 0.0
    for j in range(6):
        scheduled += serve_wait_s(11, j, cfg.serve)
        t = m.next_serve_time_s(ctx)
        # the first boundary at or after the scheduled time (the schedule is not re-based on
        # the rounded launches: the env's schedule)
        assert scheduled - 1e-9 <= t < scheduled + h
        assert t == round(t / h) * h
        ctx.SetTime(t)
        assert m.serve(ctx).t_s == t
    ctx.SetTime(m.next_serve_time_s(ctx) + 0.37 * h)
    with pytest.raises(ValueError, match="step boundaries"):
        m.serve(ctx)
