"""Learning-curve plots of training runs, from their ``rewards.csv`` (matplotlib, Agg).

    python -m training.run_plots RUN_DIR[=LABEL] [RUN_DIR[=LABEL] ...] --out DIR

writes ``DIR/<label>.png`` per run (mean episode reward against PPO iteration and against the
run's wall time; for Stage 3 / AMP runs also r_task, r_style and the discriminator's accuracy
per class), ``DIR/all_runs.png`` (every run's mean episode reward on shared axes) and prints a
markdown table (run, iterations, worlds, wall time, final figures). Wall time is the sum of the
logged collection and learning times of each iteration (checkpoint writes excluded).
"""

from __future__ import annotations

import argparse
import csv
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml


def _column(rows: list[dict], key: str) -> np.ndarray:
    return np.array([float(r[key]) if r.get(key) not in (None, "") else np.nan for r in rows])


def plot_rewards_csv(csv_path: str | Path, png_path: str | Path) -> Path:
    """Per-term rewards (tracking, target, regularization), the summed tracking reward, the mean
    episode reward and length over iterations, written to ``png_path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{csv_path}: no iterations logged")
    it = _column(rows, "iteration")
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), sharex=True)
    for ax, prefix in zip(axes.flat[:3], ("Reward/track/", "Reward/target/", "Reward/reg/")):
        keys = [k for k in rows[0] if k.startswith(prefix)]
        for k in keys:
            ax.plot(it, _column(rows, k), label=k[len(prefix):])
        ax.set_title(f"{prefix[:-1]} (weighted, mean per step)")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    ax = axes.flat[3]
    track = sum(_column(rows, k) for k in rows[0] if k.startswith("Reward/track/"))
    ax.plot(it, track, label="r_track per step (sum of terms)")
    if "mean_episode_reward" in rows[-1]:
        ax.plot(it, _column(rows, "mean_episode_reward") / 10.0, label="mean episode reward / 10")
        ax.plot(it, _column(rows, "mean_episode_length") / 10.0, label="mean episode length / 10")
    ax.set_title("summary")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("PPO iteration")
    fig.tight_layout()
    png_path = Path(png_path)
    fig.savefig(png_path, dpi=90)
    plt.close(fig)
    return png_path


@dataclass(frozen=True)
class RunLog:
    """One run's ``rewards.csv`` columns and its world count (``config.yaml``)."""

    label: str
    rows: list[dict]
    worlds: int

    def column(self, key: str) -> np.ndarray:
        return _column(self.rows, key)

    @property
    def iteration(self) -> np.ndarray:
        return self.column("iteration")

    @property
    def wall_s(self) -> np.ndarray:
        """Cumulative collection + learning time (s) at the end of each iteration."""
        return np.cumsum(self.column("collect_time_s") + self.column("learn_time_s"))

    def has(self, key: str) -> bool:
        return any(r.get(key) not in (None, "") for r in self.rows)

    def last(self, key: str) -> float:
        vals = self.column(key)
        vals = vals[np.isfinite(vals)]
        return float(vals[-1]) if vals.size else float("nan")


def read_run(run_dir: str | Path, label: str | None = None) -> RunLog:
    run_dir = Path(run_dir)
    path = run_dir / "rewards.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{run_dir}: no rewards.csv (not a training run directory)")
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{path}: no iterations logged")
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text()) if (
        run_dir / "config.yaml").is_file() else {}  # fmt: skip
    worlds = int((cfg.get("training") or {}).get("num_envs", 0))
    return RunLog(label or run_dir.name, rows, worlds)


STYLE_KEYS = (("Style/mean_r_task", "r_task (mean per step)"),
              ("Style/mean_r_style", "r_style (mean per step)"))  # fmt: skip
ACCURACY_KEYS = ("Style/accuracy_positive", "Style/accuracy_planner",
                 "Style/accuracy_reference", "Style/accuracy_policy")  # fmt: skip


def plot_run(run: RunLog, png_path: str | Path) -> Path:
    """Mean episode reward against iteration and wall time (+ the style panels if logged)."""
    plt = _pyplot()
    style = run.has("Style/mean_r_style")
    fig, axes = plt.subplots(1, 4 if style else 2, figsize=(14 if style else 8, 3.2))
    for ax, x, xlabel in ((axes[0], run.iteration, "PPO iteration"),
                          (axes[1], run.wall_s, "wall time (s)")):  # fmt: skip
        ax.plot(x, run.column("mean_episode_reward"), color="C0")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("mean episode reward")
        ax.grid(alpha=0.3)
    if style:
        for key, label in STYLE_KEYS:
            axes[2].plot(run.iteration, run.column(key), label=label)
        axes[2].set_xlabel("PPO iteration")
        axes[2].legend(fontsize=7)
        axes[2].grid(alpha=0.3)
        for key in (k for k in ACCURACY_KEYS if run.has(k)):
            axes[3].plot(run.iteration, run.column(key), label=key[len("Style/"):])
        axes[3].set_ylim(-0.05, 1.05)
        axes[3].set_xlabel("PPO iteration")
        axes[3].set_ylabel("D accuracy")
        axes[3].legend(fontsize=7)
        axes[3].grid(alpha=0.3)
    fig.suptitle(f"{run.label} ({run.worlds} worlds)", fontsize=10)
    return _save(fig, plt, png_path)


def plot_all(runs: list[RunLog], png_path: str | Path) -> Path:
    """Every run's mean episode reward against iteration and against wall time."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
    for run in runs:
        axes[0].plot(run.iteration, run.column("mean_episode_reward"), label=run.label)
        axes[1].plot(run.wall_s, run.column("mean_episode_reward"), label=run.label)
    for ax, xlabel in zip(axes, ("PPO iteration", "wall time (s)")):
        ax.set_xlabel(xlabel)
        ax.set_ylabel("mean episode reward")
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7)
    return _save(fig, plt, png_path)


def summary_table(runs: list[RunLog]) -> str:
    """Markdown: run, iterations, worlds, wall time, final mean episode reward and style."""
    lines = ["| run | iterations | worlds | wall time (s) | final mean episode reward | "
             "final r_task / r_style | final D accuracy (positive / negative class) |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in runs:
        style = (f"{r.last('Style/mean_r_task'):.3f} / {r.last('Style/mean_r_style'):.3f}"
                 if r.has("Style/mean_r_style") else "-")  # fmt: skip
        acc = [r.last(k) for k in ACCURACY_KEYS if r.has(k)]
        acc_s = " / ".join(f"{a:.2f}" for a in acc) if acc else "-"
        lines.append(f"| {r.label} | {len(r.rows)} | {r.worlds} | {r.wall_s[-1]:.1f} | "
                     f"{r.last('mean_episode_reward'):.2f} | {style} | {acc_s} |")
    return "\n".join(lines)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, plt, png_path) -> Path:
    fig.tight_layout()
    png_path = Path(png_path)
    png_path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png_path, dpi=72)
    plt.close(fig)
    return png_path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.run_plots",
                                description="Reward curves of training runs.")
    p.add_argument("runs", nargs="+", help="run directories, optionally DIR=LABEL")
    p.add_argument("--out", required=True, help="directory for the PNGs")
    a = p.parse_args(argv)
    try:
        runs = [read_run(*spec.split("=", 1)) for spec in a.runs]
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = Path(a.out)
    for run in runs:
        print(f"wrote {plot_run(run, out / f'{run.label}.png')}", file=sys.stderr)
    print(f"wrote {plot_all(runs, out / 'all_runs.png')}", file=sys.stderr)
    print(summary_table(runs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
