"""Import GMR-retargeted motion files (General Motion Retargeting, Ze et al. 2025) as clips.

Accepted file: a pickle of a dict with
  - ``fps``: frame rate of the file, Hz (scalar > 0);
  - ``root_pos``: (N, 3) pelvis position, m, in the motion's world frame (taken as C);
  - ``root_rot``: (N, 4) pelvis orientation, quaternion **(x, y, z, w)** (GMR's convention);
  - ``dof_pos``: (N, D) joint angles, rad;
  - joint names, optional, under ``joint_names`` or ``dof_names`` (D strings). GMR's own
    writer does not store them; its ``unitree_g1`` files follow the MJCF joint order, which is
    Unitree's order = ``hb_drake.models.JOINT_NAMES``. So without names, D must be 29 and the
    columns are taken in that order; pass ``joint_names=`` to name the columns explicitly
    (e.g. a file with extra hand joints: extra names are dropped, missing ones are an error).
  Other keys (``local_body_pos``, ``link_body_list``, ...) are ignored.

The motion is resampled to 50 Hz over its own time span: joint angles and root position by
cubic splines (``scipy.interpolate.CubicSpline``, not-a-knot), the root orientation by
spherical linear interpolation (``scipy.spatial.transform.Slerp``). Joint angles are clipped to
the robot's joint limits only if ``clip_to_limits`` (default False: out-of-range input is an
error, since silently clipping hides a retargeting problem).
"""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, Slerp

from hb_drake.models.robot_table import JOINT_NAMES, NUM_JOINTS, robot_table

from training.motions.clip import CLIP_FPS, ClipError, MotionClip

_REQUIRED_KEYS = ("fps", "root_pos", "root_rot", "dof_pos")
_NAME_KEYS = ("joint_names", "dof_names")
# Tolerance for "inside the joint limits" on imported data (rad): retargeters clip at the limit
# and float round-off can land a hair outside.
_LIMIT_TOL_RAD = 1e-3


class GmrFormatError(ClipError):
    """A GMR file that this loader cannot map onto the robot (says what and why)."""


def resample_times(duration_s: float, fps: float = CLIP_FPS) -> np.ndarray:
    """Frame times 0, 1/fps, ... up to ``duration_s`` (inclusive within 1e-9 s)."""
    n = int(np.floor(duration_s * fps + 1e-9)) + 1
    return np.arange(n) / fps


def _map_columns(dof_pos: np.ndarray, names: tuple[str, ...] | None, where: str) -> np.ndarray:
    d = dof_pos.shape[1]
    if names is None:
        if d != NUM_JOINTS:
            raise GmrFormatError(
                f"{where}: dof_pos has {d} columns and the file names no joints; without names "
                f"only {NUM_JOINTS}-column files in hb_drake.models.JOINT_NAMES order can be "
                f"mapped (pass joint_names=... to name the {d} columns)")  # fmt: skip
        return dof_pos
    if len(names) != d:
        raise GmrFormatError(f"{where}: {len(names)} joint names for {d} dof_pos columns")
    if len(set(names)) != len(names):
        raise GmrFormatError(f"{where}: duplicate joint names in the file")
    missing = [n for n in JOINT_NAMES if n not in names]
    if missing:
        raise GmrFormatError(f"{where}: joints of the robot missing from the file: {missing}")
    col = {n: i for i, n in enumerate(names)}
    return dof_pos[:, [col[n] for n in JOINT_NAMES]]


