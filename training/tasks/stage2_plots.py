"""Learning curves of a run on the Stage 2 task (planner, style, baselines) from its rewards.csv."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

PANELS = (("Reward/pre_contact/", "pre-contact"), ("Reward/impact/", "impact"),
          ("Reward/post_contact/", "post-contact"), ("Reward/jump/", "jump"),
          ("Reward/reg/", "regularization"))  # fmt: skip


def _col(rows, key):
    return np.array([float(r[key]) if r.get(key) not in (None, "") else np.nan for r in rows])


def plot_stage2_csv(csv_path: str | Path, png_path: str | Path, title: str = "") -> Path:
    """Five reward-group panels (weighted per-step means per term) and a summary panel (mean
    episode reward and length, the style reward and discriminator accuracies when logged)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{csv_path}: no iterations logged")
    keys = list(rows[0])
    it = _col(rows, "iteration")
    fig, axes = plt.subplots(2, 3, figsize=(15, 8), sharex=True)
    for ax, (prefix, name) in zip(axes.flat, PANELS):
        for k in (k for k in keys if k.startswith(prefix)):
            ax.plot(it, _col(rows, k), label=k[len(prefix):])
        ax.set_title(f"{name} (weighted, mean per step)")
        if ax.get_lines():
            ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    ax = axes.flat[5]
    for k, label in (("mean_episode_reward", "mean episode reward / 10"),
                     ("mean_episode_length", "mean episode length / 10")):
        if k in keys:
            ax.plot(it, _col(rows, k) / 10.0, label=label)
    for k in (k for k in keys if k.startswith("Style/")):
        ax.plot(it, _col(rows, k), label=k[len("Style/"):])
    ax.set_title("summary")
    if ax.get_lines():
        ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("PPO iteration")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    png_path = Path(png_path)
    fig.savefig(png_path, dpi=90)
    plt.close(fig)
    return png_path
