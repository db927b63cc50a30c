"""Evaluation runs side by side with the reference design's published figures.

    python -m training.report DIR [DIR ...] [--out REPORT_DIR]

Reads each run's ``metrics.json`` and ``serves.csv`` (``python -m training.evaluate``) and writes
``report.md`` and ``report.csv`` (one row per run; the published rows in their own clearly
labelled section, never mixed with measured ones) and ``report.png`` (SR split by stroke per run;
SR against the incoming height and the lateral offset of the serves). A run that stopped early is
reported with the serves it finished ("finished / planned").
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
from pathlib import Path

import numpy as np

from hb_drake.atomic_file import atomic_write
from hb_drake.evaluation.records import read_csv

# The reference design's simulation results (1,000 serves, 1.2 m net, protocol "paper"): SR and
# its stroke split in %, AC, joint acceleration (rad/s²), jerk (rad/s³), torque (N·m), JFID.
# Reproduced from the reference design's results table (its own JFID, formula unpublished).
PUBLISHED = (
    ("Direct PPO", 79.0, 0.0, 25.1, 53.9, 4.14, 59.63, 26743.64, 8.09, 1226.88),
    ("AMP", 84.6, 38.4, 0.0, 46.2, 5.06, 35.48, 13420.18, 6.55, 295.96),
    ("Ours (reference design)", 88.3, 34.6, 32.9, 20.8, 5.98, 34.28, 19318.24, 6.13, 42.61),
    ("Stage 2 only", 89.2, 24.5, 25.6, 39.1, 5.92, 34.62, 23125.80, 7.05, 205.65),
)
COLUMNS = ("source", "engine", "protocol", "player", "serves", "SR %", "SR-F %", "SR-B %",
           "SR-J %", "AC", "joint acc rad/s2", "jerk rad/s3", "torque Nm", "JFID", "falls",
           "sample Hz", "wall s")  # fmt: skip
_BINS_Z = (1.0, 1.4, 1.8, 2.1, 2.3)  # incoming height bins (m): the standing and jump ranges
_BINS_Y = (-0.5, -0.25, 0.0, 0.25, 0.5)  # lateral offset bins (m)


def _f(x, nd=2):
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{nd}f}"


def run_row(run_dir: Path) -> dict:
    m = json.loads((run_dir / "metrics.json").read_text())
    done = f"{m['serves']}" + ("" if m.get("complete") else f" / {m['serves_planned']} (stopped)")
    pct = {k: 100.0 * m[k] if m[k] is not None else math.nan for k in ("sr", "sr_f", "sr_b",
                                                                          "sr_j")}  # fmt: skip
    return {"source": f"measured: {run_dir}", "engine": m["engine"], "protocol": m["protocol"],
            "player": m["player"], "serves": done, "SR %": _f(pct["sr"], 1),
            "SR-F %": _f(pct["sr_f"], 1), "SR-B %": _f(pct["sr_b"], 1),
            "SR-J %": _f(pct["sr_j"], 1), "AC": _f(m["ac"]),
            "joint acc rad/s2": _f(m["joint_acc_radps2"]), "jerk rad/s3": _f(m["jerk_radps3"], 1),
            "torque Nm": _f(m["torque_Nm"]), "JFID": _f(m["jfid"]), "falls": str(m["falls"]),
            "sample Hz": _f(m["sample_rate_hz"], 0), "wall s": _f(m.get("wall_time_s"), 0)}


def published_rows() -> list[dict]:
    rows = []
    for name, sr, f, b, j, ac, acc, jerk, tau, jfid in PUBLISHED:
        rows.append({"source": f"PUBLISHED (reference design): {name}", "engine": "-",
                     "protocol": "paper (1.2 m net)", "player": name, "serves": "1000",
                     "SR %": _f(sr, 1), "SR-F %": _f(f, 1), "SR-B %": _f(b, 1),
                     "SR-J %": _f(j, 1), "AC": _f(ac), "joint acc rad/s2": _f(acc),
                     "jerk rad/s3": _f(jerk, 1), "torque Nm": _f(tau), "JFID": _f(jfid),
                     "falls": "", "sample Hz": "", "wall s": ""})  # fmt: skip
    return rows


def markdown(measured: list[dict], metas: list[dict]) -> str:
    def table(rows):
        lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
        lines += ["| " + " | ".join(str(r[c]) for c in COLUMNS) + " |" for r in rows]
        return "\n".join(lines)

    out = ["# Evaluation report", "", "## Measured runs", "", table(measured), ""]
    for m in metas:
        ref = m["jfid_reference"]
        out.append(f"- {m['engine']} / {m['protocol']} / {m['player']}: {m['serves']} of "
                   f"{m['serves_planned']} planned serves finished"
                   f"{'' if m.get('complete') else ' (run stopped: ' + m['stopped_by'] + ')'}; "
                   f"seed {m['seed']}; JFID reference {ref['kind']} ({ref['files']} files, "
                   f"{ref['windows']} windows) vs {m['jfid_windows']} evaluated windows; "
                   f"code {m['code_version']}")  # fmt: skip
    out += ["", "## Published figures (reference design, simulation, 1,000 serves, 1.2 m net)",
            "", "Not measured here; JFID there uses an unpublished formula.", "",
            table(published_rows()), ""]  # fmt: skip
    return "\n".join(out)


def _binned_sr(rows, key, edges):
    x = np.array([float(r[key]) for r in rows])
    ok = np.array([r["outcome"] == "success" for r in rows])
    centres, sr = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (x >= lo) & (x < hi)
        centres.append(0.5 * (lo + hi))
        sr.append(100.0 * ok[sel].mean() if sel.any() else np.nan)
    return centres, sr


def plot(run_dirs: list[Path], metas: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    labels = [f"{m['engine']}/{m['protocol']}\n{Path(m['player']).name}" for m in metas]
    bottom = np.zeros(len(metas))
    for key, name in (("sr_f", "forehand"), ("sr_b", "backhand"), ("sr_j", "jump")):
        vals = np.array([100.0 * m[key] for m in metas])
        ax[0].bar(labels, vals, bottom=bottom, label=name)
        bottom += vals
    ax[0].set_ylabel("SR (%)")
    ax[0].set_title("SR by stroke (first contact)")
    ax[0].set_ylim(0, max(1.0, 1.4 * float(bottom.max())))
    ax[0].legend(loc="upper right", fontsize=8, ncol=3)
    for d, label in zip(run_dirs, labels):
        rows = read_csv(d / "serves.csv")
        for a, key, edges in ((ax[1], "incoming_z_m", _BINS_Z),
                              (ax[2], "lateral_offset_m", _BINS_Y)):  # fmt: skip
            c, sr = _binned_sr(rows, key, edges)
            a.plot(c, sr, marker="o", label=label.replace("\n", " "))
    ax[1].set_xlabel("incoming height at the hitting plane (m)")
    ax[2].set_xlabel("lateral offset from the robot (m)")
    for a in ax[1:]:
        a.set_ylabel("SR (%)")
        a.set_ylim(0, 100)
        a.legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    with atomic_write(path) as f:
        f.write(buf.getvalue())


def report(run_dirs, out_dir) -> dict[str, Path]:
    run_dirs = [Path(d) for d in run_dirs]
    for d in run_dirs:
        if not (d / "metrics.json").is_file():
            raise FileNotFoundError(f"{d}: no metrics.json (not an evaluation run directory)")
    metas = [json.loads((d / "metrics.json").read_text()) for d in run_dirs]
    measured = [run_row(d) for d in run_dirs]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {"md": out / "report.md", "csv": out / "report.csv", "png": out / "report.png"}
    with atomic_write(files["md"], "w") as f:
        f.write(markdown(measured, metas))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    w.writerows(measured + published_rows())
    with atomic_write(files["csv"], "w") as f:
        f.write(buf.getvalue())
    plot(run_dirs, metas, files["png"])
    return files


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.report", description=__doc__.split(
        "\n\n")[0])  # fmt: skip
    p.add_argument("runs", nargs="+", help="evaluation run directories")
    p.add_argument("--out", default=None, help="report directory (default: the first run's)")
    a = p.parse_args(argv)
    try:
        files = report(a.runs, a.out if a.out else a.runs[0])
    except (FileNotFoundError, KeyError, json.JSONDecodeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for k, v in files.items():
        print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
