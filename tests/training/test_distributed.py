"""torchrun with 2 CPU ranks (gloo, chosen by device): different worlds per rank, identical
weights after every update, only rank 0 writes, and ``--resume`` of a 2-rank run."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from test_train import TINY
from training.distributed import collective_backend
from training.train import checkpoints

REPO = Path(__file__).resolve().parents[2]
PROBE = REPO / "tests" / "training" / "distributed_probe.py"


def test_collective_backend_by_device():
    assert collective_backend("cpu") == "gloo"
    assert collective_backend("cuda:1") == "nccl"
    with pytest.raises(ValueError):
        collective_backend("meta")


def _torchrun(probe_dir: Path, *args: str) -> None:
    env = {**os.environ, "PYTHONPATH": str(REPO), "MPLBACKEND": "Agg"}
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2",
           str(PROBE), str(probe_dir), "--stage", "1", "--device", "cpu", *args]  # fmt: skip
    r = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]


def _load(path: Path) -> dict:
    return torch.load(path, weights_only=False)


def _csv_iterations(out: Path) -> list[int]:
    with open(out / "rewards.csv") as f:
        return [int(r["iteration"]) for r in csv.DictReader(f)]


def _assert_same_weights_each_update(probe: Path, iterations) -> None:
    for it in iterations:
        r0, r1 = _load(probe / f"it{it}_rank0.pt"), _load(probe / f"it{it}_rank1.pt")
        assert r0["writes"] and not r1["writes"]  # only rank 0's logger writes
        assert r0["weights"].keys() == r1["weights"].keys()
        for k in r0["weights"]:
            assert torch.equal(r0["weights"][k], r1["weights"][k]), (it, k)


@pytest.mark.slow
def test_two_cpu_ranks_train_resume_and_stay_in_sync(tmp_path):
    config = tmp_path / "tiny.yaml"
    config.write_text(TINY)
    out, probe = tmp_path / "run", tmp_path / "probe"
    common = ["--config", str(config), "--out", str(out)]
    _torchrun(probe, *common, "--iterations", "2")
    # Different worlds: each rank seeds its own generators (seed + 1000 rank).
    obs0, obs1 = _load(probe / "obs_rank0.pt"), _load(probe / "obs_rank1.pt")
    assert not torch.equal(obs0["policy"], obs1["policy"])
    _assert_same_weights_each_update(probe, (0, 1))
    # Only rank 0 wrote the run directory: one TensorBoard file, each iteration logged once.
    assert len(list(out.glob("events.out.tfevents.*"))) == 1
    assert _csv_iterations(out) == [0, 1]
    assert [p.name for p in checkpoints(out)] == ["model_0.pt", "model_1.pt"]
    first = _load(checkpoints(out)[-1])
    assert first["iter"] == 1
    for k, v in _load(probe / "it1_rank0.pt")["weights"].items():
        assert torch.equal(first["actor_state_dict"][k], v)
    # --resume for the 2-rank run: both ranks continue at iteration 2 from the checkpoint.
    _torchrun(probe, *common, "--iterations", "3", "--resume")
    _assert_same_weights_each_update(probe, (2,))
    assert _csv_iterations(out) == [0, 1, 2]
    assert _load(checkpoints(out)[-1])["iter"] == 2
    assert len(list(out.glob("events.out.tfevents.*"))) == 2  # one per launch, rank 0's
