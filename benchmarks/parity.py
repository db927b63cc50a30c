"""Sim-to-sim parity figures: the same initial state and joint targets in Drake and
MuJoCo; each figure is measured in this run (``rigs.parity.scenarios``)."""

from __future__ import annotations

import itertools
import os
from pathlib import Path

import numpy as np
from tqdm import tqdm

from benchmarks.registry import Figure, benchmark
from hb_drake.config import load_config
from hb_drake.models.robot_table import robot_table
from rigs.parity import scenarios


@benchmark("parity")
def run(config_path: str | None = None) -> list[Figure]:
    cfg = load_config(config_path)
    figs: list[Figure] = []
    flights = [(8.0, 75.0), (18.0, 50.0), (30.0, 50.0)]
    for (speed, elev), k in tqdm(list(itertools.product(flights, (0.15, 0.30))), desc="flight"):
        r = scenarios.free_flight(cfg, speed, k, elevation_deg=elev)
        figs.append(Figure(f"flight {speed:.0f} m/s k={k}: max |p_drake - p_mujoco|",
                           1000 * r.max_engine_gap_m, "mm", "bound 5 mm, 1.5 s"))  # fmt: skip
        figs.append(Figure(f"flight {speed:.0f} m/s k={k}: max |p_engine - p_law|",
                           1000 * max(r.max_drake_vs_law_m, r.max_mujoco_vs_law_m), "mm",
                           "both engines vs the step law hb_drake.physics.flight"))  # fmt: skip
    cases = list(itertools.product((5.0, 10.0, 15.0, 20.0, 25.0, 30.0), (0.0, 20.0, 40.0, 60.0),
                                   (1.0, -1.0)))  # fmt: skip
    res = [scenarios.impact(cfg, s, a, side) for s, a, side in tqdm(cases, desc="impacts")]
    figs += [
        Figure("impacts: cases", len(res), "", "5-30 m/s x 0-60 deg x both faces"),
        Figure("impacts: max exit-speed gap Drake vs MuJoCo",
               100 * max(r.speed_gap_rel for r in res), "%", "bound 5 %"),
        Figure("impacts: max exit-direction gap Drake vs MuJoCo",
               max(r.direction_gap_deg for r in res), "deg", "bound 3 deg"),
        Figure("impacts: max exit-speed gap engines vs model",
               100 * max(r.speed_vs_model_rel for r in res), "%",
               "model on the launch state; 1.5 steps of flight before the hit"),
        Figure("impacts: max exit-direction gap engines vs model",
               max(r.direction_vs_model_deg for r in res), "deg"),
        Figure("impacts: hits per impact (max over cases, both engines)",
               max(max(r.hits_drake, r.hits_mujoco) for r in res), "", "1 = no riding"),
    ]  # fmt: skip
    for t in (0.65, 0.70, 0.75):
        sw = scenarios.swing_impact(cfg, t_after_stance_s=t)
        figs += [
            Figure(f"swing impact t={sw.t_hit_s:.2f} s: racket speed Drake / MuJoCo",
                   sw.racket_speed_drake_mps, "m/s", f"MuJoCo {sw.racket_speed_mujoco_mps:.3f}"),
            Figure("  exit-speed gap Drake vs MuJoCo", 100 * sw.speed_gap_rel, "%", "bound 5 %"),
            Figure("  exit-direction gap Drake vs MuJoCo", sw.direction_gap_deg, "deg",
                   "bound 3 deg"),
        ]  # fmt: skip
    st = scenarios.stance_swing(cfg)
    plot = _plot_stance_swing(st, Path(os.environ.get("HB_PARITY_PLOT_DIR", "runs/parity")))
    figs += [
        Figure("stance 5 s + forehand 2 s: joint RMS Drake vs MuJoCo (swing)",
               st.joint_rms_rad, "rad", "bound 0.05 rad"),
        Figure(f"  worst joint RMS ({st.worst_joint})", st.worst_joint_rms_rad, "rad"),
        Figure("  max base position gap (whole run)", 100 * st.base_max_gap_m, "cm",
               "bound 2 cm"),
        Figure("  base gap at the end of the stance", 1000 * st.base_gap_end_of_stance_m, "mm"),
        Figure("  pelvis height end of stance, Drake - MuJoCo",
               1000 * (st.pelvis_z_drake_m - st.pelvis_z_mujoco_m), "mm",
               "contact calibrated to MuJoCo's static penetration"),
        Figure("  arm tracking RMS |q - q_d| in Drake (swing)", st.tracking_rms_drake_rad, "rad",
               f"plot: {plot}"),
    ]  # fmt: skip
    tg = scenarios.table_gain_stance(cfg)
    figs += [
        Figure("table 10 Hz gains, PD-only stance: falls at, Drake / MuJoCo",
               tg.fall_time_drake_s, "s", f"MuJoCo {tg.fall_time_mujoco_s:.2f} s (pelvis < 0.6 m)"),
        Figure("  joint RMS Drake vs MuJoCo over 0-0.5 s / 0-1 s", tg.joint_rms_first_half_s_rad,
               "rad", f"{tg.joint_rms_first_s_rad:.4f} rad over 0-1 s"),
        Figure("  joint RMS over 0-2.5 s (the fall included)", tg.joint_rms_whole_rad, "rad"),
        Figure("  base gap at 1 s / at 2.5 s", 100 * tg.base_gap_at_1s_m, "cm",
               f"{100 * tg.base_gap_end_m:.1f} cm at 2.5 s"),
    ]  # fmt: skip
    fs = scenarios.foot_slide(cfg)
    table = robot_table()
    figs += [
        Figure("foot slide onset (per foot), Drake", fs.slide_force_drake_N, "N",
               f"Coulomb mu M g / 2 = {fs.coulomb_force_N:.1f} N"),
        Figure("foot slide onset (per foot), MuJoCo", fs.slide_force_mujoco_N, "N"),
        Figure("foot slide onset gap", 100 * fs.gap_rel, "%", "bound 10 %"),
        Figure("foot creep below 75 % of the limit, Drake", 1000 * fs.creep_drake_mps, "mm/s"),
        Figure("foot creep below 75 % of the limit, MuJoCo", 1000 * fs.creep_mujoco_mps, "mm/s",
               f"soft friction ({table.friction_cone} cone, impratio {table.impratio:g})"),
    ]  # fmt: skip
    assert np.isfinite([f.value for f in figs]).all()
    return figs


