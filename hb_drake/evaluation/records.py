"""Per-serve records of an evaluation run, written as each serve finishes (crash-safe).

Run directory layout:
  serves/serve_<j>.json   the serve's record (:data:`CSV_COLUMNS`), written atomically
  serves/serve_<j>.npz    its joint samples at the policy rate: t_s (T,), q_rad (T, 29),
                          v_radps (T, 29), tau_Nm (T, 29), segment (T,) (a reset starts a
                          new segment); written before the record, so a record implies its motion
  serves.csv              every finished serve, in serve order (rebuilt from the records)
  metrics.json            the run's metrics (``training.evaluate``)

A serve's samples are those taken from its launch up to the next serve's launch (the block's
end for its last serve), judged by the engine's referee.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hb_drake.atomic_file import atomic_write
from hb_drake.control.placement import landing_errors_m

CSV_COLUMNS = (
    "serve_index", "block", "t_s",
    "p0_x_m", "p0_y_m", "p0_z_m", "v0_x_mps", "v0_y_mps", "v0_z_mps", "k_per_m",
    "target_x_m", "target_y_m", "target_z_m", "flight_time_s", "needs_jump",
    "incoming_z_m", "lateral_offset_m",
    "contact", "contact_t_s", "stroke", "outcome", "landing_x_m", "landing_y_m", "fell",
    "predicted",
    "acc_abs_sum", "acc_count", "jerk_abs_sum", "jerk_count", "torque_abs_sum", "torque_count",
    "samples", "hit_t_s", "hit_x_m", "hit_y_m", "hit_z_m", "return_target_x_m",
    "return_target_y_m", "landing_error_m", "predicted_landing_x_m", "predicted_landing_y_m",
    "predicted_net_margin_m", "swing_zmp_out_m", "swing_yaw_moment_Nm",
    "planned_racket_speed_mps", "racket_speed_mps", "exit_speed_mps", "striker_plan",
    "legwork_plan",
)  # fmt: skip
MOTION_KEYS = ("t_s", "q_rad", "v_radps", "tau_Nm", "segment")
OUTCOMES = ("success", "miss", "net", "out", "fall")


@dataclass
class ServeResult:
    """One finished serve: its record (keys :data:`CSV_COLUMNS`) and its joint samples."""

    row: dict
    motion: dict


def serve_row(record, block: int, base_xy_m, judged: dict, sums,
              decision: dict | None = None, legwork_plan: str = "none") -> dict:  # fmt: skip
    """A record's row from the serve (``ServeRecord``), the judged outcome and motion sums.

    ``judged``: contact_t_s (NaN without contact), stroke (F/B/J/none), outcome (one of
    :data:`OUTCOMES`), landing_x_m / landing_y_m (NaN when it never landed), fell, predicted,
    and optionally racket_speed_mps / exit_speed_mps (at the first contact: the racket's
    string-bed point and the shuttle leaving it; NaN without contact or when not given).
    ``decision``: the model-based striker's plan for the serve (hit_t_s, hit_p_C_m (3),
    return_target_xy_m (2), predicted_landing_xy_m (2), predicted_net_margin_m,
    swing_zmp_out_m, swing_yaw_moment_Nm, planned_speed_mps, plan ("swing" or the gate that
    stopped it); ``hb_drake.diagrams.serve_decisions``), None or {} without one: the hit,
    target and predicted-landing columns are then NaN (``striker_plan`` "none"), and so is
    ``landing_error_m``, the floor-plane distance between landing point and target of a
    successful return. ``legwork_plan``: the leg plans played for the serve
    (``serve_decisions.legwork_plans``: "step", "lean", "jump", "return" joined by "+"; "none").
    """
    p0, v0, tgt = (np.asarray(a, float) for a in (record.p0_C_m, record.v0_C_mps,
                                                  record.target_p_C_m))  # fmt: skip
    if judged["outcome"] not in OUTCOMES:
        raise ValueError(f"outcome {judged['outcome']!r} not one of {OUTCOMES}")
    row = {"serve_index": int(record.serve_index), "block": int(block), "t_s": float(record.t_s),
           "p0_x_m": p0[0], "p0_y_m": p0[1], "p0_z_m": p0[2],
           "v0_x_mps": v0[0], "v0_y_mps": v0[1], "v0_z_mps": v0[2],
           "k_per_m": float(record.k_per_m), "target_x_m": tgt[0], "target_y_m": tgt[1],
           "target_z_m": tgt[2], "flight_time_s": float(record.flight_time_s),
           "needs_jump": int(bool(record.needs_jump)), "incoming_z_m": tgt[2],
           "lateral_offset_m": tgt[1] - float(base_xy_m[1]),
           "contact": int(np.isfinite(judged["contact_t_s"])),
           "contact_t_s": float(judged["contact_t_s"]), "stroke": judged["stroke"],
           "outcome": judged["outcome"], "landing_x_m": float(judged["landing_x_m"]),
           "landing_y_m": float(judged["landing_y_m"]), "fell": int(bool(judged["fell"])),
           "predicted": int(bool(judged["predicted"])),
           "acc_abs_sum": sums.acc_abs_sum, "acc_count": int(sums.acc_count),
           "jerk_abs_sum": sums.jerk_abs_sum, "jerk_count": int(sums.jerk_count),
           "torque_abs_sum": sums.torque_abs_sum, "torque_count": int(sums.torque_count),
           "samples": 0}  # fmt: skip
    d = decision or {}
    hit = np.asarray(d.get("hit_p_C_m", (np.nan,) * 3), float)
    tgt_r = np.asarray(d.get("return_target_xy_m", (np.nan,) * 2), float)
    land_p = np.asarray(d.get("predicted_landing_xy_m", (np.nan,) * 2), float)
    row.update(hit_t_s=float(d.get("hit_t_s", np.nan)), hit_x_m=hit[0], hit_y_m=hit[1],
               hit_z_m=hit[2], return_target_x_m=tgt_r[0], return_target_y_m=tgt_r[1],
               landing_error_m=float(landing_errors_m(
                   [judged["outcome"]], [judged["landing_x_m"], judged["landing_y_m"]],
                   tgt_r)[0]),
               predicted_landing_x_m=land_p[0], predicted_landing_y_m=land_p[1],
               predicted_net_margin_m=float(d.get("predicted_net_margin_m", np.nan)),
               swing_zmp_out_m=float(d.get("swing_zmp_out_m", np.nan)),
               swing_yaw_moment_Nm=float(d.get("swing_yaw_moment_Nm", np.nan)),
               planned_racket_speed_mps=float(d.get("planned_speed_mps", np.nan)),
               racket_speed_mps=float(judged.get("racket_speed_mps", np.nan)),
               exit_speed_mps=float(judged.get("exit_speed_mps", np.nan)),
               striker_plan=str(d.get("plan", "none")), legwork_plan=str(legwork_plan))  # fmt: skip
    return {k: (float(v) if isinstance(v, np.floating) else v) for k, v in row.items()}


def _stem(out_dir: Path, j: int) -> Path:
    return Path(out_dir) / "serves" / f"serve_{int(j):06d}"


def write_serve(out_dir: str | Path, result: ServeResult) -> None:
    """Write one serve's motion then its record (atomic each)."""
    stem = _stem(Path(out_dir), result.row["serve_index"])
    motion = {k: np.asarray(result.motion[k]) for k in MOTION_KEYS}
    row = dict(result.row, samples=len(motion["t_s"]))
    buf = io.BytesIO()
    np.savez(buf, **motion)
    with atomic_write(stem.with_suffix(".npz")) as f:
        f.write(buf.getvalue())
    with atomic_write(stem.with_suffix(".json"), "w") as f:
        json.dump(row, f)


def load_rows(out_dir: str | Path) -> list[dict]:
    """Every finished serve's record, in serve order."""
    rows = []
    for p in sorted((Path(out_dir) / "serves").glob("serve_*.json")):
        with open(p) as f:
            rows.append(json.load(f))
    rows.sort(key=lambda r: r["serve_index"])
    return rows


def load_motion(out_dir: str | Path, serve_index: int) -> dict:
    with np.load(_stem(Path(out_dir), serve_index).with_suffix(".npz")) as z:
        return {k: z[k] for k in MOTION_KEYS}


def write_csv(path: str | Path, rows: list[dict]) -> None:
    """The per-serve table (atomic)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_COLUMNS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    with atomic_write(path, "w") as f:
        f.write(buf.getvalue())


def read_csv(path: str | Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))
