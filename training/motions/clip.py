"""The reference-motion clip: 29 joint positions + root pose at 50 Hz, a stroke label, hit frames.

A :class:`MotionClip` is what the synthesizer writes, what the GMR loader produces, and what the
training tasks read (tracking targets, hit windows). Stored as an uncompressed ``.npz`` written
with fixed zip timestamps, so the same clip always gives the same bytes.

Frames and conventions:
  - C is the court frame (origin on the floor under the net centre, +x toward the opponent,
    z up). The robot plays from x < 0 facing +x.
  - ``root_pos_C_m`` / ``root_quat_wxyz`` are the pose X_CP of the pelvis body frame P (the
    floating base of the project's MJCF) in C; quaternions are scalar-first (w, x, y, z), unit
    norm, sign-continuous from frame to frame.
  - ``joint_pos_rad`` columns follow ``hb_drake.models.JOINT_NAMES`` (Unitree's order).
"""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hb_drake.models.robot_table import JOINT_NAMES, NUM_JOINTS

STROKE_LABELS: tuple[str, ...] = ("forehand", "backhand", "jump_smash", "footwork")
CLIP_FPS = 50.0
CLIP_FILE_SUFFIX = ".npz"
_FORMAT_VERSION = 1
# Zip entries carry a timestamp; a fixed one makes the file bytes a function of the arrays only.
_ZIP_DATE_TIME = (1980, 1, 1, 0, 0, 0)


class ClipError(ValueError):
    """A clip (or clip file) that does not satisfy the format."""


@dataclass(frozen=True, eq=False)
class MotionClip:
    """One reference stroke.

    Attributes:
        name: Unique clip name (also the file stem).
        label: One of ``STROKE_LABELS``.
        fps: Frame rate, Hz (50 for every clip of the dataset).
        joint_names: Column names of ``joint_pos_rad`` (= ``JOINT_NAMES``).
        joint_pos_rad: (T, 29) joint angles, rad.
        root_pos_C_m: (T, 3) pelvis frame origin in the court frame, m.
        root_quat_wxyz: (T, 4) pelvis orientation R_CP as a unit quaternion (w, x, y, z).
        hit_frames: Frame indices t* of the racket-shuttle contacts (ascending, within [0, T)).
        foot_planted: Optional (T, 2) bool, [left, right]: the sole is flat on the floor and
            does not move (the synthesizer knows this exactly; None for imported clips).
        hit_face: Optional per-hit face used, "+z" (forehand face) or "-z" (backhand face);
            empty when unknown.
    """

    name: str
    label: str
    fps: float
    joint_names: tuple[str, ...]
    joint_pos_rad: np.ndarray
    root_pos_C_m: np.ndarray
    root_quat_wxyz: np.ndarray
    hit_frames: tuple[int, ...]
    foot_planted: np.ndarray | None = None
    hit_face: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        object.__setattr__(self, "joint_pos_rad", np.asarray(self.joint_pos_rad, dtype=float))
        object.__setattr__(self, "root_pos_C_m", np.asarray(self.root_pos_C_m, dtype=float))
        object.__setattr__(self, "root_quat_wxyz", np.asarray(self.root_quat_wxyz, dtype=float))
        object.__setattr__(self, "joint_names", tuple(str(n) for n in self.joint_names))
        object.__setattr__(self, "hit_frames", tuple(int(i) for i in self.hit_frames))
        object.__setattr__(self, "hit_face", tuple(str(f) for f in self.hit_face))
        if self.foot_planted is not None:
            object.__setattr__(self, "foot_planted", np.asarray(self.foot_planted, dtype=bool))
        self.validate()

    # ------------------------------------------------------------------------------------------
    @property
    def num_frames(self) -> int:
        return int(self.joint_pos_rad.shape[0])

    @property
    def dt_s(self) -> float:
        return 1.0 / self.fps

    @property
    def duration_s(self) -> float:
        """Time of the last frame, s (frame 0 at t = 0)."""
        return (self.num_frames - 1) / self.fps

    @property
    def times_s(self) -> np.ndarray:
        return np.arange(self.num_frames) / self.fps

    def joint_vel_radps(self) -> np.ndarray:
        """(T, 29) joint velocities by central differences (one-sided at the ends), rad/s."""
        return np.gradient(self.joint_pos_rad, self.dt_s, axis=0)

    def validate(self) -> None:
        """Raise :class:`ClipError` naming the first field that breaks the format."""
        where = f"clip {self.name!r}"
        if self.label not in STROKE_LABELS:
            raise ClipError(f"{where}: label {self.label!r} is not one of {STROKE_LABELS}")
        if not (self.fps > 0):
            raise ClipError(f"{where}: fps must be > 0, got {self.fps}")
        if self.joint_names != JOINT_NAMES:
            raise ClipError(f"{where}: joint_names must be hb_drake.models.JOINT_NAMES "
                            f"(got {len(self.joint_names)} names, first mismatch at "
                            f"{_first_mismatch(self.joint_names, JOINT_NAMES)})")  # fmt: skip
        t = self.joint_pos_rad.shape[0] if self.joint_pos_rad.ndim == 2 else -1
        shapes = {"joint_pos_rad": (self.joint_pos_rad, (t, NUM_JOINTS)),
                  "root_pos_C_m": (self.root_pos_C_m, (t, 3)),
                  "root_quat_wxyz": (self.root_quat_wxyz, (t, 4))}  # fmt: skip
        if self.foot_planted is not None:
            shapes["foot_planted"] = (self.foot_planted, (t, 2))
        for key, (arr, shape) in shapes.items():
            if arr.shape != shape or t < 1:
                raise ClipError(f"{where}: {key} has shape {arr.shape}, expected {shape} "
                                f"(T frames x width)")  # fmt: skip
            if arr.dtype != bool and not np.all(np.isfinite(arr)):
                raise ClipError(f"{where}: {key} has non-finite values")
        norms = np.linalg.norm(self.root_quat_wxyz, axis=1)
        if np.max(np.abs(norms - 1.0)) > 1e-6:
            raise ClipError(f"{where}: root_quat_wxyz rows must be unit quaternions "
                            f"(max |norm-1| = {np.max(np.abs(norms - 1.0)):.2e})")  # fmt: skip
        if any(i < 0 or i >= t for i in self.hit_frames) or list(self.hit_frames) != sorted(
            self.hit_frames
        ):
            raise ClipError(f"{where}: hit_frames {self.hit_frames} must be ascending in [0, {t})")
        if self.hit_face and (len(self.hit_face) != len(self.hit_frames)
                              or any(f not in ("+z", "-z") for f in self.hit_face)):  # fmt: skip
            raise ClipError(f"{where}: hit_face {self.hit_face} must give '+z' or '-z' per hit")


