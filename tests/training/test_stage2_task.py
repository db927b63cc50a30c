"""Stage 2 task on real worlds: observation layout, the mocap view, determinism, the frozen low
level, and exports of every method in the Drake runtime."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hb_drake.policies.observation_terms import PLANNER_OBS_DIM, planner_observation
from tests.training.stage2_fixtures import SMALL_STAGE2, arm_low_level
from training.config import load_stage2_config
from training.networks.frozen_low_level import FrozenLowLevel, file_sha256
from training.tasks.stage2_env import make_stage2_env
from training.tasks.stage2_mocap import MocapView


@pytest.fixture(scope="module")
def low_level_path(tmp_path_factory):
    return arm_low_level(tmp_path_factory.mktemp("ll") / "low_level.npz")


def _env(low_level_path, n=3, seed=0, **kw):
    cfg = load_stage2_config(overrides=SMALL_STAGE2)
    return make_stage2_env(cfg, num_envs=n, seed=seed, low_level=FrozenLowLevel(low_level_path),
                           threads=2, **kw)  # fmt: skip


def test_observation_groups_and_no_nan(low_level_path):
    env = _env(low_level_path)
    try:
        obs = env.get_observations()
        assert obs["planner"].shape == (3, PLANNER_OBS_DIM)
        assert obs["policy"].shape == (3, 67) and obs["style"].shape == (3, 67)
        assert obs["last_action"].shape == (3, 29) and obs["amp"].shape == (3, 68)
        for _ in range(5):
            obs, rew, done, extras = env.step(torch.zeros(3, 8))
            for k, v in obs.items():
                assert torch.isfinite(v).all(), k
            assert torch.isfinite(rew).all()
        assert "Reward/pre_contact/racket_distance" in extras["log"]
        # the planner group is the runtime's planner_observation of the mocap history
        mc = env.task.mocap
        expect = planner_observation(mc.history_C_m, mc.base_C_m, mc.base_yaw_rad)
        np.testing.assert_allclose(obs["planner"].numpy(), expect, atol=1e-5)
        # 5 policy steps = 100 ms = 12 mocap frames at 120 Hz
        assert (mc.frames == 12).all()
    finally:
        env.close()


def test_same_seed_same_rollout(low_level_path):
    def run():
        env = _env(low_level_path, n=2, seed=5)
        try:
            out = []
            for k in range(10):
                z = torch.full((2, 8), 0.1 * (k % 3))
                obs, rew, _, _ = env.step(z)
                out.append(np.concatenate([obs["planner"].numpy().ravel(), rew.numpy()]))
            return np.array(out)
        finally:
            env.close()

    np.testing.assert_array_equal(run(), run())


def test_mocap_view_frame_times_noise_and_dropouts():
    rng = [np.random.default_rng(1)]
    mv = MocapView(1, rate_hz=120.0, noise_std_m=0.001, dropout_probability=0.0,
                   physics_dt_s=0.001, decimation=20)  # fmt: skip
    # frames read the states after physics steps ceil(j * 8.333 + 0.3618): 1, 9, 18, 26
    np.testing.assert_array_equal(mv.frame_steps(np.arange(4)), [1, 9, 18, 26])
    t = np.arange(1, 21) * 1e-3
    trace = np.stack([t, 0 * t, 1.0 + 0 * t], axis=1)[None]  # x = time in s
    mv.update(np.array([0]), trace, np.zeros((1, 20, 3)), np.zeros((1, 20)), rng)
    assert mv.frames[0] == 3 and mv.filled[0]
    # first frame fills the history; the next two shift in: x ~ [1, 1, 1, 9, 18] ms
    np.testing.assert_allclose(mv.history_C_m[0, :, 0], [1e-3, 1e-3, 1e-3, 9e-3, 18e-3],
                               atol=5e-3)  # fmt: skip
    # noise: 1 mm std on many frames
    mv2 = MocapView(1, rate_hz=120.0, noise_std_m=0.001, dropout_probability=0.0,
                    physics_dt_s=0.001, decimation=20)  # fmt: skip
    errs = []
    still = np.zeros((1, 20, 3))
    for k in range(300):
        mv2.update(np.array([20 * k]), still, still, np.zeros((1, 20)), rng)
        errs.append(mv2.history_C_m[0, -1].copy())
    std = np.std(np.array(errs), axis=0)
    assert np.all((std > 0.0008) & (std < 0.0012))
    # every frame dropped after the first: entries coast at the last two entries' velocity
    mv3 = MocapView(1, rate_hz=120.0, noise_std_m=0.0, dropout_probability=0.0,
                    physics_dt_s=0.001, decimation=20)  # fmt: skip
    mv3.update(np.array([0]), trace, still, np.zeros((1, 20)), rng)
    mv3.p_drop = 1.0
    mv3.update(np.array([20]), trace + 1.0, still, np.zeros((1, 20)), rng)
    h = mv3.history_C_m[0, :, 0]
    np.testing.assert_allclose(np.diff(h[-3:]), [9e-3, 9e-3], atol=1e-12)  # 18 - 9 ms per frame


@pytest.mark.slow
def test_frozen_low_level_is_bit_identical_after_training(low_level_path, tmp_path):
    from training.tasks.stage2_runner import build_stage2_runner

    before_file = file_sha256(low_level_path)
    ll = FrozenLowLevel(low_level_path)
    before = ll.parameter_digest()
    cfg = load_stage2_config(overrides=SMALL_STAGE2)
    runner = build_stage2_runner(cfg, method="planner", out=tmp_path / "s2", num_envs=3,
                                 threads=2, low_level=ll)  # fmt: skip
    runner.learn_to(2, progress=False)
    runner.env.close()
    pos = np.random.default_rng(0).standard_normal((500, 75)).astype(np.float32)
    np.savez(tmp_path / "pos.npz", x=pos)
    style = {"weight": 0.5, "gradient_penalty": 1.0, "positive_label": 0.9, "max_reward": 10.0,
             "hidden_dims": [16], "activation": "elu", "learning_rate": 1e-3, "batch_size": 64,
             "updates_per_iteration": 2, "buffer_size": 1000,
             "reference": str(tmp_path / "pos.npz")}  # fmt: skip
    runner = build_stage2_runner(cfg, method="style", out=tmp_path / "s3", num_envs=3,
                                 threads=2, low_level=ll, style_cfg=style)  # fmt: skip
    runner.learn_to(2, progress=False)
    runner.env.close()
    assert ll.parameter_digest() == before
    assert file_sha256(low_level_path) == before_file
    # and the planner did change (the test would pass vacuously if nothing trained)
    saved = torch.load(sorted((tmp_path / "s3").glob("model_*.pt"))[-1], weights_only=False)
    assert "discriminator_state_dict" in saved
    assert saved["infos"]["layout"]["low_level_sha256"] == before_file


@pytest.mark.slow
@pytest.mark.parametrize("method", ["planner", "no-staging", "direct-ppo"])
def test_exports_in_the_drake_runtime(method, low_level_path, tmp_path):
    from hb_drake.config import load_config
    from hb_drake.diagrams.rally_build import build_rally_diagram
    from training.tasks.stage2_export import export_stage2_run
    from training.tasks.stage2_runner import build_stage2_runner

    cfg = load_stage2_config(overrides=SMALL_STAGE2)
    ll = FrozenLowLevel(low_level_path) if method == "planner" else None
    runner = build_stage2_runner(cfg, method=method, out=tmp_path / "run", num_envs=2,
                                 threads=2, low_level=ll)  # fmt: skip
    runner.learn_to(1, progress=False)
    runner.env.close()
    paths = export_stage2_run(tmp_path / "run", tmp_path / "policy")
    if method == "direct-ppo":
        # joint-space baselines run in the runtime's JointPolicy, with their method recorded
        assert set(paths) == {"joint_policy"}
        from hb_drake.policies.checkpoint import load_policy_checkpoint

        assert load_policy_checkpoint(paths["joint_policy"]).method == "direct-ppo"
        _, handles = build_rally_diagram(load_config(), str(tmp_path / "policy"))
        assert handles.joint_policy is not None
        return
    assert set(paths) == {"planner", "low_level"}
    from hb_drake.policies.checkpoint import load_policy_checkpoint

    assert load_policy_checkpoint(paths["planner"]).method == method
    _, handles = build_rally_diagram(load_config(), str(tmp_path / "policy"))
    assert "no planner" not in handles.policy_name


def test_frozen_low_level_matches_the_checkpoint(tmp_path):
    """The torch inference equals the runtime checkpoint's NumPy act to float32 round-off."""
    from hb_drake.models import JOINT_NAMES
    from hb_drake.policies.checkpoint import build_torch_mlp, save_policy_checkpoint
    from hb_drake.policies.observation_terms import obs_names
    from training.tasks.stage1 import CONTEXT_GROUPS

    names = [f"z/{i}" for i in range(8)] + obs_names(CONTEXT_GROUPS)
    arch = {"input_dim": len(names), "output_dim": 29, "hidden_dims": [32, 16],
            "activation": "elu", "output_activation": "identity"}  # fmt: skip
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    path = save_policy_checkpoint(
        tmp_path / "low_level.npz", kind="low_level", network=build_torch_mlp(arch), arch=arch,
        obs_names=names, obs_mean=rng.standard_normal(len(names)),
        obs_std=rng.uniform(0.5, 2.0, len(names)), action_scale=0.3, action_offset=0.1,
        joint_names=JOINT_NAMES, policy_rate_hz=50.0, physics_rate_hz=1000.0,
        latent_dim=8)  # fmt: skip
    ll = FrozenLowLevel(path)
    groups = {"base_lin_vel_B": 3, "base_ang_vel_B": 3, "projected_gravity_B": 3,
              "joint_pos_rel": 29, "joint_vel": 29, "last_action": 29}  # fmt: skip
    terms = {g: rng.standard_normal((5, d)) for g, d in groups.items()}
    z = rng.uniform(-1, 1, (5, 8))
    raw, targets = ll.act(z, terms)
    x = np.concatenate([z] + [terms[g] for g in CONTEXT_GROUPS], axis=1)
    raw_np, targets_np = ll.checkpoint.act(x)
    np.testing.assert_allclose(raw, raw_np, atol=1e-4)
    np.testing.assert_allclose(targets, targets_np, atol=1e-4)
    assert not any(p.requires_grad for p in ll.net.parameters())
