"""Reference strokes ("limited human motion data"): clip format, GMR import, synthesizer.

- :mod:`training.motions.clip`: :class:`MotionClip`, ``save_clip`` / ``load_clip`` (.npz),
  ``load_dataset`` (the committed dataset is ``DEFAULT_DATASET_DIR`` =
  ``training/data/reference_strokes/``).
- :mod:`training.motions.gmr_loader`: ``load_gmr_motion`` for GMR-retargeted ``.pkl`` files.
- :mod:`training.motions.forward_kinematics`: ``racket_pose_C(clip)`` (the reference racket
  pose per frame), foot poses, centre of mass, on the project's Drake model.
- :mod:`training.motions.synthesizer` / :mod:`training.motions.strokes`: the keyframe scripts
  and the IK synthesizer that builds the dataset.
- CLI: ``python -m training.motions synthesize --out DIR`` / ``show CLIP [--out PNG]``.

The forward-kinematics and synthesizer modules import pydrake; importing this package does not.
"""

from training.motions.clip import (
    CLIP_FPS, DEFAULT_DATASET_DIR, STROKE_LABELS, ClipError, MotionClip, load_clip, load_dataset,
    save_clip,
)  # fmt: skip
from training.motions.gmr_loader import GmrFormatError, load_gmr_motion


def racket_pose_C(clip: MotionClip):
    """Reference racket pose per frame: p_CR (T, 3) m, R_CR (T, 3, 3) (see forward_kinematics)."""
    from training.motions.forward_kinematics import racket_pose_C as _racket_pose_C

    return _racket_pose_C(clip)


__all__ = [
    "CLIP_FPS", "DEFAULT_DATASET_DIR", "STROKE_LABELS", "ClipError", "GmrFormatError",
    "MotionClip", "load_clip", "load_dataset", "load_gmr_motion", "racket_pose_C", "save_clip",
]  # fmt: skip
