"""Meshcat-free replay of a rally log: a 3-D animation and plots, rendered headless from the log.

    python -m hb_drake.diagrams.replay DIR/rally_log.npz [--out DIR]

Writes into DIR (default: the log's directory):

- ``replay.gif``: the robot's collision primitives (capsules/cylinders as thick segments, spheres
  as dots, boxes as wireframes) placed by forward kinematics of the logged q on a Drake plant
  built from the same MJCF (no simulation), the racket (string-bed ring), the shuttle and its
  trail, the predicted crossing point, the net and the court lines. Frames are the log's samples
  strided to ``rally.replay_fps`` frames per simulated second (at most ``replay_max_frames``);
  the GIF plays at that rate, so it runs in real time.
- ``shuttle_trajectory.png``: side (x-z) and top (x-y) views and height over time of the true
  shuttle, the estimator's estimate and the predicted crossing points.
- ``racket_speed.png``: racket-centre speed (from FK of the logged q, v) within +-0.3 s of each
  contact.
- ``joint_torques.png``: the applied joint torques of legs, waist and arms, with effort limits.
- ``outcomes.png``: the per-serve table (launch, k, contact, stroke, outcome).

A truncated log (a run stopped by Ctrl-C or a crash) renders the same way; the replay prints how
much is there (simulated span, samples, serves launched and decided).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hb_drake.diagrams.rally_log import PENDING, RallyLogError, read_rally_log

os.environ.setdefault("MPLBACKEND", "Agg")

_CONTACT_WINDOW_S = 0.3
_TRAIL_S = 0.6
_EMPTY = np.zeros(0)  # (matplotlib's 3-D lines need arrays, not lists, to mask NaN)


@dataclass(frozen=True)
class ReplayResult:
    """What :func:`render_replay` wrote and how much of the rally the log held."""

    out_dir: Path
    files: dict[str, Path]
    extent: str
    seconds: float


def describe_extent(log: dict, summary: dict | None = None) -> str:
    """One line saying how much of the rally ``log`` holds."""
    t = log["t"]
    S = len(log["serve_t"])
    decided = int(np.sum(log["outcome"] != PENDING)) if S else 0
    contacts = int(np.sum(np.isfinite(log["contact_t"]))) if S else 0
    if len(t) == 0:
        span = "no time samples"
    else:
        rate = f", {(len(t) - 1) / (t[-1] - t[0]):.0f} Hz" if len(t) > 1 and t[-1] > t[0] else ""
        span = f"t = {t[0]:.2f} .. {t[-1]:.2f} s ({len(t)} samples{rate})"
    planned = ""
    if summary and "serves_planned" in summary:
        planned = f" of {summary['serves_planned']} planned"
        if not summary.get("complete", True):
            planned += f" (run stopped early: {summary.get('stopped_by', 'unknown')})"
    return (f"log holds {span}; {S} serve(s) launched{planned}, {decided} decided, "
            f"{contacts} with a racket contact")  # fmt: skip


def _read_summary(log_path: Path) -> dict | None:
    p = log_path.with_name("summary.json")
    if p.is_file():
        try:
            return json.loads(p.read_text())
        except (OSError, json.JSONDecodeError):
            return None
    return None


class _Kinematics:
    """A Drake plant of the logged robot for FK (no simulation): primitives and racket."""

    def __init__(self, q_names, config=None):
        from pydrake.geometry import Box, Capsule, Cylinder, Role, Sphere
        from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
        from pydrake.systems.framework import DiagramBuilder

        from hb_drake.config import load_config
        from hb_drake.models.drake_plant import add_g1_racket

        cfg = config if config is not None else load_config()
        builder = DiagramBuilder()
        plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=cfg.sim.time_step_s),
                                      builder)  # fmt: skip
        self.handles = add_g1_racket(plant, sg, cfg)
        plant.Finalize()
        self.plant = plant
        self.ctx = plant.CreateDefaultContext()
        inst = self.handles.model_instance
        names = plant.GetPositionNames(inst, add_model_instance_prefix=False)
        missing = [n for n in q_names if n not in names]
        if missing:
            raise RallyLogError(f"log q_names not in the model: {missing[:5]}")
        local = plant.GetPositionsFromArray(inst, np.arange(plant.num_positions(), dtype=float))
        self.q_cols = np.array([int(local[names.index(n)]) for n in q_names])
        vnames = plant.GetVelocityNames(inst, add_model_instance_prefix=False)
        vlocal = plant.GetVelocitiesFromArray(inst, np.arange(plant.num_velocities(), dtype=float))
        robot_v = [i for i, n in enumerate(vnames) if not n.startswith("shuttle")]
        self.v_cols = np.array([int(vlocal[i]) for i in robot_v])
        self.q0 = plant.GetPositions(self.ctx).copy()
        # Robot + racket collision primitives, in their body frames.
        insp = sg.model_inspector()
        skip = {self.handles.shuttle.index()}
        self.segments, self.spheres, self.boxes, self.rings = [], [], [], []
        for gid in insp.GetAllGeometryIds(Role.kProximity):
            body = plant.GetBodyFromFrameId(insp.GetFrameId(gid))
            if body is None or body.index() in skip or body.model_instance() != inst:
                continue
            shape = insp.GetShape(gid)
            X_BG = insp.GetPoseInFrame(gid)
            R, p = X_BG.rotation().matrix(), X_BG.translation()
            if isinstance(shape, (Capsule, Cylinder)):
                r, L = shape.radius(), shape.length()
                if isinstance(shape, Cylinder) and L < r:  # a flat disc: the string bed
                    ang = np.linspace(0, 2 * np.pi, 17)
                    ring = np.stack([r * np.cos(ang), r * np.sin(ang), 0 * ang], 1)
                    self.rings.append((body, (R @ ring.T).T + p))
                else:
                    ends = np.array([p - R[:, 2] * L / 2, p + R[:, 2] * L / 2])
                    self.segments.append((body, ends, r))
            elif isinstance(shape, Sphere):
                self.spheres.append((body, p, shape.radius()))
            elif isinstance(shape, Box):
                h = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
                corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1)
                                    for sz in (-1, 1)]) * h  # fmt: skip
                self.boxes.append((body, (R @ corners.T).T + p))
        self.court = cfg.court

    def set_q(self, q: np.ndarray) -> None:
        q_full = self.q0.copy()
        q_full[self.q_cols] = q
        self.plant.SetPositions(self.ctx, q_full)

    def racket_speed(self, q: np.ndarray, v: np.ndarray) -> float:
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            return float("nan")  # a series lost to a truncated file
        self.set_q(q)
        v_full = np.zeros(self.plant.num_velocities())
        v_full[self.v_cols] = v
        self.plant.SetVelocities(self.ctx, v_full)
        V = self.plant.EvalBodySpatialVelocityInWorld(self.ctx, self.handles.racket)
        return float(np.linalg.norm(V.translational()))

    def primitives_W(self, q: np.ndarray):
        """(segments (n,2,3), widths (n,), sphere centres (m,3), box edges, rings) in W."""
        self.set_q(q)
        pose = {}

        def X(body):
            if body.index() not in pose:
                Xb = self.plant.EvalBodyPoseInWorld(self.ctx, body)
                pose[body.index()] = (Xb.rotation().matrix(), Xb.translation())
            return pose[body.index()]

        segs, widths = [], []
        for body, ends, r in self.segments:
            R, p = X(body)
            segs.append((R @ ends.T).T + p)
            widths.append(r)
        edges = []
        for body, corners in self.boxes:
            R, p = X(body)
            c = (R @ corners.T).T + p
            for i in range(8):
                for j in range(i + 1, 8):
                    if bin(i ^ j).count("1") == 1:
                        edges.append(np.array([c[i], c[j]]))
        spheres = np.array([X(b)[0] @ c + X(b)[1] for b, c, _ in self.spheres]).reshape(-1, 3)
        rings = [(X(b)[0] @ pts.T).T + X(b)[1] for b, pts in self.rings]
        return np.array(segs).reshape(-1, 2, 3), np.array(widths), spheres, edges, rings


def _frame_indices(t: np.ndarray, fps: float, max_frames: int) -> np.ndarray:
    if len(t) == 0:
        return np.zeros(0, dtype=int)
    span = t[-1] - t[0]
    n = int(min(max_frames, max(1, np.floor(span * fps) + 1)))
    times = t[0] + np.arange(n) * (span / max(n - 1, 1))
    return np.unique(np.clip(np.searchsorted(t, times), 0, len(t) - 1))


def _court_lines(ax, court, clip: bool = False) -> None:
    """Singles lines of both halves and the net outline (densely sampled so that a clipped
    close-up view still shows the parts inside its limits)."""
    x0, x1, y0, y1 = court.landing_region_C()

    def poly(xs, ys, zs, **kw):
        pts = np.array([xs, ys, zs], dtype=float).T
        dense = np.concatenate([np.linspace(a, b, 40, endpoint=False) for a, b in
                                zip(pts[:-1], pts[1:])] + [pts[-1:]])  # fmt: skip
        ax.plot(*dense.T, axlim_clip=clip, **kw)

    for xa, xb in ((x0, x1), (-x1, -x0)):
        poly([xa, xb, xb, xa, xa], [y0, y0, y1, y1, y0], [0] * 5, color="0.6", lw=0.8)
    w, zt, zb = court.net_half_width_m, court.net_height_m, court.net_bottom_m
    poly([0, 0, 0, 0, 0], [-w, w, w, -w, -w], [zb, zb, zt, zt, zb], color="0.3", lw=1.0)


def render_animation(log: dict, path: Path, kin: _Kinematics, *, fps: float,
                     max_frames: int) -> int:  # fmt: skip
    """Write the 3-D animation as a GIF; returns the number of frames.

    The static scene (axes, court, net) is drawn once and the moving artists are blitted over
    it each frame (matplotlib's blitting, with the 3-D projection fixed after the first draw),
    so a frame costs a few milliseconds; frames go straight to Pillow's GIF writer.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Line3DCollection
    from PIL import Image

    t = log["t"]
    idx = _frame_indices(t, fps, max_frames)
    names = log["q_names"].tolist()
    base_xy = log["q"][0, [names.index("pelvis_x"), names.index("pelvis_y")]]
    fig = plt.figure(figsize=(10.0, 4.6), dpi=72)
    views = [  # (limits, box aspect, zoom, view): the court, and a close-up around the robot
        (((-4.5, 5.0), (-3.0, 3.0), (0.0, 3.0)), (9.5, 6.0, 3.0), 1.25, (18, -60)),
        (((base_xy[0] - 1.0, base_xy[0] + 1.4), (base_xy[1] - 1.2, base_xy[1] + 1.2), (0.0, 2.4)),
         (2.4, 2.4, 2.4), 1.0, (12, -35)),
    ]  # fmt: skip
    segs0, widths, _, edges0, _ = kin.primitives_W(log["q"][idx[0]])
    panels = []
    for k, (lims, aspect, zoom, (elev, azim)) in enumerate(views):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        ax.set_xlim(*lims[0]), ax.set_ylim(*lims[1]), ax.set_zlim(*lims[2])
        ax.set_box_aspect(aspect, zoom=zoom)
        ax.set_xlabel("x (m)"), ax.set_ylabel("y (m)"), ax.set_zlabel("z (m)")
        ax.view_init(elev=elev, azim=azim)
        clip = k == 1  # the close-up hides what lies outside its limits
        _court_lines(ax, kin.court, clip)
        scale = 160 if k == 0 else 420  # capsule radius (m) -> line width (pt) in each view
        art = {"body": Line3DCollection(segs0, linewidths=np.clip(widths * scale, 1.0, 14.0),
                                        colors="tab:blue"),
               "boxes": Line3DCollection(edges0 or [np.zeros((2, 3))], linewidths=0.8,
                                         colors="tab:blue")}  # fmt: skip
        ax.add_collection3d(art["body"], autolim=False)
        ax.add_collection3d(art["boxes"], autolim=False)
        (art["spheres"],) = ax.plot([], [], [], "o", color="tab:blue", ms=3 if k == 0 else 6)
        (art["ring"],) = ax.plot([], [], [], "-", color="tab:red", lw=1.5 if k == 0 else 2.5)
        (art["shuttle"],) = ax.plot([], [], [], "o", color="k", ms=4 if k == 0 else 6,
                                   axlim_clip=clip)
        (art["trail"],) = ax.plot([], [], [], "-", color="0.2", lw=0.8, axlim_clip=clip)
        (art["cross"],) = ax.plot([], [], [], "x", color="tab:green", ms=7, mew=2,
                                 axlim_clip=clip)
        for a in art.values():
            a.set_animated(True)
        panels.append((ax, art))
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.93, wspace=0.0)
    title = fig.text(0.5, 0.96, "", ha="center", va="center", fontsize=11)
    title.set_animated(True)
    fig.canvas.draw()  # the static scene; fixes each ax.M, the projection the blits use
    background = fig.canvas.copy_from_bbox(fig.bbox)
    serve_t, outcome = log["serve_t"], log["outcome"]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    trail_n = max(1, int(_TRAIL_S / max(dt, 1e-6)))
    frames = []
    for i in idx:
        segs, _, spheres, edges, rings = kin.primitives_W(log["q"][i])
        p = log["shuttle_p"][i]
        lo = max(0, i - trail_n)
        s = int(np.searchsorted(serve_t, t[i], side="right")) - 1
        if s >= 0:  # the trail never reaches back before the current serve's launch
            lo = max(lo, int(np.searchsorted(t, serve_t[s])))
        tr = log["shuttle_p"][lo:i + 1]
        c = log["pred_cross_p"][i] if log["pred_valid"][i] > 0.5 else None
        fig.canvas.restore_region(background)
        for ax, art in panels:
            art["body"].set_segments(segs)
            art["boxes"].set_segments(edges or [np.zeros((2, 3))])
            art["spheres"].set_data_3d(*spheres.T)
            if rings:
                art["ring"].set_data_3d(*rings[0].T)
            art["shuttle"].set_data_3d(*(np.array([x]) for x in p))
            art["trail"].set_data_3d(tr[:, 0], tr[:, 1], tr[:, 2])
            if c is not None:
                art["cross"].set_data_3d(*(np.array([x]) for x in c))
            else:
                art["cross"].set_data_3d(_EMPTY, _EMPTY, _EMPTY)
            for a in art.values():
                if hasattr(a, "do_3d_projection"):
                    a.do_3d_projection()
                ax.draw_artist(a)
        label = f"serve {s + 1}: {outcome[s]}" if s >= 0 else "before the first serve"
        title.set_text(f"t = {t[i]:5.2f} s   {label}")
        fig.draw_artist(title)
        frames.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()))
    plt.close(fig)
    span = t[idx[-1]] - t[idx[0]] if len(idx) > 1 else 1.0
    duration_ms = max(20, int(round(1000.0 * span / max(len(idx) - 1, 1))))
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=duration_ms, loop=0,
                   optimize=False)  # fmt: skip
    return len(idx)


