"""Render a rally log with Drake's RenderEngineVtk (EGL, headless) into an MP4 and a GIF.

Each frame poses :class:`~hb_drake.diagrams.replay_scene.ReplayScene` from one logged sample
and renders the court view and the robot close-up side by side (1504 x 544 px at scale 1), with
a caption (time, serve, outcome). Frames are sampled at ``fps`` per simulated second (fewer when
``max_frames`` caps them, with the frame rate lowered to match), so both files play in real time.

- ``replay.mp4``: H.264 (libx264, yuv420p) through imageio-ffmpeg's bundled ffmpeg.
- ``replay.gif``: the same frames at ``gif_scale`` of the size (Pillow).

Both are written to a temporary name and moved into place when complete, so a stopped render
never leaves a half file under the final name.

EGL: a renderer that cannot open an EGL display ends the process (VTK segfaults), so
:func:`egl_unavailable_reason` first renders one tiny image in a child process
(``python -m hb_drake.diagrams.replay_render --probe``) and reports why it failed.
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

TRAIL_S = 0.6  # the shuttle trail covers the last 0.6 s of flight
_PROBE_OK = "egl-probe-ok"


@functools.cache
def egl_unavailable_reason(timeout_s: float = 120.0) -> str | None:
    """None when RenderEngineVtk renders with the EGL backend here, else why not (one line)."""
    cmd = [sys.executable, "-m", "hb_drake.diagrams.replay_render", "--probe"]
    env = os.environ.copy()  # the child imports this same hb_drake, wherever it was found
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH", "")) if p)
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, env=env)
    except subprocess.TimeoutExpired:
        return f"the EGL probe did not finish in {timeout_s:.0f} s"
    if r.returncode == 0 and _PROBE_OK in r.stdout:
        return None
    tail = " ".join((r.stderr or r.stdout).strip().splitlines()[-2:])[:300]
    how = f"signal {-r.returncode}" if r.returncode < 0 else f"exit code {r.returncode}"
    return f"RenderEngineVtk(backend='EGL') failed to render ({how}): {tail or 'no message'}"


def _probe() -> int:
    """Render a 16 x 16 image of a red sphere with the EGL backend; print the marker if it is."""
    from pydrake.geometry import (
        ClippingRange, ColorRenderCamera, GeometryInstance, MakeRenderEngineVtk,
        PerceptionProperties, RenderCameraCore, RenderEngineVtkParams, Rgba, SceneGraph, Sphere,
    )  # fmt: skip
    from pydrake.math import RigidTransform
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.sensors import CameraInfo

    builder = DiagramBuilder()
    sg = builder.AddSystem(SceneGraph())
    sg.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams(backend="EGL")))
    ball = GeometryInstance(RigidTransform([0.0, 0.0, 2.0]), Sphere(0.5), "ball")
    props = PerceptionProperties()
    props.AddProperty("phong", "diffuse", Rgba(1.0, 0.0, 0.0, 1.0))
    ball.set_perception_properties(props)
    sg.RegisterAnchoredGeometry(sg.RegisterSource("probe"), ball)
    diagram = builder.Build()
    ctx = sg.GetMyContextFromRoot(diagram.CreateDefaultContext())
    camera = ColorRenderCamera(RenderCameraCore("vtk", CameraInfo(16, 16, 0.8),
                                                ClippingRange(0.1, 10.0), RigidTransform()),
                               False)  # fmt: skip
    image = sg.get_query_output_port().Eval(ctx).RenderColorImage(
        camera, sg.world_frame_id(), RigidTransform())
    centre = np.asarray(image.data)[8, 8, :3]
    if centre[0] < 128 or centre[1] > 64:
        print(f"the probe rendered {centre.tolist()} where a red sphere should be", file=sys.stderr)
        return 1
    print(_PROBE_OK)
    return 0


def frame_indices(t: np.ndarray, fps: float, max_frames: int) -> tuple[np.ndarray, float]:
    """Sample indices for frames at ``fps`` per simulated second over the log, and the frame
    rate that plays them in real time (lower than ``fps`` when ``max_frames`` caps the count).
    Each frame shows the latest sample at or before its time; a frame may repeat a sample when
    ``fps`` exceeds the log rate."""
    if len(t) == 0:
        return np.zeros(0, dtype=int), float(fps)
    span = float(t[-1] - t[0])
    n = int(np.floor(span * fps + 1e-9)) + 1
    rate = float(fps)
    if n > max_frames:
        n = max(int(max_frames), 2)
        rate = (n - 1) / span
    times = t[0] + np.arange(n) / rate
    idx = np.searchsorted(t, times + 1e-9, side="right") - 1
    return np.clip(idx, 0, len(t) - 1), rate


@dataclass(frozen=True)
class RenderedReplay:
    """What :func:`render_video` wrote: paths, frame count, rates and the render cost."""

    mp4: Path
    gif: Path | None
    frames: int
    fps: float
    size: tuple[int, int]  # (width, height) of the MP4
    seconds_per_frame: float


def _caption(image: np.ndarray, text: str):
    from PIL import Image, ImageDraw, ImageFont

    img = Image.fromarray(image)
    draw = ImageDraw.Draw(img)
    size = max(12, image.shape[0] // 28)
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow without FreeType: the fixed bitmap font
        font = ImageFont.load_default()
    draw.rectangle([0, 0, img.width, int(size * 1.6)], fill=(0, 0, 0))
    draw.text((int(size * 0.5), int(size * 0.25)), text, fill=(255, 255, 255), font=font)
    return img


class FrameComposer:
    """Poses the scene from log sample i and returns the captioned side-by-side frame."""

    def __init__(self, log: dict, config, *, scale: float = 1.0, shadows: bool = False):
        from hb_drake.diagrams.replay_scene import ReplayScene, default_views, renderer_params

        self.log, t = log, log["t"]
        dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
        self.trail_n = max(1, int(round(TRAIL_S / max(dt, 1e-6))))
        self.scene = ReplayScene(config, log["q_names"].tolist(), self.trail_n,
                                 renderer_params(shadows=shadows))  # fmt: skip
        self.court_view, self.robot_view = default_views(scale)
        names = log["q_names"].tolist()
        self._base_cols = [names.index("pelvis_x"), names.index("pelvis_y")]
        self._base_xy = log["q"][0, self._base_cols]
        self.size = (self.court_view.width + self.robot_view.width, self.court_view.height)

    def frame(self, i: int):
        """The PIL image of sample ``i``."""
        from hb_drake.diagrams.rally_log import PENDING

        log, t = self.log, self.log["t"]
        serve_t, outcome, stroke = log["serve_t"], log["outcome"], log["stroke"]
        s = int(np.searchsorted(serve_t, t[i], side="right")) - 1
        lo = max(0, i - self.trail_n + 1)
        if s >= 0:  # the trail never reaches back before the current serve's launch
            lo = max(lo, int(np.searchsorted(t, serve_t[s])))
        trail = log["shuttle_p"][lo:i + 1][::-1]
        crossing = log["pred_cross_p"][i] if log["pred_valid"][i] > 0.5 else None
        self.scene.set_sample(log["q"][i], log["shuttle_p"][i], trail, crossing)
        if np.all(np.isfinite(log["q"][i, self._base_cols])):
            self._base_xy = log["q"][i, self._base_cols]
        image = np.concatenate([self.scene.render(self.court_view),
                                self.scene.render(self.robot_view, self._base_xy)], axis=1)
        label = "before the first serve"
        if s >= 0:
            state = "in play" if outcome[s] == PENDING else str(outcome[s])
            label = f"serve {s + 1}/{len(serve_t)}: {state}"
            if stroke[s] not in ("none", ""):
                label += f" ({stroke[s]})"
        return _caption(image, f"t = {t[i]:5.2f} s   {label}")


def render_video(log: dict, out_dir: Path, config, *, fps: float, max_frames: int,
                 scale: float = 1.0, gif_scale: float = 0.5, gif: bool = True,
                 shadows: bool = False, progress: bool = True) -> RenderedReplay:  # fmt: skip
    """Render ``log`` into ``out_dir/replay.mp4`` (and ``replay.gif``); see the module doc."""
    import imageio_ffmpeg
    from tqdm import tqdm

    idx, rate = frame_indices(log["t"], fps, max_frames)
    composer = FrameComposer(log, config, scale=scale, shadows=shadows)
    W, H = composer.size
    mp4, tmp_mp4 = out_dir / "replay.mp4", out_dir / f".replay-{os.getpid()}.mp4"
    gif_path, gif_frames = out_dir / "replay.gif", []
    writer = imageio_ffmpeg.write_frames(
        str(tmp_mp4), (W, H), fps=rate, codec="libx264", quality=None, macro_block_size=16,
        output_params=["-crf", "23", "-preset", "veryfast"], ffmpeg_log_level="error")
    writer.send(None)  # start ffmpeg
    start = time.perf_counter()
    try:
        for i in tqdm(idx, desc="replay", unit="frame", disable=not progress, leave=False):
            img = composer.frame(int(i))
            writer.send(np.ascontiguousarray(np.asarray(img)))
            if gif:
                gif_frames.append(img.resize((int(W * gif_scale) // 2 * 2,
                                              int(H * gif_scale) // 2 * 2)))  # fmt: skip
        per_frame = (time.perf_counter() - start) / max(len(idx), 1)
    except BaseException:
        writer.close()
        tmp_mp4.unlink(missing_ok=True)
        raise
    writer.close()
    os.replace(tmp_mp4, mp4)
    if gif and gif_frames:
        tmp_gif = out_dir / f".replay-{os.getpid()}.gif"
        gif_frames[0].save(tmp_gif, format="GIF", save_all=True, append_images=gif_frames[1:],
                           duration=max(20, int(round(1000.0 / rate))), loop=0)  # fmt: skip
        os.replace(tmp_gif, gif_path)
    return RenderedReplay(mp4, gif_path if gif else None, len(idx), rate, (W, H), per_frame)


def render_still(log: dict, path: Path, config, t_s: float, *, scale: float = 1.0,
                 shadows: bool = False) -> Path:
    """Write the frame of the latest sample at or before ``t_s`` as a (lossless) PNG."""
    i = int(np.clip(np.searchsorted(log["t"], t_s + 1e-9, side="right") - 1, 0,
                    len(log["t"]) - 1))  # fmt: skip
    FrameComposer(log, config, scale=scale, shadows=shadows).frame(i).save(path, optimize=True)
    return path


def video_info(path: str | Path) -> dict:
    """The MP4's codec, size, fps and decoded frame count (ffmpeg's own reading of the file)."""
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    frames = sum(1 for _ in reader)
    return {"codec": meta.get("codec", ""), "size": tuple(meta["size"]), "fps": meta["fps"],
            "frames": frames, "pix_fmt": meta.get("pix_fmt", "")}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    import argparse

    p = argparse.ArgumentParser(
        prog="python -m hb_drake.diagrams.replay_render",
        description="Check that RenderEngineVtk renders headless with EGL here (the rendered "
                    "replay itself is python -m hb_drake.diagrams.replay).")
    p.add_argument("--probe", action="store_true",
                   help="render one tiny image with the EGL backend in this process")
    args = p.parse_args(argv)
    if args.probe:
        return _probe()
    reason = egl_unavailable_reason()
    print("EGL rendering works" if reason is None else f"EGL unavailable: {reason}")
    return 0 if reason is None else 1


if __name__ == "__main__":
    sys.exit(main())
