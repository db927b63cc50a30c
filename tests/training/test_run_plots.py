"""``training.run_plots``: per-run and combined reward-curve PNGs and the summary table from
runs' rewards.csv / config.yaml (synthetic logs, hand-computed figures)."""

from __future__ import annotations

import csv

import numpy as np
import pytest
import yaml

from training import run_plots


def _fake_run(path, style: bool, n: int = 6):
    path.mkdir()
    (path / "config.yaml").write_text(yaml.safe_dump({"training": {"num_envs": 16}}))
    keys = ["iteration", "collect_time_s", "learn_time_s", "mean_episode_reward"]
    if style:
        keys += ["Style/mean_r_task", "Style/mean_r_style", "Style/accuracy_positive",
                 "Style/accuracy_planner"]  # fmt: skip
    with open(path / "rewards.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for i in range(n):
            row = {"iteration": i, "collect_time_s": 0.5, "learn_time_s": 0.25,
                   "mean_episode_reward": "" if i == 0 else 2.0 * i}  # fmt: skip
            if style:
                row.update({"Style/mean_r_task": 0.1 * i, "Style/mean_r_style": 0.7 - 0.05 * i,
                            "Style/accuracy_positive": 0.5, "Style/accuracy_planner": 0.9})
            w.writerow(row)


def test_curves_and_table(tmp_path, capsys):
    _fake_run(tmp_path / "s2", style=False)
    _fake_run(tmp_path / "s3", style=True)
    out = tmp_path / "png"
    assert run_plots.main([str(tmp_path / "s2"), f"{tmp_path / 's3'}=stage3", "--out",
                           str(out)]) == 0  # fmt: skip
    for name in ("s2.png", "stage3.png", "all_runs.png"):
        assert (out / name).stat().st_size > 5_000
    table = capsys.readouterr().out
    # 6 iterations of 0.75 s: 4.5 s; final reward 2 x 5; style figures of the last row
    assert "| s2 | 6 | 16 | 4.5 | 10.00 | - | - |" in table
    assert "| stage3 | 6 | 16 | 4.5 | 10.00 | 0.500 / 0.450 | 0.50 / 0.90 |" in table
    run = run_plots.read_run(tmp_path / "s3")
    assert np.allclose(run.wall_s, 0.75 * np.arange(1, 7))


def test_missing_log_is_refused(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert run_plots.main([str(tmp_path / "empty"), "--out", str(tmp_path / "o")]) == 2
    assert "no rewards.csv" in capsys.readouterr().err
    with pytest.raises(FileNotFoundError):
        run_plots.read_run(tmp_path / "nowhere")
