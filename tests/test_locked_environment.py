"""The environment the suite runs in is the locked one (``make test`` installs it from the lock)."""

from __future__ import annotations

import os

import pytest

from tools.lock_drift import ROOT, direct_dependencies, drift, installed_versions, read_lock


def _lock_path():
    name = os.environ.get("HB_DRAKE_LOCK", "requirements.lock")
    if not name:
        pytest.skip("HB_DRAKE_LOCK is empty: running outside the locked environment "
                    "(make test-latest)")  # fmt: skip
    return ROOT / name


def test_direct_dependencies_match_the_lock():
    lock = read_lock(_lock_path())
    names = [n for n in direct_dependencies() if n in lock]
    differ = drift(lock, installed_versions(), names)
    assert not differ, "the environment is not the locked one (run `make clean test`): " + ", ".join(
        f"{n} lock {want} installed {have or '(missing)'}" for n, want, have in differ)


def test_every_direct_dependency_is_locked():
    lock = read_lock(ROOT / "requirements-gpu.lock")
    missing = [n for n in direct_dependencies() if n not in lock]
    assert not missing, f"direct dependencies missing from requirements-gpu.lock: {missing}"


def test_base_and_gpu_locks_agree():
    base, gpu = read_lock(ROOT / "requirements.lock"), read_lock(ROOT / "requirements-gpu.lock")
    differ = {n: (v, gpu.get(n)) for n, v in base.items() if gpu.get(n) != v}
    assert not differ, f"requirements.lock and requirements-gpu.lock disagree: {differ}"


def test_drift_names_both_versions():
    out = drift({"mujoco": "4.1.0", "drake": "1.51.1"}, {"mujoco": "4.0.1", "drake": "1.51.1"})
    assert out == [("mujoco", "4.1.0", "4.0.1")]
    assert drift({"x": "1"}, {}) == [("x", "1", None)]
