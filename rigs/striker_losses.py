"""Where the model-based striker loses serves: per-serve rows and the loss table.

``python -m rigs.striker_losses RUN_DIR [RUN_DIR ...] [--config YAML] [--out DIR]`` writes
``losses.md`` / ``losses.json`` (into ``--out``, default the first run) for rally run directories
(``rally_log.npz``; there the classes are the referee's outcomes, a ``miss`` split by the logged
``striker_plan`` into ``no_swing`` and a swing that missed; logs without it count every miss as
``miss``) or evaluator run directories (``serves.csv`` of ``python -m training.evaluate``: its
outcomes, ``fall`` where the serve fell, a ``miss`` split the same way by its ``striker_plan``
column where it has one), pooled over every run given.

Each serve of the striker bench (``rigs.striker_harness``) is put in one class: ``success``,
``no_swing`` (no stroke was planned for it: out of the hitting height range, unreachable, or
too late), ``miss`` (a stroke was planned, no contact), ``net``, ``out``, ``fall``; and binned by
its incoming height (the crossing's z) and lateral offset (the crossing's y minus the robot's
base y, + to the robot's left).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from hb_drake.systems.rally_referee import Outcome
from rigs.csv_rows import write_rows

CLASSES = ("success", "no_swing", "miss", "net", "out", "fall")
HEIGHT_EDGES_M = (0.0, 0.7, 1.2, 1.6, 1.9, 2.1, 3.0)
LATERAL_EDGES_M = (-3.0, -0.5, -0.15, 0.15, 0.5, 3.0)


def loss_class(row) -> str:
    """The class of one ``BenchServe``."""
    o = row.outcome
    if o == Outcome.MISS:
        return "no_swing" if not np.isfinite(row.planned_speed_mps) else "miss"
    return o.name.lower()


def serve_rows(records, serves, base_y_m: float) -> list[dict]:
    """One flat dict per serve (the CSV rows)."""
    rows = []
    for rec, b in zip(serves, records):
        p = np.asarray(rec.target_p_C_m, float)
        r = b.result
        rows.append(dict(
            serve_index=rec.serve_index, t_s=rec.t_s, k_per_m=rec.k_per_m,
            cross_x_m=p[0], cross_y_m=p[1], cross_z_m=p[2], lateral_m=p[1] - base_y_m,
            flight_time_s=rec.flight_time_s, needs_jump=bool(rec.needs_jump),
            outcome=r.outcome.name.lower(), loss_class=loss_class(b), stroke=r.stroke.name,
            contact_t_s=r.contact_t_s, racket_speed_mps=b.racket_speed_mps,
            planned_speed_mps=b.planned_speed_mps, tracking_error_rad=b.tracking_error_rad,
            racket_error_m=b.racket_error_m,
            hit_x_m=b.p_hit_C_m[0], hit_y_m=b.p_hit_C_m[1], hit_z_m=b.p_hit_C_m[2],
            target_x_m=b.p_target_C_m[0], target_y_m=b.p_target_C_m[1],
            exit_vx_mps=b.exit_v_C_mps[0], exit_vy_mps=b.exit_v_C_mps[1],
            exit_vz_mps=b.exit_v_C_mps[2], planned_exit_vx_mps=b.planned_exit_v_C_mps[0],
            planned_exit_vy_mps=b.planned_exit_v_C_mps[1],
            planned_exit_vz_mps=b.planned_exit_v_C_mps[2],
            land_x_m=b.landing_C_m[0], land_y_m=b.landing_C_m[1],
            landing_error_m=b.landing_error_m,
            no_swing_reason=(b.no_swing_reason or ("out_of_range_or_late"
                             if loss_class(b) == "no_swing" else ""))))  # fmt: skip
    return rows


def _bin(v: float, edges) -> str:
    i = int(np.clip(np.searchsorted(edges, v, side="right") - 1, 0, len(edges) - 2))
    return f"[{edges[i]:.2f}, {edges[i + 1]:.2f})"


def loss_table(rows: list[dict]) -> dict:
    """{"height": {bin: {class: count}}, "lateral": {...}, "total": {class: count}}."""
    out = {"height": {}, "lateral": {}, "total": dict.fromkeys(CLASSES, 0)}
    for r in rows:
        out["total"][r["loss_class"]] += 1
        for key, v, edges in (("height", r["cross_z_m"], HEIGHT_EDGES_M),
                              ("lateral", r["lateral_m"], LATERAL_EDGES_M)):  # fmt: skip
            b = out[key].setdefault(_bin(v, edges), dict.fromkeys(CLASSES, 0))
            b[r["loss_class"]] += 1
    for key in ("height", "lateral"):
        out[key] = dict(sorted(out[key].items(), key=lambda kv: float(kv[0][1:].split(",")[0])))
    return out


def loss_table_markdown(table: dict) -> str:
    lines = []
    for key, title in (("height", "incoming height z (m)"), ("lateral", "lateral offset (m)")):
        lines.append(f"| {title} | " + " | ".join(CLASSES) + " |")
        lines.append("|---" * (len(CLASSES) + 1) + "|")
        for b, counts in table[key].items():
            lines.append(f"| {b} | " + " | ".join(str(counts[c]) for c in CLASSES) + " |")
        lines.append("")
    return "\n".join(lines)


def write_run(out_dir: Path, rows: list[dict], summary: dict) -> None:
    """serves.csv, summary.json and losses.md in ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    write_rows(out_dir / "serves.csv", rows)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    (out_dir / "losses.md").write_text(loss_table_markdown(summary["losses"]))


