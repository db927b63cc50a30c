"""``training.run_args``: the train entry points' shared argument handling."""

from __future__ import annotations

import argparse

import pytest
import torch

from training import run_args


def _args(**kw):
    base = {"num_envs": None, "iterations": None, "threads": None, "seed": None}
    return argparse.Namespace(**{**base, **kw})


def test_overrides_name_only_what_was_given():
    assert run_args.run_overrides(_args()) == {"training": {}}
    o = run_args.run_overrides(_args(num_envs=8, iterations=3, threads=2, seed=5))
    assert o == {"training": {"num_envs": 8, "iterations": 3, "env_threads": 2}, "seed": 5}
    assert "env_threads" not in run_args.run_overrides(_args(threads=2), threads=False)["training"]


def test_seed_per_rank_and_resume(tmp_path, monkeypatch):
    monkeypatch.setenv("RANK", "2")
    assert run_args.run_seed(7, []) == 7 + 2 * 1000
    ckpt = tmp_path / "model_9.pt"
    assert run_args.run_seed(7, [ckpt]) == 7 + 2000 + 7919 * 10


def test_existing_checkpoints_need_resume(tmp_path):
    assert run_args.existing_checkpoints(tmp_path / "new", resume=False) == []
    (tmp_path / "model_0.pt").write_bytes(b"")
    with pytest.raises(run_args.ArgumentError, match="--resume"):
        run_args.existing_checkpoints(tmp_path, resume=False)
    assert [p.name for p in run_args.existing_checkpoints(tmp_path, resume=True)] == ["model_0.pt"]


def test_device_under_torchrun(monkeypatch):
    assert run_args.resolve_device("cpu", None, multi_process_cpu=False) == ("cpu", "cpu")
    monkeypatch.setenv("WORLD_SIZE", "2")
    assert run_args.resolve_device("cpu", None, multi_process_cpu=True)[0] == "cpu"
    with pytest.raises(run_args.ArgumentError, match="needs --device cuda"):
        run_args.resolve_device("cpu", None, multi_process_cpu=False)
    if not torch.cuda.is_available():
        with pytest.raises(run_args.ArgumentError, match="no CUDA device"):
            run_args.resolve_device("cuda", None, multi_process_cpu=True)
