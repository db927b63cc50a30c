"""``training.collect_latents``: (z, s~) pairs from a Stage 1 run, chunked and resumable."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from training.collect_latents import collect, pair_names


@pytest.mark.slow
def test_collect_chunks_resume_and_layout(tmp_path):
    from training.train import main as train_main

    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(yaml.safe_dump({"training": {"stage1": {
        "task": {"clips": ["forehand_clear"]},
        "networks": {"policy_hidden_dims": [32], "critic_hidden_dims": [32],
                     "encoder_hidden_dims": [16, 16]},
        "ppo": {"num_steps_per_env": 4, "num_mini_batches": 1}}}}))
    run = tmp_path / "s1"
    assert train_main(["--stage", "1", "--config", str(cfg), "--num-envs", "2",
                       "--iterations", "1", "--threads", "2", "--out", str(run)]) == 0
    out = tmp_path / "pairs.npz"
    kw = dict(pairs=40, chunk_pairs=16, num_envs=4, seed=3, progress=False, threads=2)
    collect(run, out, **kw)
    with np.load(out) as f:
        x, names = f["x"], list(f["names"])
    assert x.shape == (40, 8 + 67) and names == pair_names()
    assert np.all(np.abs(x[:, :8]) <= 1.0) and np.isfinite(x).all()  # z = tanh(encoder)
    parts = sorted((tmp_path / "pairs.npz.parts").glob("chunk_*.npz"))
    assert [np.load(p)["x"].shape[0] for p in parts] == [16, 16, 8]
    # a rerun with every chunk present rebuilds the same file without rolling out
    out.unlink()
    collect(run, out, **kw)
    np.testing.assert_array_equal(np.load(out)["x"], x)
    # an interrupted run (last chunk missing) redoes only that chunk
    parts[-1].unlink()
    collect(run, out, **kw)
    y = np.load(out)["x"]
    np.testing.assert_array_equal(y[:32], x[:32])
    assert y.shape == x.shape
