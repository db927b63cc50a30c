"""The replay renders from a saved rally log and from a truncated one, headless."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hb_drake.config import load_config
from hb_drake.diagrams.rally_run import run_rally
from hb_drake.diagrams.rally_log import RallyLogError, load_rally_log
from hb_drake.diagrams.replay import main, render_replay
from hb_drake.diagrams.replay_render import egl_unavailable_reason, video_info

pytestmark = pytest.mark.slow  # a rally run and its rendering


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    cfg = load_config(overrides={"serve": {"interval_range_s": [0.5, 0.5]},
                                 "rally": {"tail_s": 0.5, "replay_max_frames": 10}})  # fmt: skip
    out = tmp_path_factory.mktemp("rally")
    run_rally(cfg, serves=2, out_dir=out, progress=False, render=True)
    return out


def _check_files(files, min_frames=5):
    """Every replay file is there, the GIF has its frames and, from the vtk renderer, the MP4
    holds the same number."""
    from PIL import Image

    for name in ("animation", "shuttle_trajectory", "racket_speed", "joint_torques", "outcomes"):
        assert files[name].is_file() and files[name].stat().st_size > 1000, name
    gif = Image.open(files["animation"])
    assert gif.n_frames >= min_frames
    if files.get("video") is not None:
        assert files["video"].is_file()
        assert video_info(files["video"])["frames"] == gif.n_frames


def test_rally_renders_its_replay(run_dir):
    for f in ("replay.gif", "shuttle_trajectory.png", "outcomes.png"):
        assert (run_dir / f).is_file()


def test_replay_from_saved_log(run_dir, tmp_path, capsys):
    assert main([str(run_dir / "rally_log.npz"), "--out", str(tmp_path), "--scale", "0.5",
                 "--max-frames", "8"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "2 serve(s) launched of 2 planned" in out and "t = 0.00 .. 1.50 s" in out
    egl = egl_unavailable_reason() is None  # with EGL the vtk renderer also writes the MP4
    _check_files({"animation": tmp_path / "replay.gif",
                  "video": tmp_path / "replay.mp4" if egl else None,
                  **{n: tmp_path / f"{n}.png" for n in ("shuttle_trajectory", "racket_speed",
                                                        "joint_torques", "outcomes")}})  # fmt: skip


def test_replay_from_truncated_log(run_dir, tmp_path):
    """A log cut after the first serve (as a crash leaves it) still renders, and says so."""
    log = load_rally_log(run_dir / "rally_log.npz")
    keep = log["t"] <= 0.8
    cut = {k: (v[keep] if k in ("t", "q", "v", "shuttle_p", "shuttle_v", "estimate_p",
                                "estimate_v", "pred_cross_t", "pred_cross_p", "pred_valid",
                                "racket_p", "racket_R", "joint_targets", "tau")
               else v[:1] if k != "q_names" else v) for k, v in log.items()}  # fmt: skip
    cut["outcome"] = np.array(["pending"])
    np.savez(tmp_path / "rally_log.npz", **cut)
    (tmp_path / "summary.json").write_text(json.dumps(
        {"serves_planned": 10, "complete": False, "stopped_by": "KeyboardInterrupt"}))
    res = render_replay(tmp_path / "rally_log.npz", config=load_config(), max_frames=6, scale=0.5)
    assert "1 serve(s) launched of 10 planned (run stopped early: KeyboardInterrupt)" in res.extent
    assert "0 decided" in res.extent and "t = 0.00 .. 0.80 s" in res.extent
    _check_files(res.files)


def test_replay_from_a_byte_truncated_file(run_dir, tmp_path):
    """A file cut mid-write by something else (a copy, a full disk): the serve table and the
    complete leading rows of the series before the cut are recovered and rendered."""
    from hb_drake.diagrams.rally_log import read_rally_log

    whole = load_rally_log(run_dir / "rally_log.npz")
    data = (run_dir / "rally_log.npz").read_bytes()
    cut = tmp_path / "rally_log.npz"
    cut.write_bytes(data[: int(0.7 * len(data))])
    log, note = read_rally_log(cut)
    assert note.startswith(f"file truncated at {int(0.7 * len(data))} bytes")
    T = len(log["t"])
    assert 0 < T < len(whole["t"])
    np.testing.assert_array_equal(log["q"], whole["q"][:T])
    np.testing.assert_array_equal(log["serve_t"], whole["serve_t"])
    res = render_replay(cut, config=load_config(), max_frames=6, scale=0.5)
    assert "file truncated" in res.extent
    _check_files(res.files, min_frames=2)


def test_replay_refuses_a_broken_log(tmp_path):
    np.savez(tmp_path / "rally_log.npz", t=np.zeros(3))
    with pytest.raises(RallyLogError, match="missing keys"):
        render_replay(tmp_path / "rally_log.npz")
    assert main([str(tmp_path / "nothing.npz")]) == 2
