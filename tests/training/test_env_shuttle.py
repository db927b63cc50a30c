"""The env's analytic shuttle: free flight is the step law (hb_drake.physics.flight), swept racket
contact without tunnelling, net and floor events (synthetic racket samples, no MuJoCo)."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.models.string_bed import StringBedParams
from hb_drake.physics.flight import law_flight
from training.env.shuttle_flight import NetGeometry, RacketSamples, ShuttleBatch

DT = 1e-3
PARAMS = StringBedParams(restitution=0.5, friction=0.3, net_radius_m=0.1,
                         net_half_thickness_m=0.0075, shuttle_radius_m=0.014)  # fmt: skip
NET = NetGeometry(bottom_m=0.764, top_m=1.524, half_width_m=3.05)
NO_NET = NetGeometry(bottom_m=0.0, top_m=0.0, half_width_m=-1.0)  # free flight only


def _far_racket(n: int, steps: int) -> RacketSamples:
    """A racket parked far from every shuttle (no contact possible)."""
    p = np.zeros((n, steps + 1, 3))
    p[..., :] = (-50.0, 0.0, 10.0)
    q = np.zeros((n, steps + 1, 4))
    q[..., 0] = 1.0
    return RacketSamples(p, q, np.zeros_like(p), np.zeros_like(p))


def _fly(batch: ShuttleBatch, racket: RacketSamples, steps: int) -> None:
    for i in range(steps):
        batch.physics_step(racket, i, np.full(batch.p_m.shape[0], i * DT), DT)


def test_free_flight_is_the_step_law_over_1p5s():
    p0 = np.array([[4.0, 0.0, 1.5], [4.5, 0.5, 1.2], [3.0, -0.8, 1.8]])
    v0 = np.array([[-14.0, 0.3, 12.0], [-25.0, -1.0, 15.0], [-8.0, 1.0, 10.0]])
    k = np.array([0.15, 0.22, 0.30])
    batch = ShuttleBatch(3, PARAMS, NO_NET, (8.0, 0.0, 1.0))
    batch.launch(np.arange(3), p0, v0, k)
    p_law, v_law = law_flight(p0, v0, k, 1500, DT)
    # Fly in 75 policy steps of 20 physics steps (the env's chunking), racket far away.
    worst = 0.0
    for j in range(75):
        _fly(batch, _far_racket(3, 20), 20)
        worst = max(worst, float(np.abs(batch.p_m - p_law[20 * (j + 1)]).max()))
    assert batch.in_flight.all()
    assert worst < 1e-12
    assert np.abs(batch.v_mps - v_law[-1]).max() < 1e-12


def _static_racket(n, steps, p_start, v, normal_axis_quat=(1.0, 0.0, 0.0, 0.0)):
    """Racket translating at constant velocity v (N, 3) from p_start (N, 3)."""
    t = np.arange(steps + 1) * DT
    p = p_start[:, None, :] + v[:, None, :] * t[None, :, None]
    q = np.tile(np.asarray(normal_axis_quat, float), (n, steps + 1, 1))
    return RacketSamples(p, q, np.repeat(v[:, None, :], steps + 1, 1), np.zeros_like(p))


@pytest.mark.parametrize("speed_mps", [5.0, 20.0, 40.0])
def test_no_tunnelling_and_exit_velocity(speed_mps):
    """Shuttles head-on into the string bed at relative speeds up to 40 m/s, started at many
    sub-step phases (so the crossing falls anywhere within a step): every one is hit exactly
    once, and the exit velocity is the hand-computed restitution result."""
    n = 40
    phases = np.linspace(0.0, 1.0, n, endpoint=False)
    # Start 0.5 m (+ a phase of one step's travel) above the forehand face, falling along -z.
    z0 = 0.5 + phases * speed_mps * DT
    p0 = np.stack([np.zeros(n), np.zeros(n), z0], 1)
    batch = ShuttleBatch(n, PARAMS, NET, (8.0, 0.0, 1.0))
    batch.launch(np.arange(n), p0, np.tile([0.0, 0.0, -speed_mps], (n, 1)), np.zeros(n))
    steps = int(np.ceil(0.6 / (speed_mps * DT))) + 5
    racket = _static_racket(n, steps, np.tile([0.0, 0.0, 0.0], (n, 1)), np.zeros((n, 3)))
    hits = np.zeros(n, dtype=int)
    for i in range(steps):
        batch.physics_step(racket, i, np.full(n, i * DT), DT)
        hits += batch.events.hit
        batch.begin_policy_step()
    assert np.all(hits == 1)
    # After the hit: u_n' = -e u_n (k = 0, racket at rest): v_z = e * speed (less gravity).
    assert np.allclose(batch.v_mps[:, 2], 0.5 * speed_mps, atol=9.81 * steps * DT + 1e-9)
    assert np.all(batch.p_m[:, 2] > 0.0)  # never passed through to the backhand side


def test_moving_racket_hits_resting_shuttle_at_40mps():
    """The racket sweeps through a nearly resting shuttle at 40 m/s (backhand face first); the
    shuttle leaves at (1 + e) * 40 m/s along -z (infinitely heavy racket)."""
    n = 25
    offsets = np.linspace(0.0, 0.04, n, endpoint=False)  # sub-step phases of the racket
    batch = ShuttleBatch(n, PARAMS, NET, (8.0, 0.0, 1.0))
    batch.launch(np.arange(n), np.tile([0.0, 0.0, 1.0], (n, 1)), np.zeros((n, 3)), np.zeros(n))
    racket = _static_racket(n, 40, np.stack([np.zeros(n), np.zeros(n), 1.5 + offsets], 1),
                            np.tile([0.0, 0.0, -40.0], (n, 1)))  # fmt: skip
    hits, side = np.zeros(n, dtype=int), np.zeros(n)
    v_exit, v_in = np.zeros((n, 3)), np.zeros((n, 3))
    for i in range(40):
        batch.physics_step(racket, i, np.full(n, i * DT), DT)
        ev = batch.events
        hits += ev.hit
        side = np.where(ev.hit, ev.hit_side, side)
        v_exit = np.where(ev.hit[:, None], ev.hit_exit_v_mps, v_exit)
        v_in = np.where(ev.hit[:, None], ev.hit_in_v_mps, v_in)
        batch.begin_policy_step()
    assert np.all(hits == 1)
    assert np.all(side == -1.0)  # the shuttle was below the racket: its backhand (-z_R) face
    # The shuttle fell ~12 ms before the hit: v_in = (0, 0, -g t). u_z = v_in + 40, n = -z:
    # u_n = -u_z -> u_n' = e u_z -> v_out_z = -40 - e (v_in_z + 40) (about -60 m/s).
    assert np.all((v_in[:, 2] < 0.0) & (v_in[:, 2] > -0.2))
    assert np.allclose(v_exit[:, :2], 0.0, atol=1e-12)
    assert np.allclose(v_exit[:, 2], -40.0 - 0.5 * (v_in[:, 2] + 40.0), atol=1e-9)


def test_net_hit_net_crossing_and_landing_point():
    """Three shuttles toward our side: into the net, over it, and one that lands; the landing
    point is where the law's path (straight within a step) meets z = r."""
    p0 = np.array([[3.0, 0.0, 1.6], [3.0, 0.0, 2.5], [-1.0, 0.2, 1.0]])
    v0 = np.array([[-10.0, 0.0, 0.0], [-10.0, 0.0, 2.0], [-3.0, 0.0, 2.0]])
    k = np.array([0.2, 0.2, 0.2])
    batch = ShuttleBatch(3, PARAMS, NET, (8.0, 0.0, 1.0))
    batch.launch(np.arange(3), p0, v0, k)
    net_hit, crossed, landed = np.zeros(3, bool), np.zeros(3, bool), np.zeros(3, bool)
    crossing_p, landing_p = np.zeros((3, 3)), np.zeros((3, 3))
    for i in range(3000):
        batch.physics_step(_far_racket(3, 1), 0, np.full(3, i * DT), DT)
        ev = batch.events
        net_hit |= ev.net_hit
        crossed |= ev.net_crossed
        crossing_p = np.where(ev.net_crossed[:, None], ev.net_crossing_p_m, crossing_p)
        landing_p = np.where(ev.landed[:, None], ev.landing_p_m, landing_p)
        landed |= ev.landed
        batch.begin_policy_step()
    assert net_hit.tolist() == [True, False, False]
    assert crossed.tolist() == [False, True, False]
    assert crossing_p[1, 2] > NET.top_m and abs(crossing_p[1, 0]) < 1e-9
    assert landed.tolist() == [False, True, True]  # the one caught by the net rests there
    assert batch.p_m[0, 0] > 0.0 and batch.p_m[0, 2] >= NET.bottom_m
    assert not batch.in_flight.any()

    r = PARAMS.shuttle_radius_m
    p_law, _ = law_flight(p0[2], v0[2], 0.2, 3000, DT)
    n = int(np.flatnonzero(p_law[:, 2] <= r)[0])
    f = (p_law[n - 1, 2] - r) / (p_law[n - 1, 2] - p_law[n, 2])
    expected = p_law[n - 1] + f * (p_law[n] - p_law[n - 1])
    assert np.linalg.norm(landing_p[2] - expected) < 1e-12