def gmr_dict_to_clip(data: dict, *, name: str, label: str, hit_times_s: tuple[float, ...] = (),
                     joint_names: tuple[str, ...] | None = None, clip_to_limits: bool = False,
                     where: str = "GMR motion") -> MotionClip:  # fmt: skip
    """Convert a GMR motion dict (see the module docstring) to a 50 Hz :class:`MotionClip`.

    Args:
        data: The unpickled dict.
        name: Clip name. label: Stroke label (see ``STROKE_LABELS``).
        hit_times_s: Annotated contact times t* (s from the file's first frame); each becomes
            the nearest 50 Hz frame.
        joint_names: Names of the dof_pos columns (overrides names stored in the file).
        clip_to_limits: Clip joint angles into the robot's limits instead of refusing them.
    """
    if not isinstance(data, dict):
        raise GmrFormatError(f"{where}: expected a dict, got {type(data).__name__}")
    missing = [k for k in _REQUIRED_KEYS if k not in data]
    if missing:
        raise GmrFormatError(f"{where}: missing keys {missing} (have {sorted(map(str, data))})")
    fps = float(np.asarray(data["fps"]).reshape(()))
    if not fps > 0:
        raise GmrFormatError(f"{where}: fps must be > 0, got {fps}")
    root_pos = np.asarray(data["root_pos"], dtype=float)
    root_rot = np.asarray(data["root_rot"], dtype=float)
    dof_pos = np.asarray(data["dof_pos"], dtype=float)
    if dof_pos.ndim != 2:
        raise GmrFormatError(f"{where}: dof_pos must be (N, D), got shape {dof_pos.shape}")
    n = dof_pos.shape[0]
    if root_pos.shape != (n, 3) or root_rot.shape != (n, 4):
        raise GmrFormatError(f"{where}: root_pos {root_pos.shape} / root_rot {root_rot.shape} "
                             f"must be ({n}, 3) / ({n}, 4) to match dof_pos {dof_pos.shape}")
    if n < 2:
        raise GmrFormatError(f"{where}: need at least 2 frames, got {n}")
    for key, arr in (("root_pos", root_pos), ("root_rot", root_rot), ("dof_pos", dof_pos)):
        if not np.all(np.isfinite(arr)):
            raise GmrFormatError(f"{where}: {key} has non-finite values")
    if np.min(np.linalg.norm(root_rot, axis=1)) < 1e-6:
        raise GmrFormatError(f"{where}: root_rot has a zero quaternion")

    if joint_names is None:
        for k in _NAME_KEYS:
            if k in data:
                joint_names = tuple(str(s) for s in data[k])
                break
    q = _map_columns(dof_pos, joint_names, where)

    t_in = np.arange(n) / fps
    t_out = resample_times(t_in[-1])
    q_out = CubicSpline(t_in, q, axis=0)(t_out)
    p_out = CubicSpline(t_in, root_pos, axis=0)(t_out)
    rot_out = Slerp(t_in, Rotation.from_quat(root_rot))(t_out)  # scipy: scalar-last (x,y,z,w)
    quat_wxyz = np.roll(rot_out.as_quat(), 1, axis=1)
    # Sign-continuous quaternions (q and -q are the same rotation; trackers difference them).
    for i in range(1, len(quat_wxyz)):
        if quat_wxyz[i] @ quat_wxyz[i - 1] < 0:
            quat_wxyz[i] = -quat_wxyz[i]

    table = robot_table()
    lo, hi = table.joint_lower_rad(), table.joint_upper_rad()
    if clip_to_limits:
        q_out = np.clip(q_out, lo, hi)
    else:
        bad = np.nonzero(np.any((q_out < lo - _LIMIT_TOL_RAD) | (q_out > hi + _LIMIT_TOL_RAD),
                                axis=0))[0]  # fmt: skip
        if len(bad):
            raise GmrFormatError(f"{where}: joints outside the robot's limits: "
                                 f"{[JOINT_NAMES[i] for i in bad]} (clip_to_limits=True clips)")
        q_out = np.clip(q_out, lo, hi)
    hit_frames = tuple(sorted({int(round(t * CLIP_FPS)) for t in hit_times_s}))
    if any(h < 0 or h >= len(t_out) for h in hit_frames):
        raise GmrFormatError(f"{where}: hit times {hit_times_s} s outside the motion "
                             f"(0 .. {t_out[-1]:.3f} s)")  # fmt: skip
    return MotionClip(name=name, label=label, fps=CLIP_FPS, joint_names=JOINT_NAMES,
                      joint_pos_rad=q_out, root_pos_C_m=p_out, root_quat_wxyz=quat_wxyz,
                      hit_frames=hit_frames)  # fmt: skip


def load_gmr_motion(path: str | Path, *, label: str, name: str | None = None,
                    hit_times_s: tuple[float, ...] = (), joint_names: tuple[str, ...] | None = None,
                    clip_to_limits: bool = False) -> MotionClip:  # fmt: skip
    """Load a GMR ``.pkl`` file as a 50 Hz clip (see :func:`gmr_dict_to_clip`)."""
    path = Path(path)
    if not path.is_file():
        raise GmrFormatError(f"no GMR motion file at {path}")
    with path.open("rb") as f:
        # Pickle runs code from the file: load only motion files you trust (GMR's format is a
        # pickle; there is no safe subset to parse instead).
        data = pickle.load(f)
    return gmr_dict_to_clip(data, name=name or path.stem, label=label, hit_times_s=hit_times_s,
                            joint_names=joint_names, clip_to_limits=clip_to_limits,
                            where=str(path))  # fmt: skip
