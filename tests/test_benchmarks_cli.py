"""``python -m benchmarks.run --config``: refused for a bad file and for a benchmark that measures
the defaults; the runtime benchmarks take the file."""

from __future__ import annotations

import inspect

import pytest

from benchmarks.registry import BENCHMARKS
from benchmarks.run import _load_all, main

RUNTIME = ("balance", "legwork", "parity", "rally_rtf", "striker", "systems", "verification")


def test_runtime_benchmarks_take_a_config_file():
    _load_all()
    takes = {n for n, fn in BENCHMARKS.items() if "config_path" in inspect.signature(fn).parameters}
    assert set(RUNTIME) <= takes


def test_bad_config_is_refused_before_anything_runs(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("court: {bogus: 1}\n")
    with pytest.raises(SystemExit) as e:
        main(["--config", str(bad), "systems"])
    assert e.value.code == 2
    assert "bogus" in capsys.readouterr().err


def test_a_benchmark_of_the_defaults_refuses_a_config(tmp_path, capsys):
    ok = tmp_path / "net.yaml"
    ok.write_text("court: {net_height_m: 1.2}\n")
    with pytest.raises(SystemExit) as e:
        main(["--config", str(ok), "shuttle_flight"])
    assert e.value.code == 2
    assert "takes no --config" in capsys.readouterr().err