def _serve_breaks(log: dict, series: np.ndarray) -> np.ndarray:
    """``series`` with NaN rows at each launch so lines do not join one serve to the next."""
    out = np.asarray(series, dtype=float).copy()
    for ts in log["serve_t"]:
        i = int(np.searchsorted(log["t"], ts))
        if 0 < i < len(out):
            out[i - 1] = np.nan
    return out


def render_plots(log: dict, out_dir: Path, kin: _Kinematics, extent: str) -> dict[str, Path]:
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
    fig, ax = plt.subplots(figsize=(9, 0.9 + 0.25 * max(S, 1)))
    ax.axis("off")
    if rows:
        tab = ax.table(cellText=rows, colLabels=["serve", "t (s)", "p0 (m)", "v0 (m/s)", "k (1/m)",
                                                 "contact t (s)", "stroke", "outcome"],
                       loc="center", cellLoc="center")  # fmt: skip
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


def render_replay(log_path: str | Path, out_dir: str | Path | None = None, *, config=None,
                  fps: float | None = None, max_frames: int | None = None,
                  animation: bool = True) -> ReplayResult:  # fmt: skip
    """Render the animation and the plots of a rally log (no simulation).

    Args:
        log_path: the ``rally_log.npz``.
        out_dir: where to write (default: the log's directory).
        config: ``HbConfig`` for the court and model (default: the run's ``summary.json``
            config next to the log if readable, else the default config).
        fps, max_frames: animation sampling (default ``config.rally``).
        animation: False renders only the PNG figures.
    """
    start = time.perf_counter()
    log_path = Path(log_path)
    log, note = read_rally_log(log_path)
    summary = _read_summary(log_path)
    if config is None:
        from hb_drake.config import load_config

        config = load_config()
        if summary and isinstance(summary.get("config"), dict):
            try:
                config = load_config(overrides=summary["config"])
            except Exception:  # noqa: BLE001 - an unreadable embedded config: fall back
                pass
    extent = describe_extent(log, summary) + (f" [{note}]" if note else "")
    out = Path(out_dir) if out_dir is not None else log_path.parent
    out.mkdir(parents=True, exist_ok=True)
    kin = _Kinematics(log["q_names"].tolist(), config)
    files = {}
    if len(log["t"]) == 0:
        raise RallyLogError(f"{log_path}: {extent}; nothing to render")
    if animation:
        files["animation"] = out / "replay.gif"
        render_animation(log, files["animation"], kin,
                         fps=fps or config.rally.replay_fps,
                         max_frames=max_frames or config.rally.replay_max_frames)  # fmt: skip
    files.update(render_plots(log, out, kin, extent))
    return ReplayResult(out, files, extent, time.perf_counter() - start)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hb_drake.diagrams.replay",
                                description="Render a rally log (GIF + plots), headless.")
    p.add_argument("log", help="path of a rally_log.npz")
    p.add_argument("--out", default=None, help="output directory (default: the log's directory)")
    p.add_argument("--no-animation", action="store_true", help="only the PNG plots")
    args = p.parse_args(argv)
    try:
        res = render_replay(args.log, args.out, animation=not args.no_animation)
    except RallyLogError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(res.extent)
    for name, path in res.files.items():
        print(f"{name}: {path}")
    print(f"rendered in {res.seconds:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
