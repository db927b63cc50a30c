"""Stage 1 on the mujoco_warp backend on Warp's CPU device: the CLI trains 2 iterations, writes a
checkpoint, and ``--resume`` continues it."""

from __future__ import annotations

import pytest
import torch

pytest.importorskip("mujoco_warp", reason="mujoco_warp is not installed (requirements-gpu.lock "
                    "installs it: make test)")  # fmt: skip

from test_train import TINY  # noqa: E402

from training.train import checkpoints, main  # noqa: E402


@pytest.mark.slow
def test_stage1_warp_cpu_trains_2_iterations_and_resumes(tmp_path):
    config = tmp_path / "tiny.yaml"
    config.write_text(TINY)
    out = tmp_path / "run"
    args = ["--stage", "1", "--config", str(config), "--out", str(out), "--backend", "warp",
            "--device", "cpu"]  # fmt: skip
    assert main(args + ["--iterations", "2"]) == 0
    first = torch.load(checkpoints(out)[-1], weights_only=False)
    assert first["iter"] == 1
    assert main(args + ["--iterations", "3", "--resume"]) == 0
    last = torch.load(checkpoints(out)[-1], weights_only=False)
    assert last["iter"] == 2
    assert not torch.equal(last["actor_state_dict"]["mlp.0.weight"],
                           first["actor_state_dict"]["mlp.0.weight"])  # fmt: skip
