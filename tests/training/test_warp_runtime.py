"""The project's Warp set-up: the kernel cache directory and the device choice."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from training.env.warp_runtime import CACHE_ENV, kernel_cache_dir


def test_kernel_cache_dir_from_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "k"))
    assert kernel_cache_dir() == tmp_path / "k"
    monkeypatch.delenv(CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert kernel_cache_dir() == tmp_path / "xdg" / "hb_drake" / "warp-kernels"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert kernel_cache_dir() == Path.home() / ".cache" / "hb_drake" / "warp-kernels"


def test_warp_uses_the_project_cache_and_refuses_missing_devices():
    pytest.importorskip("warp", reason="warp-lang is not installed (requirements-gpu.lock)")
    from training.env.warp_runtime import import_warp, resolve_device

    _, wp = import_warp()
    versioned = Path(os.path.realpath(kernel_cache_dir())) / str(wp.config.version)
    assert Path(wp.config.kernel_cache_dir) == versioned
    import_warp()  # a second backend in the same process keeps the same directory
    assert Path(wp.config.kernel_cache_dir) == versioned
    assert resolve_device(wp, "cpu") == "cpu"
    missing = f"cuda:{wp.get_cuda_device_count()}"
    with pytest.raises(RuntimeError, match="CUDA device"):
        resolve_device(wp, missing)
    with pytest.raises(ValueError, match="unknown warp device"):
        resolve_device(wp, "tpu")
