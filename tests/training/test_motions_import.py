"""``python -m training.motions import``: a generated GMR file becomes a project clip, files that
do not fit the robot are refused with what is wrong, ``show`` plots a GMR file, and Stage 1
trains on an imported dataset through ``--config``."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from hb_drake.models.robot_table import JOINT_NAMES, robot_table
from tests.training.test_motions_gmr import _write
from training.motions.__main__ import main
from training.motions.clip import load_clip


def test_import_writes_a_clip(tmp_path, capsys):
    src = _write(tmp_path / "smash.pkl")
    assert main(["import", str(src), "--label", "jump_smash", "--hit-times", "0.5", "1.5",
                 "--out", str(tmp_path / "ds")]) == 0  # fmt: skip
    clip = load_clip(tmp_path / "ds" / "smash.npz")
    assert clip.label == "jump_smash" and clip.fps == 50.0 and clip.hit_frames == (25, 75)
    assert clip.joint_names == JOINT_NAMES
    assert "101 frames" in capsys.readouterr().out


def test_import_refusals_say_what_is_wrong(tmp_path, capsys):
    out = ["--label", "forehand", "--out", str(tmp_path / "ds")]
    missing = list(JOINT_NAMES[:-1])
    p = _write(tmp_path / "m.pkl", names=missing, columns=lambda q: q[:, :-1])
    assert main(["import", str(p), *out]) == 1
    assert JOINT_NAMES[-1] in capsys.readouterr().err
    extra = list(JOINT_NAMES) + ["left_hand_thumb_0_joint"]
    p = _write(tmp_path / "e.pkl", names=extra,
               columns=lambda q: np.concatenate([q, np.zeros((len(q), 1))], axis=1))
    assert main(["import", str(p), *out]) == 1
    assert "left_hand_thumb_0_joint" in capsys.readouterr().err
    assert main(["import", str(p), *out, "--ignore-extra"]) == 0
    capsys.readouterr()
    p = _write(tmp_path / "f.pkl", fps=0.0)
    assert main(["import", str(p), *out]) == 1
    assert "fps" in capsys.readouterr().err
    hi = robot_table().joint_upper_rad()
    k = JOINT_NAMES.index("left_knee_joint")
    p = _write(tmp_path / "l.pkl", columns=lambda q: np.where(np.arange(29) == k, hi[k] + 0.3, q))
    assert main(["import", str(p), *out]) == 1
    assert "left_knee_joint" in capsys.readouterr().err


def test_show_accepts_a_gmr_file(tmp_path):
    png = tmp_path / "g.png"
    assert main(["show", str(_write(tmp_path / "g.pkl")), "--out", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_stage1_trains_on_an_imported_dataset(tmp_path):
    from training.train import main as train_main

    ds = tmp_path / "ds"
    assert main(["import", str(_write(tmp_path / "fh.pkl")), "--label", "forehand",
                 "--hit-times", "1.0", "--out", str(ds)]) == 0  # fmt: skip
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(yaml.safe_dump({"training": {"stage1": {
        "task": {"dataset_dir": str(ds)},
        "networks": {"policy_hidden_dims": [32], "critic_hidden_dims": [32],
                     "encoder_hidden_dims": [16, 16]},
        "ppo": {"num_steps_per_env": 4, "num_mini_batches": 1}}}}))
    out = tmp_path / "run"
    assert train_main(["--stage", "1", "--config", str(cfg), "--num-envs", "2",
                       "--iterations", "1", "--threads", "2", "--out", str(out)]) == 0
    saved = yaml.safe_load((out / "config.yaml").read_text())
    assert saved["task"]["dataset_dir"] == str(ds)
    assert list(out.glob("model_*.pt"))
