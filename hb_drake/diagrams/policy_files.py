"""The checkpoint files a ``--policy`` names: a planner + low level stack (``planner.npz``,
``low_level.npz``) or a joint-space policy (``joint_policy.npz``), as ``training.export`` writes
them; the rally and the evaluator build their policy systems from these paths."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

MODEL_BASED = "model-based"


@dataclass(frozen=True)
class PolicyFiles:
    """The checkpoint files of a ``--policy``: a planner + low level stack, or a joint policy."""

    planner: Path | None = None
    low_level: Path | None = None
    joint_policy: Path | None = None


def resolve_policy_files(policy: str) -> PolicyFiles:
    """The checkpoint files of ``--policy`` (all None for model-based).

    A directory holds ``low_level.npz`` (and optionally ``planner.npz``) or ``joint_policy.npz``
    (not both); a single file is a low level or a joint policy by the kind it records.
    """
    if policy in (None, MODEL_BASED):
        return PolicyFiles()
    p = Path(policy)
    if p.is_dir():
        low, joint, planner = p / "low_level.npz", p / "joint_policy.npz", p / "planner.npz"
        if low.is_file() and joint.is_file():
            raise FileNotFoundError(f"{p}: holds both low_level.npz and joint_policy.npz; a "
                                    f"policy directory holds one method's export")  # fmt: skip
        if joint.is_file():
            return PolicyFiles(joint_policy=joint)
        if not low.is_file():
            raise FileNotFoundError(f"{p}: policy directory without low_level.npz or "
                                    f"joint_policy.npz (expected training.export's output)")
        files = PolicyFiles(planner=planner if planner.is_file() else None, low_level=low)
        check_stack(files)
        return files
    if p.is_file():
        from hb_drake.policies.checkpoint import load_policy_checkpoint

        if load_policy_checkpoint(p).kind == "joint_policy":
            return PolicyFiles(joint_policy=p)
        return PolicyFiles(low_level=p)
    raise FileNotFoundError(f"--policy {policy}: neither '{MODEL_BASED}' nor an existing "
                            f"checkpoint file or directory")  # fmt: skip


def resolve_policy(policy: str) -> tuple[str | None, Path | None]:
    """(planner path or None, low-level path) for ``--policy``; (None, None) for model-based.
    A joint policy has neither: see :func:`resolve_policy_files`."""
    files = resolve_policy_files(policy)
    if files.joint_policy is not None:
        raise FileNotFoundError(f"--policy {policy}: a joint-space policy "
                                f"({files.joint_policy.name}), not a planner + low level stack")
    return files.planner, files.low_level


def check_stack(files: PolicyFiles) -> None:
    """Refuse a planner next to a low level other than the one it was trained over (the
    planner's ``extra["low_level_sha256"]``, which Stage 2/3 record, against the file's)."""
    if files.planner is None or files.low_level is None:
        return
    from hb_drake.policies.checkpoint import (
        CheckpointMismatch, file_sha256, load_policy_checkpoint,
    )  # fmt: skip

    want = str(load_policy_checkpoint(files.planner).extra.get("low_level_sha256") or "")
    got = file_sha256(files.low_level)
    if want and got != want:
        raise CheckpointMismatch(files.planner, [
            f"low level: the planner was trained over a low level with SHA-256 {want[:16]}..., "
            f"{files.low_level.name} here is {got[:16]}... (export the planner together with "
            f"the low level it was trained over)"])
