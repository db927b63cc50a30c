"""``python -m benchmarks.compare_logs``: identical logs pass, any changed, missing or reshaped
array fails and is named."""

from __future__ import annotations

import numpy as np

from benchmarks.compare_logs import main


def _write(path, **arrays):
    np.savez(path, **arrays)
    return str(path)


def test_identical_logs_pass_and_a_changed_array_fails(tmp_path, capsys):
    base = dict(q=np.arange(6.0).reshape(2, 3), outcome=np.array(["success", "miss"]),
                pred=np.array([np.nan, 1.0]))  # fmt: skip
    a = _write(tmp_path / "a.npz", **base)
    assert main([a, _write(tmp_path / "b.npz", **base)]) == 0
    assert "bit-identical" in capsys.readouterr().out
    changed = dict(base, q=base["q"] + np.array([[0.0, 0.0, 1e-12], [0.0, 0.0, 0.0]]))
    assert main([a, _write(tmp_path / "c.npz", **changed)]) == 1
    out = capsys.readouterr().out
    assert "q: differs" in out and "pred" not in out
    flipped = dict(base, outcome=np.array(["success", "net"]))
    assert main([a, _write(tmp_path / "d.npz", **flipped)]) == 1
    assert "outcomes B" in capsys.readouterr().out
    fewer = {k: v for k, v in base.items() if k != "pred"}
    assert main([a, _write(tmp_path / "e.npz", **fewer)]) == 1
    assert "pred: only in A" in capsys.readouterr().out
