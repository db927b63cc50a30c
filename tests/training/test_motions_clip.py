"""MotionClip format: validation, .npz round trip, deterministic bytes, dataset loading."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.models.robot_table import JOINT_NAMES
from training.motions.clip import ClipError, MotionClip, load_clip, load_dataset, save_clip


def _clip(**over) -> MotionClip:
    rng = np.random.default_rng(0)
    t = 20
    quat = rng.normal(size=(t, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    kw = dict(name="c", label="forehand", fps=50.0, joint_names=JOINT_NAMES,
              joint_pos_rad=rng.uniform(-0.1, 0.1, (t, 29)), root_pos_C_m=rng.normal(size=(t, 3)),
              root_quat_wxyz=quat, hit_frames=(5, 12), foot_planted=rng.uniform(size=(t, 2)) > 0.5,
              hit_face=("+z", "-z"))  # fmt: skip
    kw.update(over)
    return MotionClip(**kw)


def test_round_trip_and_deterministic_bytes(tmp_path):
    clip = _clip()
    p1 = save_clip(clip, tmp_path / "a")
    assert p1.name == "a.npz"
    back = load_clip(p1)
    assert back.name == "c" and back.label == "forehand" and back.fps == 50.0
    assert back.joint_names == JOINT_NAMES and back.hit_frames == (5, 12)
    assert back.hit_face == ("+z", "-z")
    for key in ("joint_pos_rad", "root_pos_C_m", "root_quat_wxyz", "foot_planted"):
        np.testing.assert_array_equal(getattr(back, key), getattr(clip, key))
    p2 = save_clip(back, tmp_path / "b.npz")
    assert p1.read_bytes() == p2.read_bytes()  # no timestamps in the file


def test_optional_fields_absent(tmp_path):
    clip = _clip(foot_planted=None, hit_face=())
    back = load_clip(save_clip(clip, tmp_path / "x"))
    assert back.foot_planted is None and back.hit_face == ()


@pytest.mark.parametrize("over, message", [
    (dict(label="lob"), "label"),
    (dict(joint_names=JOINT_NAMES[::-1]), "JOINT_NAMES"),
    (dict(joint_pos_rad=np.zeros((20, 28))), "joint_pos_rad"),
    (dict(root_pos_C_m=np.zeros((19, 3))), "root_pos_C_m"),
    (dict(root_quat_wxyz=np.tile([1.0, 0, 0, 0.1], (20, 1))), "unit quaternions"),
    (dict(hit_frames=(25,)), "hit_frames"),
    (dict(hit_frames=(9, 3), hit_face=("+z", "+z")), "hit_frames"),
    (dict(hit_face=("+z",)), "hit_face"),
    (dict(joint_pos_rad=np.full((20, 29), np.nan)), "non-finite"),
])  # fmt: skip
def test_validation_names_the_problem(over, message):
    with pytest.raises(ClipError, match=message):
        _clip(**over)


def test_bad_files(tmp_path):
    with pytest.raises(ClipError, match="no clip file"):
        load_clip(tmp_path / "missing.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(ClipError, match="not a readable clip"):
        load_clip(junk)
    np.savez(tmp_path / "partial.npz", name=np.array("x"))
    with pytest.raises(ClipError, match="missing arrays"):
        load_clip(tmp_path / "partial.npz")


def test_load_dataset_filters_and_refuses_empty(tmp_path):
    save_clip(_clip(name="f"), tmp_path / "f")
    save_clip(_clip(name="b", label="backhand"), tmp_path / "b")
    assert [c.name for c in load_dataset(tmp_path)] == ["b", "f"]  # sorted by file name
    assert [c.name for c in load_dataset(tmp_path, labels=("forehand",))] == ["f"]
    with pytest.raises(ClipError, match="no clips"):
        load_dataset(tmp_path, labels=("jump_smash",))
    with pytest.raises(ClipError, match="unknown labels"):
        load_dataset(tmp_path, labels=("smash",))
    with pytest.raises(ClipError, match="no clip directory"):
        load_dataset(tmp_path / "nope")
