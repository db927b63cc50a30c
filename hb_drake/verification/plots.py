"""Figures of the verification run (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _edges(a: np.ndarray) -> np.ndarray:
    """Cell edges around grid nodes (for pcolormesh)."""
    d = np.diff(a)
    return np.concatenate([[a[0] - d[0] / 2], a[:-1] + d / 2, [a[-1] + d[-1] / 2]])


def reachability_heatmap(rmap, mode: str, path: Path, x_slice_m: float, title: str = "") -> None:
    """Three panels: side view (x-z, fraction of y reachable), front view (y-z, fraction of x
    reachable), and the y-z slice at the grid x nearest ``x_slice_m`` (forehand/backhand)."""
    plt = _plt()
    r = rmap.reachable[mode].astype(float)
    x, y, z = rmap.axes
    ix = int(np.argmin(np.abs(x - x_slice_m)))
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.8), constrained_layout=True)
    im = ax[0].pcolormesh(_edges(x), _edges(z), r.mean(axis=1).T, vmin=0, vmax=1, cmap="viridis")
    ax[0].set(xlabel="x_B forward (m)", ylabel="z_B height (m)",
              title="side view: fraction of y reachable")  # fmt: skip
    ax[1].pcolormesh(_edges(y), _edges(z), r.mean(axis=0).T, vmin=0, vmax=1, cmap="viridis")
    ax[1].set(xlabel="y_B left (m)", ylabel="z_B height (m)",
              title="front view: fraction of x reachable")  # fmt: skip
    ax[1].invert_xaxis()  # seen from the front (the opponent's side): robot's right on the right
    fig.colorbar(im, ax=ax[:2], shrink=0.8, label="reachable fraction")
    face = rmap.face[mode][ix].T.astype(float)
    face[face == 0] = np.nan
    from matplotlib.colors import ListedColormap

    ax[2].pcolormesh(_edges(y), _edges(z), face, cmap=ListedColormap(["tab:orange", "tab:blue"]),
                     vmin=0.5, vmax=2.5)  # fmt: skip
    ax[2].set(xlabel="y_B left (m)", ylabel="z_B height (m)",
              title=f"slice x_B = {x[ix]:.2f} m: orange forehand, blue backhand")  # fmt: skip
    ax[2].invert_xaxis()
    for a in ax:
        a.set_aspect("equal")
    fig.suptitle(title or f"reachability ({mode})")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def contact_window_histograms(analysis: dict, path: Path, period_s: float, half_ticks: int) -> None:
    """Window durations, ticks, latency margins per mode, and the feasibility classes."""
    plt = _plt()
    serves = [s for s in analysis["per_serve"] if s["solved"]]
    fig, ax = plt.subplots(2, 2, figsize=(12, 8), constrained_layout=True)
    for m, color in (("standing", "tab:blue"), ("jump", "tab:red")):
        dur = np.array([s[m]["duration_s"] for s in serves if m in s])
        ticks = np.array([s[m]["ticks"] for s in serves if m in s])
        marg = np.array([s[m]["latency_margin_s"] for s in serves if m in s])
        if dur.size == 0:
            continue
        ax[0, 0].hist(dur * 1e3, bins=30, alpha=0.5, color=color, label=m)
        ax[0, 1].hist(ticks, bins=np.arange(-0.5, ticks.max() + 1.5), alpha=0.5, color=color,
                      label=m)  # fmt: skip
        ax[1, 0].hist(marg[np.isfinite(marg)] * 1e3, bins=30, alpha=0.5, color=color, label=m)
    ax[0, 0].axvline(2 * half_ticks * period_s * 1e3, color="k", ls="--",
                     label=f"hit window {2 * half_ticks + 1} ticks")  # fmt: skip
    ax[0, 0].set(xlabel="longest window in the reachable set (ms)", ylabel="serves")
    ax[0, 1].axvline(2 * half_ticks + 1 - 0.5, color="k", ls="--")
    ax[0, 1].set(xlabel=f"policy ticks in the window ({1 / period_s:.0f} Hz)", ylabel="serves")
    ax[1, 0].axvline(0.0, color="k", ls="--")
    ax[1, 0].set(xlabel="latency margin: t* - (mocap + estimator + control period) (ms)",
                 ylabel="serves")  # fmt: skip
    fr = analysis["fractions"]
    ax[1, 1].bar(list(fr), [100 * v for v in fr.values()],
                 color=["tab:blue", "tab:red", "tab:gray"])  # fmt: skip
    ax[1, 1].set(ylabel="% of serves", title="feasibility (default serve distribution)")
    for a in ax.flat[:3]:
        a.legend()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def sensitivity_plot(rows: list[dict], path: Path) -> None:
    """Stacked feasibility fractions per sensitivity variant."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
    names = [r["variant"] for r in rows]
    bottom = np.zeros(len(rows))
    colors = (("standing", "tab:blue"), ("jump_only", "tab:red"), ("infeasible", "tab:gray"))
    for c, color in colors:
        vals = np.array([100 * r["fractions"][c] for r in rows])
        ax.bar(names, vals, bottom=bottom, color=color, label=c)
        bottom += vals
    ax.set(ylabel="% of serves", title="sensitivity: hit-target range scale and drag k")
    ax.legend()
    plt.setp(ax.get_xticklabels(), rotation=20, ha="right")
    fig.savefig(path, dpi=110)
    plt.close(fig)
