"""``training.train`` for stages 2 and 3: bad combinations are refused with a clear error, a
tiny Stage 2 run and its Stage 3 continuation write checkpoints, curves and an export."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from tests.training.stage2_fixtures import arm_low_level
from training.train import main


@pytest.mark.parametrize("argv, message", [
    (["--stage", "3"], "--init"),
    (["--stage", "2", "--ablation", "no-augmentation"], "stage 1 run"),
    (["--stage", "1", "--method", "amp"], "--stage 2"),
    (["--stage", "1", "--low-level", "x"], "stage 2/3 options"),
])  # fmt: skip
def test_refusals(argv, message, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path / "r")]) == 2
    assert message in capsys.readouterr().err


def test_stage2_needs_a_low_level(tmp_path, capsys):
    assert main(["--stage", "2", "--out", str(tmp_path / "r")]) == 2
    assert "no low-level policy given" in capsys.readouterr().err
    assert main(["--stage", "2", "--low-level", str(tmp_path), "--out", str(tmp_path / "r")]) == 2
    assert "not a low_level.npz" in capsys.readouterr().err


@pytest.mark.slow
def test_stage2_then_stage3_from_the_cli(tmp_path):
    from training.tasks.stage2_export import export_stage2_run

    arm_low_level(tmp_path / "ll" / "low_level.npz")
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(yaml.safe_dump({"training": {
        "stage2": {"networks": {"planner_hidden_dims": [16], "critic_hidden_dims": [16]},
                   "ppo": {"num_steps_per_env": 4, "num_mini_batches": 1}},
        "stage3": {"style": {"hidden_dims": [16], "batch_size": 32, "buffer_size": 256}}}}))
    common = ["--config", str(cfg), "--num-envs", "2", "--threads", "2"]
    s2 = tmp_path / "s2"
    assert main(["--stage", "2", "--low-level", str(tmp_path / "ll"), "--iterations", "2",
                 "--out", str(s2), *common]) == 0  # fmt: skip
    assert (s2 / "rewards.png").is_file() and len(list(s2.glob("model_*.pt"))) == 2
    assert main(["--stage", "2", "--low-level", str(tmp_path / "ll"), "--iterations", "2",
                 "--out", str(s2), *common]) == 2  # existing checkpoints need --resume
    pos = tmp_path / "pos.npz"
    np.savez(pos, x=np.random.default_rng(0).standard_normal((100, 75)).astype(np.float32))
    s3 = tmp_path / "s3"
    assert main(["--stage", "3", "--init", str(s2), "--positives", str(pos), "--iterations", "2",
                 "--out", str(s3), *common]) == 0  # fmt: skip
    header = (s3 / "rewards.csv").read_text().splitlines()[0]
    for key in ("Style/accuracy_positive", "Style/accuracy_planner", "Style/mean_r_style",
                "Style/mean_r_task", "loss/disc", "loss/disc_gp"):
        assert key in header
    assert main(["--stage", "3", "--init", str(s2), "--positives", str(pos), "--iterations", "3",
                 "--out", str(s3), "--resume", *common]) == 0  # fmt: skip
    paths = export_stage2_run(s3, tmp_path / "policy")
    assert set(paths) == {"planner", "low_level"}
