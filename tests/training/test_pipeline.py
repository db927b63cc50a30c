"""``training.pipeline``: every step of a micro preset runs once, writes the runtime's policy
directory (the Drake rally builds with it), and a rerun skips every finished step."""

from __future__ import annotations

import json
import time

import pytest
import yaml

from training import pipeline
from training.config import load_stage2_config, load_stage3_config

MICRO = {"device": "cpu", "env": {"first_serve_delay_range_s": [0.1, 0.2]},
         "stage1": {"task": {"clips": ["forehand_clear"]},
                    "networks": {"policy_hidden_dims": [16], "critic_hidden_dims": [16],
                                 "encoder_hidden_dims": [16, 16]},
                    "ppo": {"num_steps_per_env": 4, "num_mini_batches": 1},
                    "training": {"num_envs": 2, "iterations": 1, "save_interval": 1,
                                 "env_threads": 2}},
         "stage2": {"networks": {"planner_hidden_dims": [16], "critic_hidden_dims": [16]},
                    "ppo": {"num_steps_per_env": 4, "num_mini_batches": 1},
                    "training": {"num_envs": 2, "iterations": 1, "save_interval": 1,
                                 "env_threads": 2}},
         "collect": {"pairs": 32, "chunk_pairs": 16, "num_envs": 4},
         "stage3": {"style": {"hidden_dims": [16], "batch_size": 16, "buffer_size": 64},
                    "training": {"num_envs": 2, "iterations": 1, "save_interval": 1,
                                 "env_threads": 2}}}  # fmt: skip


@pytest.mark.slow
def test_micro_pipeline_runs_every_step_then_skips(tmp_path, monkeypatch):
    presets = tmp_path / "pipeline.yaml"
    presets.write_text(yaml.safe_dump({"cpu-smoke": MICRO}))
    monkeypatch.setattr(pipeline, "PRESETS_PATH", presets)
    out = tmp_path / "run"
    timings = pipeline.run_pipeline("cpu-smoke", out, progress=False)
    assert list(timings) == list(pipeline.STEPS)
    for step in pipeline.STEPS:
        assert (out / f"{step}.done").is_file()
    assert (out / "policy" / "planner.npz").is_file()
    assert (out / "policy" / "low_level.npz").is_file()
    assert (out / "stage3" / "rewards.png").is_file()
    # configs/all.yaml: every stage's section in one file (the baselines' and ablations' --config)
    both = out / "configs" / "all.yaml"
    assert load_stage2_config(both).training.num_envs == 2
    assert load_stage3_config(both).style.hidden_dims == (16,)
    t0 = time.perf_counter()
    again = pipeline.run_pipeline("cpu-smoke", out, progress=False)
    assert time.perf_counter() - t0 < 5.0  # nothing reran
    assert again == json.loads((out / "timings.json").read_text())


def test_unknown_preset_is_refused():
    with pytest.raises(ValueError, match="unknown preset"):
        pipeline.load_preset("gpu-huge")
