"""The striker bench's loss classes and the loss table by incoming height and lateral offset."""

from __future__ import annotations

import json

import numpy as np

from hb_drake.systems.rally_referee import Outcome, ServeOutcome, Stroke
from rigs.striker_harness import BenchServe
from rigs.striker_losses import CLASSES, loss_class, loss_table, loss_table_markdown


def _serve(outcome, planned=np.nan):
    r = ServeOutcome(0, 0.0, -1.0, outcome, Stroke.NONE, (0.0, 0.0), False, False)
    return BenchServe(r, planned_speed_mps=planned)


def test_loss_classes():
    assert loss_class(_serve(Outcome.MISS)) == "no_swing"
    assert loss_class(_serve(Outcome.MISS, planned=3.0)) == "miss"
    for o, name in ((Outcome.NET, "net"), (Outcome.OUT, "out"), (Outcome.FALL, "fall"),
                    (Outcome.SUCCESS, "success")):  # fmt: skip
        assert loss_class(_serve(o, 3.0)) == name


def test_loss_table_counts_every_serve_once_per_axis():
    rows = [dict(loss_class=c, cross_z_m=z, lateral_m=y)
            for c, z, y in (("success", 1.3, 0.0), ("net", 1.3, -0.3), ("no_swing", 2.05, 0.3),
                            ("miss", 0.8, 0.7), ("fall", 1.8, -0.6))]  # fmt: skip
    t = loss_table(rows)
    assert sum(t["total"].values()) == len(rows)
    for axis in ("height", "lateral"):
        assert sum(sum(b.values()) for b in t[axis].values()) == len(rows)
    assert t["height"]["[1.20, 1.60)"] == dict(dict.fromkeys(CLASSES, 0), success=1, net=1)
    assert t["lateral"]["[-0.50, -0.15)"]["net"] == 1
    assert "| incoming height z (m) |" in loss_table_markdown(t)


def test_evaluator_runs_are_pooled_into_one_table(tmp_path):
    """Evaluator run directories (serves.csv) pool into one table; a fallen serve is a fall
    whatever its outcome, a miss without a planned swing is no_swing where the file says so
    (its striker_plan column; a file without the column counts it as a miss), and a directory
    that is neither kind of run is refused."""
    import csv

    import pytest

    from rigs.striker_losses import main

    cols = ["serve_index", "incoming_z_m", "lateral_offset_m", "stroke", "outcome", "fell"]
    runs = []
    for name, rows in (("a", [(0, 1.0, 0.3, "F", "success", 0), (1, 2.2, 0.0, "B", "net", 0)]),
                       ("b", [(0, 1.4, -0.3, "none", "miss", 1)])):  # fmt: skip
        d = tmp_path / name
        d.mkdir()
        with open(d / "serves.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(cols)
            w.writerows(rows)
        runs.append(str(d))
    assert main([*runs, "--out", str(tmp_path / "pooled")]) == 0
    table = json.loads((tmp_path / "pooled" / "losses.json").read_text())
    assert table["total"] == {"success": 1, "no_swing": 0, "miss": 0, "net": 1, "out": 0,
                              "fall": 1}  # fmt: skip
    d = tmp_path / "c"
    d.mkdir()
    with open(d / "serves.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([*cols, "striker_plan"])
        w.writerows([(0, 1.2, 0.0, "none", "miss", 0, "reach"),
                     (1, 1.3, 0.1, "none", "miss", 0, "swing"),
                     (2, 1.1, 0.2, "none", "miss", 0, "none")])  # fmt: skip
    assert main([str(d), runs[1], "--out", str(tmp_path / "split")]) == 0
    table = json.loads((tmp_path / "split" / "losses.json").read_text())
    assert table["total"] == {"success": 0, "no_swing": 2, "miss": 1, "net": 0, "out": 0,
                              "fall": 1}  # fmt: skip
    with pytest.raises(FileNotFoundError, match="neither a rally run"):
        main([str(tmp_path)])