def test_swinging_racket_cannot_tunnel_through_a_shuttle():
    """A racket swung about a vertical axis 0.5 m away at 80 rad/s (string-bed centre at 40 m/s)
    meets resting shuttles placed at many angular phases ahead of it: each is hit exactly once
    by the forehand face and leaves at about (1 + e) x the contact point's speed."""
    import mujoco

    omega, radius, n, steps = 80.0, 0.5, 30, 12
    theta0 = -np.linspace(0.0, omega * DT, n, endpoint=False) - 0.2  # sub-step phases
    t = np.arange(steps + 1) * DT
    theta = theta0[:, None] + omega * t[None, :]
    c, s = np.cos(theta), np.sin(theta)
    p = np.stack([radius * c, radius * s, np.ones_like(c)], -1)
    v = np.stack([-radius * omega * s, radius * omega * c, np.zeros_like(c)], -1)
    q = np.zeros((n, steps + 1, 4))
    for i in range(n):
        for j in range(steps + 1):
            # x_R radial (the shaft), z_R along the swing (forehand face first), y_R = z x x.
            rot = np.array([[c[i, j], 0.0, -s[i, j]], [s[i, j], 0.0, c[i, j]], [0.0, -1.0, 0.0]])
            mujoco.mju_mat2Quat(q[i, j], rot.ravel())
    w = np.tile([0.0, 0.0, omega], (n, steps + 1, 1))
    batch = ShuttleBatch(n, PARAMS, NO_NET, (8.0, 0.0, 1.0))
    batch.launch(np.arange(n), np.tile([radius, 0.0, 1.0], (n, 1)), np.zeros((n, 3)), np.zeros(n))
    racket = RacketSamples(p, q, v, w)
    hits, side, v_exit = np.zeros(n, dtype=int), np.zeros(n), np.zeros((n, 3))
    for i in range(steps):
        batch.physics_step(racket, i, np.full(n, i * DT), DT)
        ev = batch.events
        hits += ev.hit
        side = np.where(ev.hit, ev.hit_side, side)
        v_exit = np.where(ev.hit[:, None], ev.hit_exit_v_mps, v_exit)
        batch.begin_policy_step()
    assert np.all(hits == 1)
    assert np.all(side == 1.0)
    assert np.allclose(v_exit[:, 1], (1.0 + 0.5) * omega * radius, rtol=0.05)


def test_quaternion_to_rotation_matches_mujoco():
    import mujoco

    from training.env.shuttle_flight import quat_to_rotation

    q = np.random.default_rng(3).normal(size=(5, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    for qi, R in zip(q, quat_to_rotation(q)):
        ref = np.empty(9)
        mujoco.mju_quat2Mat(ref, qi)
        assert np.allclose(R, ref.reshape(3, 3), atol=1e-12)
