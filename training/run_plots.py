"""Learning-curve plots of a training run, from its ``rewards.csv`` (matplotlib, Agg)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np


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
