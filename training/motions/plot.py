"""Plot one clip: joint angles over time with the hit frames marked, root height, racket path."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from training.motions.clip import MotionClip


def plot_clip(clip: MotionClip, out_path: str | Path | None = None):
    """Draw ``clip`` (matplotlib, Agg backend); save a PNG when ``out_path`` is given.

    Returns:
        The matplotlib Figure.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hb_drake.models.robot_table import JOINT_NAMES
    from training.motions.forward_kinematics import racket_pose_C, racket_velocity_C

    t = clip.times_s
    t_hit = [t[i] for i in clip.hit_frames]
    p_R, _ = racket_pose_C(clip)
    speed = np.linalg.norm(racket_velocity_C(clip), axis=1)

    fig = plt.figure(figsize=(13, 9), layout="constrained")
    grid = fig.add_gridspec(3, 2)
    groups = [("legs", range(0, 12)), ("waist", range(12, 15)),
              ("left arm", range(15, 22)), ("right arm", range(22, 29))]  # fmt: skip
    axes = [fig.add_subplot(grid[r, c]) for r, c in ((0, 0), (0, 1), (1, 0), (1, 1))]
    for ax, (title, idx) in zip(axes, groups):
        for j in idx:
            ax.plot(t, clip.joint_pos_rad[:, j], lw=1, label=JOINT_NAMES[j].replace("_joint", ""))
        ax.set_title(f"{title} joint angles (rad)")
        ax.legend(fontsize=6, ncol=2, loc="upper right")
    ax_h = fig.add_subplot(grid[2, 0])
    ax_h.plot(t, clip.root_pos_C_m[:, 2], label="pelvis height (m)")
    ax_h.plot(t, p_R[:, 2], label="racket centre height (m)")
    ax_h.plot(t, speed, label="racket centre speed (m/s)", ls="--")
    if clip.foot_planted is not None:
        ax_h.fill_between(t, 0, 0.1 * clip.foot_planted[:, 0], step="mid", alpha=0.3,
                          label="left planted")  # fmt: skip
        ax_h.fill_between(t, 0, -0.1 * clip.foot_planted[:, 1], step="mid", alpha=0.3,
                          label="right planted")  # fmt: skip
    ax_h.legend(fontsize=7)
    ax_h.set_xlabel("time (s)")
    for ax in [*axes, ax_h]:
        for th in t_hit:
            ax.axvline(th, color="k", ls=":", lw=1)
    ax_p = fig.add_subplot(grid[2, 1])
    ax_p.plot(p_R[:, 0], p_R[:, 2], label="racket centre (x, z)")
    ax_p.plot(p_R[:, 1], p_R[:, 2], label="racket centre (y, z)", alpha=0.6)
    for i in clip.hit_frames:
        ax_p.plot(p_R[i, 0], p_R[i, 2], "k*", ms=10)
        ax_p.plot(p_R[i, 1], p_R[i, 2], "k*", ms=10, alpha=0.6)
    ax_p.set_xlabel("court x or y (m)")
    ax_p.set_ylabel("z (m)")
    ax_p.set_aspect("equal", adjustable="datalim")
    ax_p.legend(fontsize=7)
    ax_p.set_title("racket centre path (* = hit)")
    fig.suptitle(f"{clip.name} ({clip.label}, {clip.num_frames} frames at {clip.fps:g} Hz, "
                 f"hits at {', '.join(f'{x:.2f}' for x in t_hit)} s)")  # fmt: skip
    if out_path is not None:
        fig.savefig(out_path, dpi=90)
    return fig
