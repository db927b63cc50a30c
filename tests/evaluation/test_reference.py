"""The JFID reference set: the committed clips by default, Stage 1 rollouts when given."""

from __future__ import annotations

import numpy as np
import pytest

from training.evaluation.reference import ROLLOUTS_SUBDIR, load_reference


def test_default_is_the_committed_clips():
    ref = load_reference()
    d = ref.describe()
    assert d["kind"] == "reference_clips" and d["files"] >= 1 and d["windows"] > 100


def test_stage1_rollouts_are_used_when_given(tmp_path):
    run = tmp_path / "stage1"
    (run / ROLLOUTS_SUBDIR).mkdir(parents=True)
    rng = np.random.default_rng(0)
    for i in range(2):
        q = rng.normal(scale=0.1, size=(40, 29))
        np.savez(run / ROLLOUTS_SUBDIR / f"r{i}.npz", joint_pos_rad=q,
                 joint_vel_radps=np.gradient(q, 0.02, axis=0), fps=50.0)  # fmt: skip
    ref = load_reference(run)
    assert ref.kind == "stage1_positive_rollouts" and ref.files == 2
    assert ref.stats.n == 2 * (40 - 25 + 1)
    np.savez(run / ROLLOUTS_SUBDIR / "bad.npz", joint_pos_rad=np.zeros((40, 29)), fps=100.0)
    with pytest.raises(ValueError, match="50.0 Hz"):
        load_reference(run)
    with pytest.raises(FileNotFoundError):
        load_reference(tmp_path / "empty")
