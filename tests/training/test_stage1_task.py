"""Stage 1 task on the real env: reference playback, observations, hit windows, resets,
terminations, action mapping."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from hb_drake.models import robot_table
from hb_drake.policies.observation_terms import obs_names
from training.augmentation import POSITION_HALF_RANGE_M
from training.config import load_stage1_config
from training.env import load_env_config
from training.tasks.stage1 import (
    CONTEXT_GROUPS,
    action_offset_rad,
    action_scale_rad,
    select_clips,
)
from training.tasks.stage1_env import make_stage1_env

sys.path.insert(0, str(Path(__file__).parent))
from stage1_fixtures import swing_clip  # noqa: E402

HITS = (30, 60)


@pytest.fixture(scope="module")
def cfg():
    return load_stage1_config(overrides={"task": {"random_start_phase": False}})


@pytest.fixture(scope="module")
def env(cfg):
    from training.env.mj_model import EnvModel
    from hb_drake.config import load_config

    em = EnvModel(load_config(), load_env_config().tracked_bodies,
                  ("left_ankle_roll_link", "right_ankle_roll_link"))  # fmt: skip
    clip = swing_clip(em, num_frames=100, hit_frames=HITS, hit_face=("+z", "-z"))
    e = make_stage1_env(cfg, num_envs=3, seed=0, threads=1, clips=[clip])
    yield e
    e.close()


def test_shapes_names_and_no_nan_over_steps(env):
    names = env.task.observation_names()
    assert names["policy"] == obs_names(CONTEXT_GROUPS)  # the Drake runtime's vocabulary
    obs = env.get_observations()
    assert obs["skill"].shape == (3, len(names["skill"]))
    assert obs["policy"].shape == (3, len(names["policy"]))
    for _ in range(3):
        obs, rew, dones, extras = env.step(torch.zeros(3, 29))
        for k in ("skill", "policy", "critic"):
            assert torch.isfinite(obs[k]).all()
        assert torch.isfinite(rew).all() and rew.shape == (3,)
    assert any(k.startswith("Reward/track/") for k in extras["log"])
    assert any(k.startswith("Reward/reg/") for k in extras["log"])


def test_reset_state_is_the_reference_frame(env):
    """Right after a reset at frame f the robot *is* the reference: every tracking term is 1
    (reference quantities come from the same sensors as the robot's)."""
    task, w = env.task, env.worlds
    task.reset(w, np.arange(3), w.rngs)
    task.frame[:] = [0, 12, 47]
    w.reset(np.arange(3), task.ref.qpos[0, task.frame], task.ref.qvel[0, task.frame])
    task.actions[:] = task.prev_actions[:] = 0.0
    task.rewards(w)
    for name, value in task.last_raw.items():
        if name.startswith("track/"):
            np.testing.assert_allclose(value, 1.0, atol=1e-9, err_msg=name)
    term, _ = task.terminations(w)
    assert not term.any()


def test_hit_windows_gate_rewards_and_targets_are_resampled_per_window(env):
    task, w = env.task, env.worlds
    task.reset(w, np.arange(3), w.rngs)
    assert np.all(task.target_hit == 0)
    ref_racket = task.ref.body_pos[0, :, task.racket]
    first = task.target_p.copy()
    assert np.all(np.abs(first - ref_racket[HITS[0]]) <= POSITION_HALF_RANGE_M + 1e-12)
    assert np.isclose(task.time_to_hit_s()[0], HITS[0] / 50.0)
    # inside the first window [28, 32]: target terms only; the target stays the same
    task.frame[:] = HITS[0] + 2
    task.observations(w)
    np.testing.assert_array_equal(task.target_p, first)
    assert task.in_hit_window().all()
    _, parts = task.rewards(w)
    assert all(np.all(v == 0.0) for k, v in parts.items() if k.startswith("track/"))
    assert any(np.any(v > 0.0) for k, v in parts.items() if k.startswith("target/"))
    # past it: a fresh draw for the second hit, around the reference racket at t* = 60
    task.frame[:] = HITS[0] + 3
    task.observations(w)
    assert not task.in_hit_window().any()
    assert np.all(task.target_hit == 1)
    assert np.all(np.abs(task.target_p - ref_racket[HITS[1]]) <= POSITION_HALF_RANGE_M + 1e-12)
    np.testing.assert_array_equal(task._target_face_sign(), -1.0)  # second hit: backhand face
    _, parts = task.rewards(w)
    assert all(np.all(v == 0.0) for k, v in parts.items() if k.startswith("target/"))
    # after the last window: no target, time-to-hit saturates
    task.frame[:] = HITS[1] + 3
    task.observations(w)
    assert np.all(task.target_hit == -1)
    horizon = load_stage1_config().task.time_to_hit_horizon_s
    np.testing.assert_allclose(task.time_to_hit_s(), horizon)


def test_terminations_fall_and_clip_end(env):
    task, w = env.task, env.worlds
    task.reset(w, np.arange(3), w.rngs)
    q = task.ref.qpos[0, [0, 0, 0]].copy()
    q[1, 2] = 0.3  # pelvis on the floor
    w.reset(np.arange(3), q, task.ref.qvel[0, [0, 0, 0]])
    task.frame[:] = [0, 0, task.ref.num_frames[0] - 1]
    term, time_out = task.terminations(w)
    np.testing.assert_array_equal(term, [False, True, False])
    np.testing.assert_array_equal(time_out, [False, False, True])


def test_seeded_random_start_phases(cfg):
    from hb_drake.config import load_config
    from training.env.mj_model import EnvModel

    c = load_stage1_config(overrides={"task": {"random_start_phase": True}})
    em = EnvModel(load_config(), load_env_config().tracked_bodies,
                  ("left_ankle_roll_link", "right_ankle_roll_link"))  # fmt: skip
    clips = [swing_clip(em, name="a"), swing_clip(em, num_frames=80, name="b")]
    starts = []
    for seed in (5, 5, 6):
        e = make_stage1_env(c, num_envs=6, seed=seed, threads=1, clips=clips)
        starts.append((e.task.clip.copy(), e.task.frame.copy()))
        e.close()
    np.testing.assert_array_equal(starts[0][0], starts[1][0])
    np.testing.assert_array_equal(starts[0][1], starts[1][1])
    assert not np.array_equal(starts[0][1], starts[2][1])
    assert len(set(starts[0][1])) > 1  # random phases, not all at frame 0


def test_action_to_targets_mjlab_scale_and_offset(env):
    t = robot_table()
    mj = 0.25 * t.effort_limits_Nm() / t.kp_Nm_per_rad()
    np.testing.assert_allclose(action_scale_rad(0.25), mj)
    np.testing.assert_allclose(action_scale_rad(0.25, 0.2), np.maximum(mj, 0.2))
    assert np.min(mj) < 0.2  # the floor matters (5 N m wrists)
    task = env.task
    clip_mean = task.ref.joint_pos[0, :task.ref.num_frames[0]].mean(axis=0)
    np.testing.assert_allclose(task.action_offset, clip_mean)  # stage1.yaml: clip_mean
    np.testing.assert_allclose(action_offset_rad("home", []), t.home_q_rad())
    a = np.linspace(-1, 1, 3 * 29).reshape(3, 29)
    np.testing.assert_allclose(task.action_to_targets(a), clip_mean + task.action_scale * a)
    np.testing.assert_array_equal(task.actions, a)


def test_observation_noise_on_actor_context_only(env):
    task, w = env.task, env.worlds
    noisy = task.observations(w)
    clean = task._context_obs(w)
    d = noisy["policy"] - clean
    names = task.observation_names()["policy"]
    jv = np.array([n.startswith("joint_vel/") for n in names])
    la = np.array([n.startswith("last_action/") for n in names])
    assert 0.3 < d[:, jv].std() < 0.7  # stage1.yaml: joint_vel std 0.5
    np.testing.assert_array_equal(d[:, la], 0.0)  # the policy's own last action is exact
    np.testing.assert_array_equal(noisy["critic"], task._privileged_obs(w))


def test_every_dataset_clip_plays_back_at_its_hit_frame():
    """The committed dataset on the Stage 1 task: each clip's reference at its first hit frame
    is reproduced exactly by a reset (all tracking terms 1), the hit window is open and the
    target terms are finite and positive, a few steps later nothing is NaN."""
    cfg = load_stage1_config()
    n = len(select_clips(cfg))
    e = make_stage1_env(cfg, num_envs=n, seed=0, threads=1)
    task, w = e.task, e.worlds
    task.clip[:] = np.arange(n)
    task.frame[:] = task.ref.hit_frames[:, 0]
    w.reset(np.arange(n), task.ref.qpos[task.clip, task.frame],
            task.ref.qvel[task.clip, task.frame])  # fmt: skip
    task.target_hit[:] = -2
    task.observations(w)
    task.actions[:] = task.prev_actions[:] = 0.0
    task.rewards(w)
    for name, value in task.last_raw.items():
        if name.startswith("track/"):
            np.testing.assert_allclose(value, 1.0, atol=1e-9, err_msg=name)
    assert task.last_raw["in_window"].all()
    for k in ("racket_pos", "racket_vel", "racket_face"):
        v = task.last_raw[f"target/{k}"]
        assert np.all(np.isfinite(v)) and np.all(v > 0.0), k
    for _ in range(3):
        obs, rew, _, _ = e.step(torch.zeros(n, 29))
        assert all(torch.isfinite(obs[g]).all() for g in ("skill", "policy", "critic"))
        assert torch.isfinite(rew).all()
    e.close()
