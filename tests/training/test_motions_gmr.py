"""GMR loader: synthetic pickles with known analytic motion, resampling, name mapping, errors."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hb_drake.models.robot_table import JOINT_NAMES, robot_table
from training.motions.gmr_loader import GmrFormatError, load_gmr_motion

FPS_IN = 30.0
T_END = 2.0


def _analytic(t):
    """Smooth joint angles inside the limits, a root path, and a constant-rate yaw."""
    lo, hi = robot_table().joint_lower_rad(), robot_table().joint_upper_rad()
    mid, amp = 0.5 * (lo + hi), 0.2 * (hi - lo)
    phase = np.arange(29) * 0.3
    q = mid + amp * np.sin(2.0 * t[:, None] + phase)
    p = np.stack([0.3 * t, 0.1 * np.sin(3 * t), 0.75 + 0.02 * np.cos(2 * t)], axis=1)
    yaw = 0.8 * t
    return q, p, yaw


def _write(path, *, names=None, columns=None, fps=FPS_IN, **over):
    rate = fps if fps > 0 else FPS_IN
    t = np.arange(int(T_END * rate) + 1) / rate
    q, p, yaw = _analytic(t)
    rot = Rotation.from_euler("z", yaw[:, None]) * Rotation.from_euler("x", 0.1)
    data = {"fps": fps, "root_pos": p, "root_rot": rot.as_quat(), "dof_pos": q}  # xyzw
    if columns is not None:
        data["dof_pos"] = columns(q)
    if names is not None:
        data["joint_names"] = names
    data.update(over)
    with open(path, "wb") as f:
        pickle.dump(data, f)
    return path


def test_resampled_to_50hz_matches_the_analytic_motion(tmp_path):
    clip = load_gmr_motion(_write(tmp_path / "m.pkl"), label="forehand", hit_times_s=(1.01,))
    assert clip.fps == 50.0 and clip.name == "m"
    assert clip.num_frames == 101  # 0 .. 2.0 s at 50 Hz
    t = clip.times_s
    q, p, yaw = _analytic(t)
    # Cubic splines of 30 Hz samples of 2 rad/s sines: error ~ h^4 |q''''| / 384, well < 1e-3.
    assert np.max(np.abs(clip.joint_pos_rad - q)) < 1e-3
    assert np.max(np.abs(clip.root_pos_C_m - p)) < 1e-3
    # Slerp of a constant-rate rotation about a fixed axis is exact; xyzw -> wxyz handled.
    want = Rotation.from_euler("z", yaw[:, None]) * Rotation.from_euler("x", 0.1)
    got = Rotation.from_quat(clip.root_quat_wxyz, scalar_first=True)
    assert np.max((got.inv() * want).magnitude()) < 1e-6
    assert clip.hit_frames == (50,)  # 1.01 s -> nearest frame
    assert np.all(np.sum(clip.root_quat_wxyz[1:] * clip.root_quat_wxyz[:-1], axis=1) > 0)


def test_quaternion_order_is_xyzw(tmp_path):
    # A 90 deg yaw written xyzw = (0, 0, sin 45, cos 45) must come out
    # wxyz = (cos 45, 0, 0, sin 45).
    n = 4
    s = np.sqrt(0.5)
    path = _write(tmp_path / "q.pkl", root_rot=np.tile([0.0, 0.0, s, s], (n, 1)),
                  root_pos=np.zeros((n, 3)), dof_pos=np.zeros((n, 29)), fps=50.0)  # fmt: skip
    clip = load_gmr_motion(path, label="footwork")
    np.testing.assert_allclose(clip.root_quat_wxyz[0], [s, 0.0, 0.0, s], atol=1e-12)


def test_named_columns_are_mapped_by_name(tmp_path):
    rng = np.random.default_rng(3)
    perm = rng.permutation(29)
    names = [JOINT_NAMES[i] for i in perm] + ["left_hand_thumb_0_joint"]  # an extra column
    path = _write(tmp_path / "n.pkl", names=names,
                  columns=lambda q: np.concatenate([q[:, perm], np.zeros((len(q), 1))], axis=1))
    ref = load_gmr_motion(_write(tmp_path / "r.pkl"), label="backhand")
    clip = load_gmr_motion(path, label="backhand")
    np.testing.assert_allclose(clip.joint_pos_rad, ref.joint_pos_rad, atol=1e-12)


@pytest.mark.parametrize("kwargs, message", [
    (dict(columns=lambda q: q[:, :28]), "28 columns and the file names no joints"),
    (dict(names=list(JOINT_NAMES[:28]) + ["bogus_joint"]), "missing from the file"),
    (dict(names=list(JOINT_NAMES[:28])), "28 joint names for 29"),
    (dict(root_pos=np.zeros((5, 3))), "must be"),
    (dict(fps=0.0), "fps must be > 0"),
])  # fmt: skip
def test_mismatches_are_clear_errors(tmp_path, kwargs, message):
    with pytest.raises(GmrFormatError, match=message):
        load_gmr_motion(_write(tmp_path / "bad.pkl", **kwargs), label="forehand")


def test_missing_keys_and_limits(tmp_path):
    with open(tmp_path / "k.pkl", "wb") as f:
        pickle.dump({"fps": 30, "dof_pos": np.zeros((3, 29))}, f)
    with pytest.raises(GmrFormatError, match="missing keys"):
        load_gmr_motion(tmp_path / "k.pkl", label="forehand")
    knee = JOINT_NAMES.index("left_knee_joint")

    def over_limit(q):
        q = q.copy()
        q[:, knee] = robot_table().joint_upper_rad()[knee] + 0.2
        return q

    path = _write(tmp_path / "lim.pkl", columns=over_limit)
    with pytest.raises(GmrFormatError, match="left_knee_joint"):
        load_gmr_motion(path, label="forehand")
    clip = load_gmr_motion(path, label="forehand", clip_to_limits=True)
    upper = robot_table().joint_upper_rad()[knee]
    assert np.max(clip.joint_pos_rad[:, knee]) == pytest.approx(upper)
    with pytest.raises(GmrFormatError, match="hit times"):
        load_gmr_motion(_write(tmp_path / "h.pkl"), label="forehand", hit_times_s=(5.0,))
