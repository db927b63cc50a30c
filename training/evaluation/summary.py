"""metrics.json of an evaluation run directory, computed from its finished per-serve records.

Everything is a function of the records and joint samples in ``serves/`` (see
``hb_drake.evaluation.records``), so the metrics of a run never depend on which process played
which serve, and a stopped run's metrics cover exactly its finished serves.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np

from hb_drake.atomic_file import atomic_write
from hb_drake.diagrams.rally_run import json_default
from hb_drake.evaluation.jfid import WindowStats, frame_features, jfid, window_vectors
from hb_drake.evaluation.metrics import MotionSums, landing_error_metrics, success_metrics
from hb_drake.evaluation.records import load_motion, load_rows, write_csv
from hb_drake.models.robot_table import robot_table

METRIC_KEYS = ("sr", "sr_f", "sr_b", "sr_j", "ac", "joint_acc_radps2", "jerk_radps3",
               "torque_Nm", "jfid", "serves", "hits", "falls", "landing_error_mean_m",
               "landing_error_p90_m")  # fmt: skip


def code_version() -> str:
    """``git describe --always --dirty`` of the source tree, or "unknown" outside git."""
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty", "--abbrev=12"],
                             cwd=Path(__file__).resolve().parent, capture_output=True,
                             text=True, timeout=10, check=True)  # fmt: skip
        return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def compute_metrics(out_dir: str | Path, reference, sample_rate_hz: float) -> dict:
    """The metric keys (``METRIC_KEYS``) plus ``jfid_windows`` over the finished serves."""
    rows = load_rows(out_dir)
    m = success_metrics([r["outcome"] for r in rows], [r["stroke"] for r in rows])
    sums = MotionSums()
    q_home = robot_table().home_q_rad()
    stats = None
    resets = 0
    for r in rows:
        sums = sums + MotionSums(r["acc_abs_sum"], r["acc_count"], r["jerk_abs_sum"],
                                 r["jerk_count"], r["torque_abs_sum"], r["torque_count"])
        mo = load_motion(out_dir, r["serve_index"])
        seg = mo["segment"]
        resets += int(np.count_nonzero(np.diff(seg))) if len(seg) else 0
        if len(seg):
            x = window_vectors(frame_features(mo["q_rad"], mo["v_radps"], q_home), seg)
            s = WindowStats.of(x)
            stats = s if stats is None else stats + s
    m.update(sums.means())
    m.update(landing_error_metrics(rows))
    m["hits"] = int(sum(int(r["contact"]) for r in rows))
    # A fall resets the robot (a new sample segment); a fall in a serve's window counts once.
    m["falls"] = resets
    m["serves_fell"] = int(sum(int(r["fell"]) for r in rows))
    m["jfid_windows"] = int(stats.n) if stats is not None else 0
    m["jfid"] = (jfid(stats, reference.stats) if stats is not None and stats.n >= 2
                 else float("nan"))  # fmt: skip
    m["sample_rate_hz"] = float(sample_rate_hz)
    return m


def write_outputs(out_dir: str | Path, run_info: dict, reference, sample_rate_hz: float) -> dict:
    """Write serves.csv and metrics.json (atomic) from the finished serves; returns the dict."""
    out = Path(out_dir)
    rows = load_rows(out)
    write_csv(out / "serves.csv", rows)
    metrics = compute_metrics(out, reference, sample_rate_hz)
    doc = {**metrics, "jfid_reference": reference.describe(), "code_version": code_version(),
           **run_info, "serves_finished": len(rows)}  # fmt: skip
    with atomic_write(out / "metrics.json", "w") as f:
        json.dump(doc, f, indent=2, default=json_default, allow_nan=True)
    return doc