def _first_mismatch(a, b) -> str:
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return f"index {i}: {x!r} vs expected {y!r}"
    return f"length {len(a)} vs expected {len(b)}"


def _write_npz_deterministic(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Like ``np.savez`` but with fixed zip timestamps (np.savez stamps the current time)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
        for key in sorted(arrays):
            entry = io.BytesIO()
            np.lib.format.write_array(entry, np.asarray(arrays[key]), allow_pickle=False)
            zf.writestr(zipfile.ZipInfo(f"{key}.npy", date_time=_ZIP_DATE_TIME), entry.getvalue())
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(buf.getvalue())
    tmp.replace(path)


def save_clip(clip: MotionClip, path: str | Path) -> Path:
    """Write ``clip`` to ``path`` (``.npz`` appended when missing); returns the path written."""
    path = Path(path)
    if path.suffix != CLIP_FILE_SUFFIX:
        path = path.with_name(path.name + CLIP_FILE_SUFFIX)
    arrays = {
        "format_version": np.array(_FORMAT_VERSION),
        "name": np.array(clip.name),
        "label": np.array(clip.label),
        "fps": np.array(float(clip.fps)),
        "joint_names": np.array(clip.joint_names),
        "joint_pos_rad": clip.joint_pos_rad,
        "root_pos_C_m": clip.root_pos_C_m,
        "root_quat_wxyz": clip.root_quat_wxyz,
        "hit_frames": np.array(clip.hit_frames, dtype=np.int64),
        "hit_face": np.array(clip.hit_face, dtype="<U2"),
    }
    if clip.foot_planted is not None:
        arrays["foot_planted"] = clip.foot_planted
    path.parent.mkdir(parents=True, exist_ok=True)
    _write_npz_deterministic(path, arrays)
    return path


def load_clip(path: str | Path) -> MotionClip:
    """Read a clip written by :func:`save_clip`; raises :class:`ClipError` on a bad file."""
    path = Path(path)
    if not path.is_file():
        raise ClipError(f"no clip file at {path}")
    try:
        with np.load(path, allow_pickle=False) as z:
            d = {k: z[k] for k in z.files}
    except Exception as exc:  # a truncated or foreign file: say which one
        raise ClipError(f"{path}: not a readable clip file ({exc})") from exc
    missing = {"name", "label", "fps", "joint_names", "joint_pos_rad", "root_pos_C_m",
               "root_quat_wxyz", "hit_frames"} - set(d)  # fmt: skip
    if missing:
        raise ClipError(f"{path}: missing arrays {sorted(missing)}")
    version = int(d.get("format_version", -1))
    if version != _FORMAT_VERSION:
        raise ClipError(f"{path}: clip format version {version}, this code reads {_FORMAT_VERSION}")
    try:
        return MotionClip(
            name=str(d["name"]), label=str(d["label"]), fps=float(d["fps"]),
            joint_names=tuple(d["joint_names"].tolist()), joint_pos_rad=d["joint_pos_rad"],
            root_pos_C_m=d["root_pos_C_m"], root_quat_wxyz=d["root_quat_wxyz"],
            hit_frames=tuple(d["hit_frames"].tolist()),
            foot_planted=d.get("foot_planted"),
            hit_face=tuple(d["hit_face"].tolist()) if "hit_face" in d else (),
        )  # fmt: skip
    except ClipError as exc:
        raise ClipError(f"{path}: {exc}") from exc


def load_dataset(directory: str | Path, labels: tuple[str, ...] | None = None) -> list[MotionClip]:
    """All clips in ``directory`` (``*.npz``, sorted by file name), optionally only ``labels``."""
    directory = Path(directory)
    if not directory.is_dir():
        raise ClipError(f"no clip directory at {directory}")
    clips = [load_clip(p) for p in sorted(directory.glob(f"*{CLIP_FILE_SUFFIX}"))]
    if labels is not None:
        bad = set(labels) - set(STROKE_LABELS)
        if bad:
            raise ClipError(f"unknown labels {sorted(bad)}; known: {STROKE_LABELS}")
        clips = [c for c in clips if c.label in labels]
    if not clips:
        raise ClipError(f"no clips in {directory}" + (f" with labels {labels}" if labels else ""))
    return clips


# Where the committed dataset lives (repository-relative to this package).
DEFAULT_DATASET_DIR = Path(__file__).resolve().parents[1] / "data" / "reference_strokes"