def _plot_stance_swing(st, out_dir: Path) -> Path:
    """Right-arm and waist joints in both engines over the swing, and their difference."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hb_drake.models import JOINT_NAMES

    names = ["waist_yaw_joint", "right_shoulder_pitch_joint", "right_shoulder_roll_joint",
             "right_shoulder_yaw_joint", "right_elbow_joint",
             "right_wrist_pitch_joint"]  # fmt: skip
    idx = [JOINT_NAMES.index(n) for n in names]
    w = st.times_s > st.times_s[-1] - 2.0
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for i, n in zip(idx, names):
        (line,) = ax0.plot(st.times_s[w], st.q_drake[w, i], label=n.replace("_joint", ""))
        ax0.plot(st.times_s[w], st.q_mujoco[w, i], "--", color=line.get_color())
        ax1.plot(st.times_s[w], 1000 * (st.q_drake[w, i] - st.q_mujoco[w, i]),
                 color=line.get_color())  # fmt: skip
    ax0.set_ylabel("joint angle (rad)\nsolid Drake, dashed MuJoCo")
    ax0.legend(fontsize=7, ncol=2)
    ax1.set_ylabel("Drake - MuJoCo (mrad)")
    ax1.set_xlabel("time (s)")
    ax0.set_title(f"forehand after a 5 s stance: joint RMS {1000 * st.joint_rms_rad:.2f} mrad, "
                  f"base gap max {100 * st.base_max_gap_m:.2f} cm")  # fmt: skip
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "stance_swing.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