def rally_rows(log: dict, config) -> list[dict]:
    """Per-serve rows of a rally log: the referee's outcome as the class, the crossing from the
    serve's own draw (``rigs.striker_harness.make_serves``, checked against the logged launch)."""
    from rigs.striker_harness import make_serves

    n = len(log["serve_t"])
    serves = make_serves(config, n, seed=int(config.seed))
    base_y = config.robot.base_xy_m[1]
    rows = []
    for j, rec in enumerate(serves):
        if not np.allclose(rec.p0_C_m, log["serve_p0"][j], atol=1e-9):
            raise ValueError(f"serve {j}: the log's launch differs from the seed's draw "
                             "(another seed or config?)")  # fmt: skip
        outcome = str(log["outcome"][j])
        if outcome == "miss" and "striker_plan" in log and str(log["striker_plan"][j]) != "swing":
            outcome = "no_swing"
        p = np.asarray(rec.target_p_C_m, float)
        rows.append(dict(serve_index=j, cross_z_m=p[2], lateral_m=p[1] - base_y,
                         loss_class=outcome if outcome in CLASSES else "pending",
                         stroke=str(log["stroke"][j])))  # fmt: skip
    return rows


def evaluation_rows(run: Path) -> list[dict]:
    """Per-serve rows of an evaluator run (its ``serves.csv``): the judged outcome as the class
    (``fall`` for a serve that fell; ``no_swing`` for a miss without a planned swing, where the
    file has the ``striker_plan`` column), the incoming height and lateral offset it records."""
    rows = []
    with open(run / "serves.csv", newline="") as f:
        for r in csv.DictReader(f):
            cls = "fall" if int(r["fell"]) else r["outcome"]
            if cls == "miss" and r.get("striker_plan") not in (None, "", "swing"):
                cls = "no_swing"
            rows.append(dict(serve_index=int(r["serve_index"]), cross_z_m=float(r["incoming_z_m"]),
                             lateral_m=float(r["lateral_offset_m"]),
                             loss_class=cls if cls in CLASSES else "pending",
                             stroke=r["stroke"]))  # fmt: skip
    return rows


def _run_rows(run: Path, config_path, until_fall: bool) -> list[dict]:
    from hb_drake.config import load_config
    from hb_drake.diagrams.rally_log import load_rally_log

    if not (run / "rally_log.npz").is_file():
        if (run / "serves.csv").is_file():
            return [r for r in evaluation_rows(run) if r["loss_class"] != "pending"]
        raise FileNotFoundError(f"{run}: neither a rally run (rally_log.npz) nor an evaluator "
                                f"run (serves.csv)")  # fmt: skip
    summary = json.loads((run / "summary.json").read_text())
    cfg = load_config(config_path, overrides={"seed": int(summary["seed"])})
    rows = [r for r in rally_rows(load_rally_log(run / "rally_log.npz"), cfg)
            if r["loss_class"] != "pending"]
    if until_fall:
        falls = [i for i, r in enumerate(rows) if r["loss_class"] == "fall"]
        rows = rows[:falls[0] + 1] if falls else rows
    return rows


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m rigs.striker_losses", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    ap.add_argument("--config", default=None, help="the YAML the rally ran with")
    ap.add_argument("--until-fall", action="store_true",
                    help="only the serves up to the first fall (the rally does not stand the "
                         "robot up again)")
    ap.add_argument("--out", default=None, help="where losses.md / .json go (default: the "
                                                "first run)")  # fmt: skip
    args = ap.parse_args(argv)
    rows = [r for d in args.run_dirs for r in _run_rows(Path(d), args.config, args.until_fall)]
    run = Path(args.out or args.run_dirs[0])
    run.mkdir(parents=True, exist_ok=True)
    table = loss_table(rows)
    (run / "losses.json").write_text(json.dumps(table, indent=2))
    (run / "losses.md").write_text(loss_table_markdown(table))
    print(loss_table_markdown(table))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
