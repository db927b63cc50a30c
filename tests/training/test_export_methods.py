"""Every training method's export runs in the Drake rally: Stage 1 (the low level alone, z held
at 0), Stage 2 (planner + low level), Stage 3 (style planner + low level), the direct-PPO and AMP
baselines (joint policy). Each is trained 1 iteration on the smallest settings with the
``training.train`` command, exported with ``training.export``'s entry, and run for one serve;
a corrupted or mismatched export is refused with a message naming what differs."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import yaml

from hb_drake.config import load_config
from hb_drake.policies.checkpoint import (
    CheckpointError, CheckpointMismatch, load_policy_checkpoint, save_policy_checkpoint,
)  # fmt: skip

pytestmark = pytest.mark.slow  # five 1-iteration trainings and five 1-serve rallies

SMALL = {"training": {
    "stage1": {"task": {"clips": ["forehand_clear"]},
               "networks": {"encoder_hidden_dims": [16, 16], "policy_hidden_dims": [16, 16],
                            "critic_hidden_dims": [16, 16]},
               "ppo": {"num_steps_per_env": 4, "num_learning_epochs": 1, "num_mini_batches": 1},
               "training": {"num_envs": 2, "save_interval": 1, "env_threads": 1}},
    "stage2": {"networks": {"planner_hidden_dims": [16], "critic_hidden_dims": [16]},
               "ppo": {"num_steps_per_env": 4, "num_learning_epochs": 1, "num_mini_batches": 1},
               "training": {"num_envs": 2, "save_interval": 1, "env_threads": 1}},
    "stage3": {"style": {"hidden_dims": [16], "batch_size": 16, "buffer_size": 64},
               "amp": {"hidden_dims": [16], "batch_size": 16, "buffer_size": 64}},
}}  # fmt: skip
# kind of every file each method's export holds
EXPECTED_FILES = {
    "stage1": {"low_level": "low_level", "skill_encoder": "skill_encoder"},
    "planner": {"planner": "planner", "low_level": "low_level"},
    "style": {"planner": "planner", "low_level": "low_level"},
    "direct-ppo": {"joint_policy": "joint_policy"},
    "amp": {"joint_policy": "joint_policy"},
}  # fmt: skip
RALLY = {"serve": {"interval_range_s": [0.3, 0.3]}, "rally": {"tail_s": 0.2}}


@pytest.fixture(scope="module")
def exports(tmp_path_factory):
    """method -> export directory, each trained 1 iteration and exported by training.export."""
    from training.export import main as export_main
    from training.train import main as train_main

    root = tmp_path_factory.mktemp("methods")
    cfg = root / "small.yaml"
    cfg.write_text(yaml.safe_dump(SMALL))
    common = ["--config", str(cfg), "--iterations", "1"]
    pos = root / "positives.npz"
    np.savez(pos, x=np.random.default_rng(0).standard_normal((64, 75)).astype(np.float32))
    runs = {
        "stage1": ["--stage", "1"],
        "planner": ["--stage", "2", "--low-level", str(root / "stage1" / "export")],
        "style": ["--stage", "3", "--init", str(root / "planner"), "--positives", str(pos)],
        "direct-ppo": ["--stage", "2", "--method", "direct-ppo"],
        "amp": ["--stage", "2", "--method", "amp"],
    }  # fmt: skip
    out = {}
    for method, args in runs.items():
        run = root / method
        assert train_main([*args, *common, "--out", str(run)]) == 0, method
        assert export_main([str(run), "--out", str(run / "export")]) == 0, method
        out[method] = run / "export"
    return out


@pytest.mark.parametrize("method", list(EXPECTED_FILES))
def test_every_method_exports_and_runs_a_rally(method, exports, tmp_path):
    from hb_drake.diagrams.rally_log import load_rally_log
    from hb_drake.diagrams.rally_run import run_rally

    policy = exports[method]
    for name, kind in EXPECTED_FILES[method].items():
        ck = load_policy_checkpoint(policy / f"{name}.npz")
        assert ck.kind == kind, (method, name)
    if method in ("direct-ppo", "amp"):  # the export records the method that trained it
        assert load_policy_checkpoint(policy / "joint_policy.npz").method == method
    if method == "stage1":
        assert load_policy_checkpoint(policy / "low_level.npz").method == "stage1"
    res = run_rally(load_config(overrides=RALLY), serves=1, policy=str(policy),
                    out_dir=tmp_path / "rally", progress=False, render=False)  # fmt: skip
    s = res.summary
    assert s["serves_launched"] == 1 and s["complete"] and s["sim_time_s"] > 0.4
    assert s["policy"].startswith(str(policy))
    if method == "stage1":
        assert "z held at 0" in s["policy"]
    # the learned policy commanded the joints: its targets move with the observation
    log = load_rally_log(res.log_path)
    assert np.ptp(log["joint_targets"], axis=0).max() > 1e-4


def test_corrupted_or_mismatched_exports_are_refused(exports, tmp_path, capsys):
    from hb_drake.diagrams.rally import main as rally_main
    from hb_drake.diagrams.rally_build import build_rally_diagram

    cfg = load_config()
    # a truncated joint policy: not a checkpoint any more
    bad = tmp_path / "truncated"
    shutil.copytree(exports["direct-ppo"], bad)
    data = (bad / "joint_policy.npz").read_bytes()
    (bad / "joint_policy.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="joint_policy.npz: not an hb_drake policy "
                                              "checkpoint"):
        build_rally_diagram(cfg, str(bad))
    # a joint policy where the stack's low level belongs: the kind that differs is named
    swapped = tmp_path / "swapped"
    shutil.copytree(exports["stage1"], swapped)
    shutil.copyfile(exports["amp"] / "joint_policy.npz", swapped / "low_level.npz")
    with pytest.raises(CheckpointMismatch,
                       match="kind: checkpoint is 'joint_policy', runtime needs 'low_level'"):
        build_rally_diagram(cfg, str(swapped))
    # a planner next to a low level other than the one it was trained over
    other = tmp_path / "other_low_level"
    shutil.copytree(exports["planner"], other)
    low = load_policy_checkpoint(other / "low_level.npz")
    save_policy_checkpoint(
        other / "low_level.npz", kind="low_level", method=low.method,
        network={"arch": low.arch.as_dict(),
                 "state_dict": {k: 1.01 * v for k, v in low.params.items()}},
        obs_names=low.obs_names, obs_mean=low.obs_mean, obs_std=low.obs_std,
        action_scale=low.action_scale, action_offset=low.action_offset,
        joint_names=low.joint_names, policy_rate_hz=low.policy_rate_hz,
        physics_rate_hz=low.physics_rate_hz, latent_dim=low.latent_dim)  # fmt: skip
    with pytest.raises(CheckpointMismatch, match="low level: the planner was trained over a low "
                                                 "level with SHA-256"):
        build_rally_diagram(cfg, str(other))
    # a policy directory with both a stack and a joint policy is ambiguous
    both = tmp_path / "both"
    shutil.copytree(exports["planner"], both)
    shutil.copyfile(exports["amp"] / "joint_policy.npz", both / "joint_policy.npz")
    assert rally_main(["--policy", str(both), "--serves", "1", "--no-replay",
                       "--out", str(tmp_path / "r")]) == 2  # fmt: skip
    assert "both low_level.npz and joint_policy.npz" in capsys.readouterr().err
    # the runtime's rate differs from the one the export was trained at
    fast = load_config(overrides={"sim": {"policy_rate_hz": 100.0}})
    with pytest.raises(CheckpointMismatch, match=r"policy_rate_hz: checkpoint 50.0 Hz, runtime "
                                                 r"100.0 Hz"):
        build_rally_diagram(fast, str(exports["direct-ppo"]))


@pytest.mark.parametrize("engine", ["drake", "mujoco"])
@pytest.mark.parametrize("method", ["planner", "direct-ppo"])
def test_the_evaluator_runs_every_method_in_both_engines(method, engine, exports, tmp_path):
    """The evaluator's player diagram builds each method's systems (a planner + low level, a
    joint policy) and judges its serves in either engine."""
    from training.evaluate import evaluate

    doc = evaluate(player=str(exports[method]), engine=engine, serves=1, seed=0,
                   out=tmp_path / "eval", block_serves=1, progress=False)  # fmt: skip
    assert doc["complete"] and doc["serves_planned"] == 1
    rows = (tmp_path / "eval" / "serves.csv").read_text().splitlines()
    assert len(rows) == 2  # the header and the one serve
