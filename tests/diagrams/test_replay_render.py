"""The rendered replay: frame sampling, the scene's colours and markers where the cameras put
them, the MP4 (H.264, the frame count, the size), and the fallback when EGL cannot render."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from hb_drake.config import load_config
from hb_drake.diagrams import replay_render
from hb_drake.diagrams.rally_log import RallyLogWriter
from hb_drake.diagrams.replay import main, render_replay
from hb_drake.diagrams.replay_render import frame_indices, video_info
from hb_drake.diagrams.replay_scene import COURT_RGBA, ReplayScene, default_views, view_pose
from hb_drake.models.robot_table import JOINT_NAMES, robot_table

Q_NAMES = ([f"pelvis_q{c}" for c in "wxyz"] + [f"pelvis_{c}" for c in "xyz"]
           + [f"{j}_q" for j in JOINT_NAMES])  # fmt: skip
BASE_XY = (-2.0, 0.0)


def _tiny_log(path, T=16, rate_hz=50.0):
    """A standing robot and one serve flying toward it, T samples at rate_hz."""
    t = np.arange(T) / rate_hz
    q = np.tile(np.r_[1.0, 0, 0, 0, BASE_XY[0], BASE_XY[1], 0.793, robot_table().home_q_rad()],
                (T, 1))  # fmt: skip
    p0, v0 = np.array([4.0, 0.5, 2.5]), np.array([-12.0, -0.5, 2.0])
    shuttle_p = p0 + t[:, None] * v0 + 0.5 * np.array([0, 0, -9.81]) * t[:, None] ** 2
    zeros3 = np.zeros((T, 3))
    w = RallyLogWriter(path, Q_NAMES, with_z=False)
    w.append_series({"t": t, "q": q, "v": np.zeros((T, 35)), "shuttle_p": shuttle_p,
                     "shuttle_v": np.tile(v0, (T, 1)), "estimate_p": shuttle_p,
                     "estimate_v": zeros3, "pred_cross_t": t + 0.3,
                     "pred_cross_p": np.tile([-1.65, 0.0, 1.2], (T, 1)),
                     "pred_valid": (t > 0.1).astype(float), "racket_p": zeros3,
                     "racket_R": np.tile(np.eye(3), (T, 1, 1)),
                     "joint_targets": q[:, 7:], "tau": np.zeros((T, 29))})  # fmt: skip
    w.serves.append({"t_s": 0.0, "p0_C_m": p0, "v0_C_mps": v0, "k_per_m": 0.2})
    return w.flush()


def test_frame_indices_play_in_real_time():
    t = np.arange(101) / 50.0  # 2 s at 50 Hz
    idx, rate = frame_indices(t, 10.0, 1000)
    assert rate == 10.0 and len(idx) == 21
    np.testing.assert_allclose(t[idx], np.arange(21) / 10.0)
    idx, rate = frame_indices(t, 10.0, 11)  # capped: fewer frames, slower rate, same span
    assert len(idx) == 11 and rate == pytest.approx(5.0) and t[idx[-1]] == pytest.approx(2.0)
    idx, rate = frame_indices(t, 100.0, 1000)  # above the log rate: samples repeat
    assert len(idx) == 201 and rate == 100.0 and np.all(np.diff(idx) >= 0)


def _pixel(view, p_W, base_xy=(0.0, 0.0)):
    """Where a world point lands in the view's image (row, column), pinhole model."""
    X_WC = view_pose(view, base_xy)
    p_C = X_WC.inverse().multiply(np.asarray(p_W, float))
    f = 0.5 * view.height / np.tan(0.5 * view.fov_y_rad)
    return (int(round(f * p_C[1] / p_C[2] + view.height / 2 - 0.5)),
            int(round(f * p_C[0] / p_C[2] + view.width / 2 - 0.5)))


@pytest.fixture(scope="module")
def scene():
    if replay_render.egl_unavailable_reason() is not None:
        pytest.skip(replay_render.egl_unavailable_reason())
    return ReplayScene(load_config(), Q_NAMES, trail_samples=5)


def _home_q():
    return np.r_[1.0, 0, 0, 0, BASE_XY[0], BASE_XY[1], 0.793, robot_table().home_q_rad()]


def _yellow(rgb):
    r, g, b = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    return (r > 120) & (g > 100) & (r > 2 * b + 40) & (g > 2 * b + 30)


def test_shuttle_marker_is_drawn_where_the_camera_puts_it(scene):
    court, _ = default_views(0.5)
    p = np.array([-4.0, -1.0, 2.6])  # in front of the hall behind, 4 m from the camera
    scene.set_sample(_home_q(), p, [], None)
    r, c = _pixel(court, p)
    img = scene.render(court)
    assert img.shape == (court.height, court.width, 3)
    patch = img[r - 1:r + 2, c - 1:c + 2].reshape(-1, 3).astype(int)
    assert _yellow(patch).sum() >= 5, patch
    scene.set_sample(_home_q(), None, [], None)  # no shuttle: that pixel is the hall behind
    patch = scene.render(court)[r - 1:r + 2, c - 1:c + 2].reshape(-1, 3).astype(int)
    assert not np.any(_yellow(patch)), patch


