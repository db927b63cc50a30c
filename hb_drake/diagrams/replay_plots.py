"""The replay's PNG figures of a rally log: the shuttle's trajectory (true, estimated, predicted
crossing), the racket speed around each contact, the joint torques and the per-serve table.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hb_drake.diagrams.replay_wireframe import Kinematics

_CONTACT_WINDOW_S = 0.3


def _serve_breaks(log: dict, series: np.ndarray) -> np.ndarray:
    """``series`` with NaN rows at each launch so lines do not join one serve to the next."""
    out = np.asarray(series, dtype=float).copy()
    for ts in log["serve_t"]:
        i = int(np.searchsorted(log["t"], ts))
        if 0 < i < len(out):
            out[i - 1] = np.nan
    return out


def render_plots(log: dict, out_dir: Path, kin: Kinematics, extent: str) -> dict[str, Path]:
    """The four PNG figures; returns their paths by name."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hb_drake.models.robot_table import JOINT_NAMES, robot_table

    files = {}
    t = log["t"]
    sp = _serve_breaks(log, log["shuttle_p"])
    valid = log["pred_valid"] > 0.5
    est = np.where(np.linalg.norm(log["estimate_p"], axis=1, keepdims=True) > 0,
                   log["estimate_p"], np.nan)  # fmt: skip
    names = log["q_names"].tolist()
    pelvis = log["q"][:, [names.index(f"pelvis_{c}") for c in "xyz"]]
    fig, axs = plt.subplots(3, 1, figsize=(9, 9))
    for ax, (a, b), lab in ((axs[0], (0, 2), "side view (x-z)"),
                            (axs[1], (0, 1), "top view (x-y)")):  # fmt: skip
        ax.plot(sp[:, a], sp[:, b], "-", color="k", lw=1, label="true")
        ax.plot(est[:, a], est[:, b], ".", color="tab:orange", ms=2, label="estimate")
        ax.plot(log["pred_cross_p"][valid, a], log["pred_cross_p"][valid, b], "x",
                color="tab:green", ms=3, label="predicted crossing")  # fmt: skip
        ax.plot(pelvis[:, a], pelvis[:, b], "-", color="tab:blue", lw=0.8, label="pelvis")
        if b == 2:
            ax.plot([0, 0], [kin.court.net_bottom_m, kin.court.net_height_m], color="0.3", lw=3)
        else:
            ax.plot([0, 0], [-kin.court.net_half_width_m, kin.court.net_half_width_m], color="0.3")
        ax.set_xlabel("x (m)"), ax.set_ylabel(("x", "y", "z")[b] + " (m)"), ax.set_title(lab)
        ax.legend(loc="upper right", fontsize=7)
    axs[2].plot(t, sp[:, 2], "k-", lw=1, label="true z")
    axs[2].plot(t, est[:, 2], ".", color="tab:orange", ms=2, label="estimate z")
    axs[2].plot(log["pred_cross_t"][valid], log["pred_cross_p"][valid, 2], "x", color="tab:green",
                ms=3, label="predicted crossing (at its t)")  # fmt: skip
    for ts in log["serve_t"]:
        axs[2].axvline(ts, color="0.8", lw=0.8)
    for tc in log["contact_t"][np.isfinite(log["contact_t"])]:
        axs[2].axvline(tc, color="tab:red", lw=0.8)
    axs[2].set_xlabel("t (s)"), axs[2].set_ylabel("z (m)"), axs[2].legend(fontsize=7)
    axs[2].set_title("height (grey: launches, red: racket contacts)")
    fig.suptitle(extent, fontsize=8)
    fig.tight_layout()
    files["shuttle_trajectory"] = out_dir / "shuttle_trajectory.png"
    fig.savefig(files["shuttle_trajectory"], dpi=90)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    contacts = [(k, tc) for k, tc in enumerate(log["contact_t"]) if np.isfinite(tc)]
    if contacts:
        for k, tc in contacts:
            sel = np.nonzero(np.abs(t - tc) <= _CONTACT_WINDOW_S)[0]
            speed = [kin.racket_speed(log["q"][i], log["v"][i]) for i in sel]
            ax.plot(t[sel] - tc, speed, "-o", ms=2, label=f"serve {k + 1} ({log['stroke'][k]})")
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xlabel("t - contact time (s)")
        ax.legend(fontsize=7)
        ax.set_title("racket-centre speed around each contact")
    else:
        stride = max(1, len(t) // 400)
        sel = np.arange(0, len(t), stride)
        ax.plot(t[sel], [kin.racket_speed(log["q"][i], log["v"][i]) for i in sel], "-", lw=1)
        ax.set_xlabel("t (s)")
        ax.set_title("racket-centre speed (no racket contact in this log)")
    ax.set_ylabel("speed (m/s)")
    fig.tight_layout()
    files["racket_speed"] = out_dir / "racket_speed.png"
    fig.savefig(files["racket_speed"], dpi=90)
    plt.close(fig)

    limits = robot_table().effort_limits_Nm()
    fig, axs = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for ax, (sl, name) in zip(axs, ((slice(0, 12), "legs"), (slice(12, 15), "waist"),
                                    (slice(15, 29), "arms"))):  # fmt: skip
        for j in range(sl.start, sl.stop):
            ax.plot(t, log["tau"][:, j], lw=0.8, label=JOINT_NAMES[j].replace("_joint", ""))
        lim = limits[sl].max()
        ax.axhline(lim, color="k", ls="--", lw=0.6), ax.axhline(-lim, color="k", ls="--", lw=0.6)
        ax.set_ylabel(f"{name} torque (N m)")
        ax.legend(fontsize=5, ncol=4, loc="upper right")
    axs[-1].set_xlabel("t (s)")
    fig.suptitle("applied joint torques (dashed: largest effort limit of the group)", fontsize=9)
    fig.tight_layout()
    files["joint_torques"] = out_dir / "joint_torques.png"
    fig.savefig(files["joint_torques"], dpi=90)
    plt.close(fig)

    S = len(log["serve_t"])
    rows = [[str(k + 1), f"{log['serve_t'][k]:.2f}",
             "({:.1f}, {:.1f}, {:.1f})".format(*log["serve_p0"][k]),
             "({:.1f}, {:.1f}, {:.1f})".format(*log["serve_v0"][k]), f"{log['serve_k'][k]:.3f}",
             "-" if not np.isfinite(log["contact_t"][k]) else f"{log['contact_t'][k]:.3f}",
             str(log["stroke"][k]), str(log["outcome"][k])] for k in range(S)]  # fmt: skip
    labels = ["serve", "t (s)", "p0 (m)", "v0 (m/s)", "k (1/m)", "contact t (s)", "stroke",
              "outcome"]  # fmt: skip
    if "striker_plan" in log:  # the model-based striker's plan and its swing's support check
        labels += ["plan", "ZMP out (m)"]
        zmp = log.get("swing_zmp_out", np.full(S, np.nan))
        for k, row in enumerate(rows):
            row += [str(log["striker_plan"][k]),
                    "-" if not np.isfinite(zmp[k]) else f"{zmp[k]:+.2f}"]  # fmt: skip
    fig, ax = plt.subplots(figsize=(9 + 1.5 * (len(labels) > 8), 0.9 + 0.25 * max(S, 1)))
    ax.axis("off")
    if rows:
        tab = ax.table(cellText=rows, colLabels=labels, loc="center", cellLoc="center")
        tab.auto_set_font_size(False)
        tab.set_fontsize(7)
    else:
        ax.text(0.5, 0.5, "no serves in this log", ha="center", va="center")
    ax.set_title(extent, fontsize=7)
    fig.tight_layout()
    files["outcomes"] = out_dir / "outcomes.png"
    fig.savefig(files["outcomes"], dpi=90)
    plt.close(fig)
    return files
