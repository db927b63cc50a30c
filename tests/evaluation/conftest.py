"""The evaluation tests' marker (the checkpoints they use are in tests/conftest.py)."""

from __future__ import annotations


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: long end-to-end runs (make test-fast skips them)")
