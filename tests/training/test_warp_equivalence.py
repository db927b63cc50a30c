"""The mujoco_warp backend on Warp's CPU device against the mujoco.rollout backend.

Same seed (so the same reset noise, the same randomized model of every world), the same joint
targets: joint angles and base pose after 1 and after 50 policy steps, the shuttle's flight and
a racket hit, and world i's independence of the number of worlds.

Why the bounds are not machine precision: mujoco_warp computes in float32 (MuJoCo C in
float64; the float32 spacing at the base's |x| = 2.5 m is 2.4e-7 m) and its Newton solver warm
starts from the last step while the rollout backend starts every call from zero, so the solver
stops at a slightly different point of its tolerance. One policy step (20 physics steps) keeps
the states within a few float32 spacings; over 50 policy steps contact impacts (feet on the
floor, a fall) amplify those differences. The bounds are ~10x the measured values (in the
comments; printed by the tests with -s) and still far below what a different contact set or a
different law would give (a foot contact missed for one step moves joints by > 1e-2 rad).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco_warp", reason="mujoco_warp is not installed (requirements-gpu.lock "
                    "installs it: make test)")  # fmt: skip

from training.env import BatchedWorlds, load_env_config  # noqa: E402

pytestmark = pytest.mark.slow

# Measured (3 worlds, seed 1, reset noise 0.1 rad, randomized models, 2026-12-16):
# after 1 policy step  joints 6.7e-7 rad, base position 5.7e-7 m, base quaternion 9.5e-8;
# after 50 policy steps joints 1.2e-4 rad, base position 2.5e-5 m, base quaternion 1.1e-4.
BOUND_1 = {"joints_rad": 1e-5, "base_pos_m": 1e-5, "base_quat": 1e-5}
BOUND_50 = {"joints_rad": 2e-3, "base_pos_m": 5e-4, "base_quat": 2e-3}


def _env_cfg(**overrides):
    return load_env_config(overrides={"serves_enabled": False, "reset_joint_noise_rad": 0.1,
                                      **overrides})  # fmt: skip


def _pair(n: int, seed: int = 1, **overrides):
    cfg = _env_cfg(**overrides)
    return (BatchedWorlds(num_worlds=n, seed=seed, env_cfg=cfg, backend="cpu", threads=1),
            BatchedWorlds(num_worlds=n, seed=seed, env_cfg=cfg, backend="warp", device="cpu"))


def _targets(worlds: BatchedWorlds, k: int) -> np.ndarray:
    """Swinging joint targets (rad) around the home posture, different per joint."""
    wave = 0.2 * np.sin(0.1 * k + np.arange(worlds.model.nu))
    return np.tile(worlds.home_q_rad + wave, (worlds.num_worlds, 1))


def _errors(a: BatchedWorlds, b: BatchedWorlds) -> dict[str, float]:
    d = np.abs(a.qpos - b.qpos)
    return {"joints_rad": float(d[:, 7:].max()), "base_pos_m": float(d[:, :3].max()),
            "base_quat": float(d[:, 3:7].max())}  # fmt: skip


def test_joint_and_base_state_after_1_and_50_policy_steps():
    cpu, warp = _pair(3)
    try:
        assert np.array_equal(cpu.backend.states(), warp.backend.states())  # same resets
        for name in ("geom_friction", "actuator_gainprm", "body_mass"):
            want = np.stack([cpu.backend.world_model(i).__getattribute__(name) for i in range(3)])
            got = warp.backend.model_param(name)
            assert np.allclose(got, want, rtol=1e-6), name  # the same randomized models
        for k in range(50):
            cpu.step(_targets(cpu, k))
            warp.step(_targets(warp, k))
            if k == 0:
                err1 = _errors(cpu, warp)
                print("after 1 policy step:", err1)
                for key, bound in BOUND_1.items():
                    assert err1[key] < bound, (key, err1[key])
        err50 = _errors(cpu, warp)
        print("after 50 policy steps:", err50)
        for key, bound in BOUND_50.items():
            assert err50[key] < bound, (key, err50[key])
        assert np.array_equal(cpu.foot_contact, warp.foot_contact)
    finally:
        cpu.close()
        warp.close()


def test_shuttle_flight_and_racket_hit_give_the_same_events():
    """World 0: a free flight across the court; world 1: a shuttle 8 cm in front of the racket's
    forehand face, flying at it at 5 m/s (a hit ~14 ms later)."""
    cpu, warp = _pair(2, reset_joint_noise_rad=0.0)
    try:
        for w in (cpu, warp):
            w.step(np.tile(w.home_q_rad, (2, 1)))
        quat = cpu.racket_quat_wxyz[1]
        import mujoco

        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, quat)
        normal = rot.reshape(3, 3)[:, 2]
        p0 = np.stack([[4.0, 0.0, 1.5], cpu.racket_pos_m[1] + 0.08 * normal])
        v0 = np.stack([[-3.0, 0.0, 9.0], -5.0 * normal])
        hits = {}
        for name, w in (("cpu", cpu), ("warp", warp)):
            w.shuttle.launch(np.arange(2), p0, v0, np.array([0.2, 0.0]))
            record = []
            for _ in range(5):
                w.step(np.tile(w.home_q_rad, (2, 1)))
                ev = w.events
                record.append((ev.hit.copy(), ev.hit_time_s.copy(), ev.hit_p_m.copy(),
                               ev.hit_exit_v_mps.copy(), w.shuttle_pos_m.copy()))  # fmt: skip
            hits[name] = record
        n_hits, dt = 0, cpu.dt_s
        for (h_c, t_c, p_c, v_c, s_c), (h_w, t_w, p_w, v_w, s_w) in zip(hits["cpu"], hits["warp"]):
            assert np.array_equal(h_c, h_w)
            n_hits += int(h_c.sum())
            if h_c.any():
                # The contact time within the step comes from the racket's pose and the exit
                # velocity from its velocity (float32 on the warp side): measured 2.2e-6 s,
                # 1.1e-5 m and 1.6e-3 m/s apart (of 5 m/s in, ~2.5 m/s out).
                err = (np.abs(t_c[h_c] - t_w[h_w]).max(), np.abs(p_c[h_c] - p_w[h_w]).max(),
                       np.abs(v_c[h_c] - v_w[h_w]).max())  # fmt: skip
                print("hit time / point / exit velocity differences:", err)
                assert np.array_equal(np.floor(t_c[h_c] / dt), np.floor(t_w[h_w] / dt))
                assert err[0] < 2e-5 and err[1] < 1e-4 and err[2] < 2e-2
            assert np.abs(s_c[0] - s_w[0]).max() == 0.0  # free flight: the same host law
        assert n_hits == 1  # world 1 only
    finally:
        cpu.close()
        warp.close()


def test_world_i_does_not_depend_on_the_number_of_worlds():
    one = BatchedWorlds(num_worlds=1, seed=3, env_cfg=_env_cfg(), backend="warp", device="cpu")
    three = BatchedWorlds(num_worlds=3, seed=3, env_cfg=_env_cfg(), backend="warp", device="cpu")
    try:
        assert np.array_equal(one.qpos[0], three.qpos[0])
        for k in range(5):
            t3 = _targets(three, k)
            t3[1:] += 0.3  # the other worlds do something else
            one.step(t3[:1])
            three.step(t3)
        diff = float(np.abs(one.qpos[0] - three.qpos[0]).max())
        # Not bit-identical (measured 7.1e-8): batched reductions over the worlds' contacts
        # round differently in float32; the bound is a few float32 spacings of the state.
        print("world 0, 1 vs 3 worlds, after 5 policy steps:", diff)
        assert diff < 1e-6
    finally:
        one.close()
        three.close()
