"""Replay of a rally log, rendered headless from the log alone (no simulation).

    python -m hb_drake.diagrams.replay DIR/rally_log.npz [--out DIR] [--fps F] [--t0 S --t1 S]

Writes into DIR (default: the log's directory):

- ``replay.mp4`` (H.264) and ``replay.gif``: the rally rendered by Drake's ``RenderEngineVtk``
  (EGL backend, no display needed) from a court camera and a robot close-up, the robot in the
  robot table's colours, the shuttle and its trail, the predicted crossing (a green disc in the
  crossing plane, while the estimator's prediction is valid), the net and the singles lines
  (:mod:`hb_drake.diagrams.replay_scene`, :mod:`hb_drake.diagrams.replay_render`). Frames are
  the log's samples at ``--fps`` per simulated second (default ``rally.replay_fps``; at most
  ``--max-frames``, default ``rally.replay_max_frames``, with the frame rate lowered to match),
  so both files play in real time. Where EGL cannot render, the command says why and falls
  back to the matplotlib wireframe ``replay.gif`` (:mod:`hb_drake.diagrams.replay_wireframe`).
- ``shuttle_trajectory.png``, ``racket_speed.png``, ``joint_torques.png``, ``outcomes.png``
  (:mod:`hb_drake.diagrams.replay_plots`).

A truncated log (a run stopped by Ctrl-C or a crash, or a file cut short) renders the same way;
the replay prints how much is there (simulated span, samples, serves launched and decided).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hb_drake.diagrams.rally_log import (
    OPTIONAL_SERIES_KEYS, PENDING, SERIES_KEYS, RallyLogError, read_rally_log,
)  # fmt: skip

os.environ.setdefault("MPLBACKEND", "Agg")

RENDERERS = ("auto", "vtk", "matplotlib")


@dataclass(frozen=True)
class ReplayResult:
    """What :func:`render_replay` wrote and how much of the rally the log held."""

    out_dir: Path
    files: dict[str, Path]
    extent: str
    seconds: float
    renderer: str = "none"  # "vtk", "matplotlib" or "none" (no animation)
    frames: int = 0
    seconds_per_frame: float = float("nan")  # the animation's render cost
    notes: list[str] = field(default_factory=list)  # e.g. why the renderer fell back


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


def select_window(log: dict, t0_s: float | None, t1_s: float | None) -> dict:
    """The log's time series restricted to t0_s <= t <= t1_s (the serve table is kept whole);
    refuses an empty window."""
    if t0_s is None and t1_s is None:
        return log
    t = log["t"]
    lo = -np.inf if t0_s is None else float(t0_s)
    hi = np.inf if t1_s is None else float(t1_s)
    keep = (t >= lo) & (t <= hi)
    if not np.any(keep):
        raise RallyLogError(f"no samples in the window [{lo}, {hi}] s (the log holds "
                            f"{t[0]:.2f} .. {t[-1]:.2f} s)" if len(t) else "the log is empty")
    return {k: (v[keep] if k in SERIES_KEYS + OPTIONAL_SERIES_KEYS else v) for k, v in log.items()}


def render_replay(log_path: str | Path, out_dir: str | Path | None = None, *, config=None,
                  fps: float | None = None, max_frames: int | None = None,
                  animation: bool = True, renderer: str = "auto", window_s=(None, None),
                  scale: float = 1.0, shadows: bool = False, progress: bool | None = None,
                  plots: bool = True, still_s: float | None = None) -> ReplayResult:  # fmt: skip
    """Render the animation and the plots of a rally log (no simulation).

    Args:
        log_path: the ``rally_log.npz``.
        out_dir: where to write (default: the log's directory).
        config: ``HbConfig`` for the court and model (default: the run's ``summary.json``
            config next to the log if readable, else the default config).
        fps, max_frames: animation sampling (default ``config.rally``).
        animation: False renders only the PNG figures.
        renderer: "vtk" (Drake's RenderEngineVtk with EGL: MP4 + GIF; RuntimeError where EGL
            cannot render), "matplotlib" (the wireframe GIF), or "auto": vtk where EGL renders
            here, else matplotlib (said on stderr and in ``notes``).
        window_s: (t0, t1) simulated-time window to animate (None: that end of the log).
        scale: image size of the vtk frames (1: 1504 x 544 px).
        shadows: shadow mapping in the vtk frames (about 2x the render cost).
        progress: a progress bar over the frames (default: when stderr is a terminal).
        plots: False skips the PNG figures.
        still_s: also write the vtk frame at this time as ``replay_still.png`` (lossless).
    """
    if renderer not in RENDERERS:
        raise ValueError(f"renderer must be one of {RENDERERS}, got {renderer!r}")
    start = time.perf_counter()
    if progress is None:
        progress = sys.stderr.isatty()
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
    if len(log["t"]) == 0:
        raise RallyLogError(f"{log_path}: {extent}; nothing to render")
    out = Path(out_dir) if out_dir is not None else log_path.parent
    out.mkdir(parents=True, exist_ok=True)
    fps = float(fps or config.rally.replay_fps)
    max_frames = int(max_frames or config.rally.replay_max_frames)
    files, notes = {}, []
    used, frames, per_frame = "none", 0, float("nan")
    kinematics = []  # built once, on first use (the plots and the wireframe share it)

    def kin():
        from hb_drake.diagrams.replay_wireframe import Kinematics

        if not kinematics:
            kinematics.append(Kinematics(log["q_names"].tolist(), config))
        return kinematics[0]

    if animation:
        shown = select_window(log, *window_s)
        used = renderer
        if renderer != "matplotlib":
            from hb_drake.diagrams.replay_render import egl_unavailable_reason

            reason = egl_unavailable_reason()
            if reason is not None and renderer == "vtk":  # asked for: refuse, do not crash
                raise RuntimeError(f"EGL unavailable: {reason}")
            used = "vtk" if reason is None else "matplotlib"
            if reason is not None:
                notes.append(f"EGL unavailable ({reason}); falling back to the matplotlib "
                             f"wireframe (replay.gif only)")  # fmt: skip
                print(notes[-1], file=sys.stderr)  # every caller (the rally too) says so
        if used == "vtk":
            from hb_drake.diagrams.replay_render import render_video

            video = render_video(shown, out, config, fps=fps, max_frames=max_frames,
                                 scale=scale, shadows=shadows, progress=progress)  # fmt: skip
            files["video"], files["animation"] = video.mp4, video.gif
            frames, per_frame = video.frames, video.seconds_per_frame
            if still_s is not None:
                from hb_drake.diagrams.replay_render import render_still

                files["still"] = render_still(log, out / "replay_still.png", config, still_s,
                                              scale=scale, shadows=shadows)  # fmt: skip
        else:
            if still_s is not None:
                notes.append("no still frame: the wireframe renderer writes only replay.gif")
            from hb_drake.diagrams.replay_wireframe import render_animation

            files["animation"] = out / "replay.gif"
            t_anim = time.perf_counter()
            frames = render_animation(shown, files["animation"], kin(), fps=fps,
                                      max_frames=max_frames)  # fmt: skip
            per_frame = (time.perf_counter() - t_anim) / max(frames, 1)
    if plots:
        from hb_drake.diagrams.replay_plots import render_plots

        files.update(render_plots(log, out, kin(), extent))
    return ReplayResult(out, files, extent, time.perf_counter() - start, used, frames,
                        per_frame, notes)  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hb_drake.diagrams.replay",
                                description="Render a rally log headless: an MP4 + GIF with "
                                            "Drake's renderer (EGL), and plots.")  # fmt: skip
    p.add_argument("log", help="path of a rally_log.npz")
    p.add_argument("--out", default=None, help="output directory (default: the log's directory)")
    p.add_argument("--config", default=None,
                   help="YAML merged over the default config (default: the run's own config)")
    p.add_argument("--fps", type=float, default=None,
                   help="frames per simulated second (default rally.replay_fps)")
    p.add_argument("--max-frames", type=int, default=None,
                   help="cap on frames (default rally.replay_max_frames; longer logs stride)")
    p.add_argument("--t0", type=float, default=None, help="animate from this time (s)")
    p.add_argument("--t1", type=float, default=None, help="animate up to this time (s)")
    p.add_argument("--renderer", choices=RENDERERS, default="auto",
                   help="vtk (EGL), matplotlib (wireframe GIF), auto (default: vtk if EGL works)")
    p.add_argument("--scale", type=float, default=1.0,
                   help="vtk frame size factor (1: 1504 x 544 px)")
    p.add_argument("--shadows", action="store_true", help="shadow mapping (about 2x slower)")
    p.add_argument("--still", type=float, default=None, metavar="T",
                   help="also write the frame at time T (s) as replay_still.png")
    p.add_argument("--no-animation", action="store_true", help="only the PNG plots")
    p.add_argument("--no-plots", action="store_true", help="only the animation")
    args = p.parse_args(argv)
    try:
        config = None
        if args.config is not None:
            from hb_drake.config import load_config

            config = load_config(args.config)
        if args.fps is not None and not 0.5 <= args.fps <= 120.0:
            raise ValueError(f"--fps must be in [0.5, 120], got {args.fps}")
        if args.max_frames is not None and args.max_frames < 2:
            raise ValueError(f"--max-frames must be >= 2, got {args.max_frames}")
        if not 0.1 <= args.scale <= 4.0:
            raise ValueError(f"--scale must be in [0.1, 4], got {args.scale}")
        res = render_replay(args.log, args.out, config=config, fps=args.fps,
                            max_frames=args.max_frames, animation=not args.no_animation,
                            renderer=args.renderer, window_s=(args.t0, args.t1),
                            scale=args.scale, shadows=args.shadows, progress=True,
                            plots=not args.no_plots, still_s=args.still)  # fmt: skip
    except (RallyLogError, ValueError, OSError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(res.extent)
    if res.frames:
        print(f"animation: {res.frames} frames ({res.renderer}), "
              f"{1000.0 * res.seconds_per_frame:.0f} ms per frame")
    for name, path in res.files.items():
        if path is not None:
            print(f"{name}: {path}")
    print(f"rendered in {res.seconds:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