def test_robot_and_racket_wear_the_table_colours(scene):
    _, robot = default_views(0.5)
    scene.set_sample(_home_q(), None, [], None)
    img = scene.render(robot, BASE_XY).astype(int)
    plant, ctx = scene.plant, scene.plant_context
    X_racket = plant.EvalBodyPoseInWorld(ctx, scene.handles.racket)
    torso = plant.GetBodyByName("torso_link", scene.handles.model_instance)
    X_torso = plant.EvalBodyPoseInWorld(ctx, torso)
    r, c = _pixel(robot, X_racket.translation(), BASE_XY)
    R, G, B = img[r, c]
    assert R > 50 and R > 1.8 * G + 10 and R > 3 * B, (R, G, B)  # the orange string bed
    r, c = _pixel(robot, X_torso.translation() + [0.0, 0.0, 0.2], BASE_XY)  # the chest
    R, G, B = img[r, c]
    assert R > 90 and abs(R - G) < 30 and abs(G - B) < 40, (R, G, B)  # silver torso shell
    floor = np.array(COURT_RGBA["floor"][:3]) * 255
    corner = img[-5:, :5].reshape(-1, 3).mean(0)  # floor in front of the robot: green
    assert corner[1] > corner[0] + 20 and corner[1] > corner[2], (corner, floor)


def test_tiny_log_renders_an_h264_mp4_with_the_expected_frames(tmp_path):
    if replay_render.egl_unavailable_reason() is not None:
        pytest.skip(replay_render.egl_unavailable_reason())
    log = _tiny_log(tmp_path / "rally_log.npz", T=16)  # 0.30 s at 50 Hz
    res = render_replay(log, tmp_path, config=load_config(), fps=20.0, renderer="vtk",
                        scale=0.5, plots=False)  # fmt: skip
    assert res.renderer == "vtk" and res.frames == 7  # 0, 0.05, ..., 0.30 s
    info = video_info(res.files["video"])
    assert info["codec"] == "h264" and info["frames"] == 7 and info["fps"] == 20.0
    assert info["size"] == (752, 272)
    from PIL import Image

    gif = Image.open(res.files["animation"])
    assert gif.n_frames == 7 and gif.size == (376, 136)
    assert gif.info["duration"] == 50  # real time: 20 frames per simulated second
    assert not list(tmp_path.glob(".replay-*"))  # no temporary file left behind


def test_cli_renders_a_time_window(tmp_path, capsys):
    if replay_render.egl_unavailable_reason() is not None:
        pytest.skip(replay_render.egl_unavailable_reason())
    log = _tiny_log(tmp_path / "rally_log.npz", T=26)
    assert main([str(log), "--renderer", "vtk", "--fps", "10", "--t0", "0.1", "--t1", "0.3",
                 "--scale", "0.5", "--no-plots"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "animation: 3 frames (vtk)" in out and "ms per frame" in out
    assert video_info(tmp_path / "replay.mp4")["frames"] == 3
    assert main([str(log), "--t0", "5.0", "--no-plots"]) == 2  # an empty window is refused


def test_without_egl_the_replay_says_so_and_falls_back(tmp_path, monkeypatch, capsys):
    log = _tiny_log(tmp_path / "rally_log.npz", T=11)
    monkeypatch.setattr(replay_render, "egl_unavailable_reason", lambda: "no EGL display")
    res = render_replay(log, tmp_path, config=load_config(), fps=20.0, plots=False)
    assert res.renderer == "matplotlib" and "video" not in res.files
    assert any("EGL unavailable (no EGL display)" in n for n in res.notes)
    assert "EGL unavailable (no EGL display); falling back" in capsys.readouterr().err
    from PIL import Image

    assert Image.open(res.files["animation"]).n_frames == res.frames >= 5
    assert not (tmp_path / "replay.mp4").exists()
    with pytest.raises(RuntimeError, match="EGL unavailable: no EGL display"):
        render_replay(log, tmp_path, config=load_config(), renderer="vtk", plots=False)
    assert main([str(log), "--renderer", "vtk", "--no-plots"]) == 2  # said, not crashed


def test_the_egl_probe_reports_a_missing_egl_driver():
    """With no EGL vendor library to load, the probe fails in its child process (where VTK
    crashes) and reports it, instead of taking the replay down."""
    env = dict(os.environ, __EGL_VENDOR_LIBRARY_FILENAMES="/nonexistent/egl_vendor.json")
    r = subprocess.run([sys.executable, "-m", "hb_drake.diagrams.replay_render"],
                       capture_output=True, text=True, env=env, timeout=180)  # fmt: skip
    assert r.returncode == 1 and "EGL unavailable" in r.stdout, (r.stdout, r.stderr)


def test_the_colours_are_visual_only():
    """The robot table's visual section changes nothing the engines load: the MJCF built from
    the table without it is the same text, and it carries no colour."""
    import yaml

    from hb_drake.models import g1_racket_mjcf_text
    from hb_drake.models.mjcf_writer import build_mjcf_string
    from hb_drake.models.robot_table import TABLE_PATH, _parse

    raw = yaml.safe_load(TABLE_PATH.read_text(encoding="utf-8"))
    assert "visual" in raw
    bare = _parse({k: v for k, v in raw.items() if k != "visual"}, "no-visual")
    cfg = load_config()
    text = build_mjcf_string(bare, cfg.court, shuttle_mass_kg=cfg.shuttle.mass_kg,
                             shuttle_radius_m=cfg.shuttle.contact_radius_m,
                             time_step_s=cfg.sim.time_step_s, friction=bare.friction)  # fmt: skip
    assert text == g1_racket_mjcf_text(cfg)
    assert "rgba" not in text
