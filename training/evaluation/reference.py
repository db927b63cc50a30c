"""The JFID reference set: Stage 1 positive rollouts when a Stage 1 run is given, else the
committed reference clips (``training/data/reference_strokes``).

Either source is a directory of ``.npz`` files, each with ``joint_pos_rad`` (T, 29, JOINT_NAMES
order) at ``fps`` (50 Hz; ``fps`` may be absent for rollouts saved at the policy rate) and
optionally ``joint_vel_radps`` (T, 29); without it the velocities are central differences
(``np.gradient``), as ``MotionClip.joint_vel_radps`` computes them. A Stage 1 run directory is
searched for its rollouts in ``positive_rollouts/``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hb_drake.evaluation.jfid import WindowStats, frame_features, window_vectors
from hb_drake.models.robot_table import robot_table

REFERENCE_CLIPS_DIR = Path(__file__).resolve().parents[1] / "data" / "reference_strokes"
ROLLOUTS_SUBDIR = "positive_rollouts"
_RATE_HZ = 50.0


@dataclass
class ReferenceSet:
    """The reference windows' moments and where they came from."""

    kind: str  # "stage1_positive_rollouts" | "reference_clips"
    path: str
    files: int
    stats: WindowStats

    def describe(self) -> dict:
        return {"kind": self.kind, "path": self.path, "files": self.files,
                "windows": int(self.stats.n)}  # fmt: skip


def load_reference(stage1_run: str | Path | None = None) -> ReferenceSet:
    """The reference set (module docstring); raises with a clear message on a bad source."""
    if stage1_run is not None:
        root = Path(stage1_run)
        d = root / ROLLOUTS_SUBDIR if (root / ROLLOUTS_SUBDIR).is_dir() else root
        kind = "stage1_positive_rollouts"
    else:
        d, kind = REFERENCE_CLIPS_DIR, "reference_clips"
    files = sorted(d.glob("*.npz")) if d.is_dir() else []
    if not files:
        raise FileNotFoundError(f"JFID reference: no .npz rollouts/clips in {d}")
    q_home = robot_table().home_q_rad()
    stats = None
    for p in files:
        with np.load(p, allow_pickle=False) as z:
            if "joint_pos_rad" not in z:
                raise ValueError(f"JFID reference {p}: no joint_pos_rad array")
            q = z["joint_pos_rad"].astype(float)
            fps = float(z["fps"]) if "fps" in z else _RATE_HZ
            if abs(fps - _RATE_HZ) > 1e-9:
                raise ValueError(f"JFID reference {p}: {fps} Hz, the windows need {_RATE_HZ} Hz")
            v = z["joint_vel_radps"].astype(float) if "joint_vel_radps" in z else \
                np.gradient(q, 1.0 / fps, axis=0)
        x = window_vectors(frame_features(q, v, q_home))
        s = WindowStats.of(x)
        stats = s if stats is None else stats + s
    return ReferenceSet(kind, str(d), len(files), stats)
