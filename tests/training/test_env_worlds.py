"""BatchedWorlds: accessors vs MuJoCo FK, serves vs the drag model, env-level racket hits,
per-world seeded randomization and determinism, backend selection and input checks."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hb_drake.physics.flight import law_flight
from hb_drake.physics.impact import impact_velocity
from training.env import BatchedWorlds, backend_for_device, load_env_config
from training.env.mj_model import FULL_PHYSICS
from training.rewards.rotations import quat_rotate


def _worlds(n=3, seed=0, **overrides) -> BatchedWorlds:
    return BatchedWorlds(num_worlds=n, seed=seed, threads=2,
                         env_cfg=load_env_config(overrides=overrides))  # fmt: skip


def _targets(w: BatchedWorlds, rng: np.random.Generator) -> np.ndarray:
    return w.home_q_rad + rng.uniform(-0.05, 0.05, size=(w.num_worlds, 29))


def test_policy_rate_kinematics_equal_forward_kinematics_of_the_state():
    with _worlds(reset_joint_noise_rad=0.05) as w:
        rng = np.random.default_rng(1)
        for _ in range(3):
            w.step(_targets(w, rng))
        assert np.allclose(w.time_s, 3 * 0.02)
        d = mujoco.MjData(w.model)
        state = w.backend.states()
        for i in range(w.num_worlds):
            m = w.backend.world_model(i)
            mujoco.mj_setState(m, d, state[i], FULL_PHYSICS)
            mujoco.mj_forward(m, d)
            for b, name in enumerate(w.body_names):
                bid = m.body(name).id
                assert np.allclose(w.body_pos_m[i, b], d.xpos[bid], atol=1e-12)
                assert np.allclose(w.body_quat_wxyz[i, b], d.xquat[bid], atol=1e-12)
            vel = np.empty(6)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, m.body("racket").id, vel, 0)
            assert np.allclose(w.racket_angvel_radps[i], vel[:3], atol=1e-9)
            assert np.allclose(w.racket_linvel_mps[i], vel[3:], atol=1e-9)
        assert np.allclose(w.qpos[:, :3], w.root_pos_m)
        assert w.foot_contact.shape == (3, 2) and w.foot_contact.all()  # standing on both feet
        assert np.all(np.abs(w.torque_Nm) <= w.model.actuator_forcerange[:, 1] + 1e-9)


def test_serve_launch_time_and_flight_equal_the_drag_model():
    with _worlds(n=2, first_serve_delay_range_s=[0.1, 0.1]) as w:
        for _ in range(5):  # 0.1 s: the serve is due at the start of the next policy step
            w.step(np.tile(w.home_q_rad, (2, 1)))
        assert np.all(w.serve_count == 0)
        w.step(np.tile(w.home_q_rad, (2, 1)))
        assert np.all(w.serve_count == 1) and np.allclose(w.serve_t_s, 0.1)
        for _ in range(9):
            w.step(np.tile(w.home_q_rad, (2, 1)))
        assert w.shuttle_in_flight.all() and not w.events.hit.any()
        for i in range(2):  # 0.2 s of flight, far from the racket: exactly the step law
            p, v = law_flight(w.serve_p0_m[i], w.serve_v0_mps[i], w.shuttle_k_per_m[i], 200)
            assert np.allclose(w.shuttle_pos_m[i], p[-1], atol=1e-12)
            assert np.allclose(w.shuttle_vel_mps[i], v[-1], atol=1e-12)
        lo, hi = w.cfg.shuttle.drag_k_range_per_m
        assert np.all((w.shuttle_k_per_m >= lo) & (w.shuttle_k_per_m <= hi))
        assert np.all(w.next_serve_t_s - 0.1 >= w.cfg.serve.interval_range_s[0])


def test_serves_drawn_in_batches_launch_at_their_scheduled_physics_step():
    with _worlds(n=4, first_serve_delay_range_s=[0.05, 0.6], serve_draw_period_s=0.25) as w:
        scheduled = w.next_serve_t_s.copy()
        launched_at = np.full(4, np.nan)
        for _ in range(40):
            w.step(np.tile(w.home_q_rad, (4, 1)))
            launched_at = np.where(w.served, w.serve_t_s, launched_at)
        assert np.all(w.serve_count == 1)
        assert np.allclose(launched_at, np.ceil(scheduled / w.dt_s - 1e-6) * w.dt_s, atol=1e-12)


def test_shuttle_thrown_at_the_racket_is_hit_with_the_shared_impact_model():
    with _worlds(n=2, serves_enabled=False) as w:
        n_W = quat_rotate(w.racket_quat_wxyz, np.tile([0.0, 0.0, 1.0], (2, 1)))
        side = np.array([1.0, -1.0])  # world 0 toward the forehand face, world 1 the backhand
        p0 = w.racket_pos_m + 0.25 * side[:, None] * n_W
        v0 = -20.0 * side[:, None] * n_W
        w.shuttle.launch(np.arange(2), p0, v0, np.array([0.2, 0.2]))
        w.step(np.tile(w.home_q_rad, (2, 1)))
        ev = w.events
        assert ev.hit.all()
        assert np.array_equal(ev.hit_side, side)
        assert np.all((ev.hit_time_s > 0.0) & (ev.hit_time_s < 0.02))
        expected = impact_velocity(ev.hit_in_v_mps, ev.hit_racket_v_mps, ev.hit_normal,
                                   w.shuttle.params)  # fmt: skip
        assert np.allclose(ev.hit_exit_v_mps, expected)
        # It leaves the face it hit: positive normal velocity relative to the racket.
        rel = np.sum((ev.hit_exit_v_mps - ev.hit_racket_v_mps) * ev.hit_normal, axis=1)
        assert np.all(rel > 5.0)
        assert np.all(np.sum(ev.hit_normal * n_W, axis=1) * side > 0.99)


def _rollout(n, seed, steps=8):
    with _worlds(n=n, seed=seed, reset_joint_noise_rad=0.05,
                 first_serve_delay_range_s=[0.02, 0.06]) as w:  # fmt: skip
        rng = np.random.default_rng(7)
        for _ in range(steps):  # targets for 3 worlds, the first n used
            w.step(w.home_q_rad + rng.uniform(-0.05, 0.05, size=(3, 29))[:n])
        return w.qpos.copy(), w.shuttle_pos_m.copy(), w.noise((4,), 1.0)


def test_same_seed_same_rollouts_and_worlds_independent_of_count():
    q_a, s_a, e_a = _rollout(3, seed=5)
    q_b, s_b, e_b = _rollout(3, seed=5)
    assert np.array_equal(q_a, q_b) and np.array_equal(s_a, s_b) and np.array_equal(e_a, e_b)
    q_c, s_c, _ = _rollout(3, seed=6)
    assert not np.allclose(q_a, q_c) and not np.allclose(s_a, s_c)
    # World 0 and 1 with 2 worlds equal worlds 0, 1 of 3 (same targets rows, same streams);
    # the serves of a draw are solved in one batch, so launches agree to the solver's
    # convergence (well inside its 0.1 mm target tolerance), not bit for bit.
    q_d, s_d, _ = _rollout(2, seed=5)
    assert np.array_equal(q_d, q_a[:2]) and np.allclose(s_d, s_a[:2], rtol=0.0, atol=1e-6)


def test_randomization_per_world_within_ranges_and_redrawn_at_reset():
    with _worlds(n=3) as w:
        dr = w.env_cfg.randomization
        base = w.model
        kp0 = base.actuator_gainprm[:, 0]
        fr = [w.backend.world_model(i).geom_friction[0, 0] / base.geom_friction[0, 0]
              for i in range(3)]  # fmt: skip
        assert len(set(np.round(fr, 12))) == 3
        assert all(dr.friction_scale_range[0] <= f <= dr.friction_scale_range[1] for f in fr)
        for i in range(3):
            m = w.backend.world_model(i)
            s = m.actuator_gainprm[:, 0] / kp0
            assert np.all((s >= dr.kp_scale_range[0]) & (s <= dr.kp_scale_range[1]))
            assert np.allclose(m.actuator_biasprm[:, 1], -m.actuator_gainprm[:, 0])
            ms = m.body_mass[1:] / base.body_mass[1:]
            assert np.all((ms >= dr.mass_scale_range[0]) & (ms <= dr.mass_scale_range[1]))
        before = w.backend.world_model(1).geom_friction[0, 0]
        w.reset([1])
        assert w.backend.world_model(1).geom_friction[0, 0] != before
    with _worlds(n=2, randomization={"enabled": False}) as w:
        assert w.backend.world_model(0) is w.backend.world_model(1) is w.model


def test_input_checks_and_warp_backend_error():
    with _worlds(n=2) as w:
        with pytest.raises(ValueError, match="joint targets must be"):
            w.step(np.zeros((3, 29)))
        with pytest.raises(ValueError, match="NaN"):
            w.step(np.full((2, 29), np.nan))
    try:
        import mujoco_warp  # noqa: F401
    except ImportError:
        with pytest.raises(RuntimeError, match="gpu"):
            BatchedWorlds(num_worlds=2, backend="warp")
    with pytest.raises(ValueError, match="unknown backend"):
        BatchedWorlds(num_worlds=2, backend="tpu")
    assert [backend_for_device(d) for d in ("cpu", "cuda", "cuda:1")] == ["cpu", "warp", "warp"]
    with pytest.raises(ValueError, match="unknown device"):
        backend_for_device("mps")
