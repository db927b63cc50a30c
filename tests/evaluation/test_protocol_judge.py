"""Protocol (nets, blocks, the serve machine's own draws) and the plain-Python serve judge."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.config import load_config
from hb_drake.evaluation.judge import ServeJudge
from hb_drake.evaluation.protocol import (
    apply_protocol, block_launch_times_s, blocks, get_protocol,
)  # fmt: skip
from hb_drake.physics.serves import serve_wait_s


def test_protocols_set_net_region_interval():
    cfg = load_config()
    for name, net in (("paper", 1.2), ("bwf", 1.524)):
        c = apply_protocol(cfg, get_protocol(name), seed=7)
        assert c.court.net_height_m == net and c.seed == 7
        assert (c.court.singles_length_m, c.court.singles_width_m) == (6.7, 5.18)
        assert tuple(c.serve.interval_range_s) == (1.5, 2.0)
    with pytest.raises(ValueError, match="unknown protocol"):
        get_protocol("itf")


def test_blocks_and_launch_times():
    assert blocks(25, 10) == [(0, 10), (10, 20), (20, 25)]
    with pytest.raises(ValueError):
        blocks(0)
    cfg = load_config().serve
    t = block_launch_times_s(3, 10, 13, cfg)
    assert len(t) == 4
    np.testing.assert_allclose(np.diff(t), [serve_wait_s(3, j, cfg) for j in (11, 12, 13)])
    assert t[0] == pytest.approx(serve_wait_s(3, 10, cfg))


class _Court:
    net_height_m = 1.2
    net_half_width_m = 3.05

    @staticmethod
    def in_landing_region(x, y):
        return (0.0 <= x <= 6.7) & (abs(y) <= 2.59)


_HITS = [0]  # the engine's racket-hit counter: cumulative over the run


def _fly(judge, p0, v0, t0, steps, hit_at=None, feet=(True, True), pelvis=0.78, dt=0.005):
    p, v = np.array(p0, float), np.array(v0, float)
    count = _HITS[0]
    for i in range(steps):
        if hit_at is not None and i == hit_at:
            count, v = count + 1, np.array([6.0, 0.0, 4.0])
            _HITS[0] = count
        p = p + v * dt
        v = v + np.array([0, 0, -9.81]) * dt
        judge.update(p, v, feet, False, pelvis, count, t0 + i * dt, +1.0)
        if p[2] <= 0.0:
            break


def test_mocap_seeds_per_block_and_noise_stream():
    from hb_drake.evaluation.protocol import mocap_seed

    seeds = {mocap_seed(0, b) for b in range(50)}
    assert len(seeds) == 50  # every block its own noise
    assert mocap_seed(3, 4) == mocap_seed(3, 4, 0)  # stream 0 is the default draw
    others = [mocap_seed(3, 4, k) for k in (1, 2, 3)]
    assert len(set(others) | {mocap_seed(3, 4)}) == 4
    assert all(0 <= s < 2**31 - 1 for s in others)
    assert load_config().mocap.noise_stream == 0
    assert load_config(overrides={"mocap": {"noise_stream": 2}}).mocap.noise_stream == 2


def test_judge_outcomes():
    _HITS[0] = 0
    j = ServeJudge(_Court(), 0.014)
    j.new_serve(0, 0.2)
    _fly(j, (-2.0, 0.0, 1.5), (0.0, 0.0, 0.0), 0.0, 400)  # falls to the floor untouched
    j.new_serve(1, 0.2)
    _fly(j, (-2.0, 0.0, 1.5), (0.0, 0.0, 0.0), 2.0, 400, hit_at=5)  # lobbed over the net
    j.new_serve(2, 0.2)
    _fly(j, (-2.0, 0.0, 1.5), (0.0, 0.0, 0.0), 4.0, 400, hit_at=5, feet=(False, False))
    j.new_serve(3, 0.2)
    _fly(j, (-2.0, 0.0, 1.5), (0.0, 0.0, 0.0), 6.0, 3, pelvis=0.3)  # the robot is down
    j.new_serve(4, 0.2)  # the next serve is still judged
    _fly(j, (-2.0, 0.0, 1.5), (0.0, 0.0, 0.0), 8.0, 400, hit_at=5)
    o = j.outcomes
    assert o[0]["outcome"] == "miss" and o[0]["stroke"] == "none"
    assert o[1]["outcome"] == "success" and o[1]["stroke"] == "F" and o[1]["landing_x_m"] > 0
    assert o[2]["stroke"] == "J"
    assert o[3]["outcome"] == "fall" and o[3]["fell"]
    assert o[4]["outcome"] == "success" and j.falls == 1


def test_serve_j_is_the_machines_draw_in_any_order():
    from hb_drake.physics.serves import sample_serve, serve_rng
    from hb_drake.systems.serve_machine import ServeMachine

    cfg = apply_protocol(load_config(), get_protocol("bwf"), seed=11)
    machine = ServeMachine(cfg)
    ctx = machine.CreateDefaultContext()
    for j in (7, 3, 12):  # a block's first serve, out of order
        ctx.SetTime(1.5 * j)
        got = machine.serve(ctx, serve_index=j)
        want = sample_serve(serve_rng(11, j), cfg.serve, cfg.shuttle, cfg.robot.base_xy_m,
                            1.5 * j, serve_index=j)  # fmt: skip
        assert got.serve_index == j
        np.testing.assert_array_equal(got.v0_C_mps, want.v0_C_mps)
        np.testing.assert_array_equal(got.target_p_C_m, want.target_p_C_m)
