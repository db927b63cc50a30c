"""The two refusals of the policy checkpoint format: an unreadable or inconsistent file, and a
valid file that does not fit the runtime (every difference listed)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path


class CheckpointError(ValueError):
    """The file is not a readable, self-consistent hb_drake policy checkpoint."""


class CheckpointMismatch(CheckpointError):
    """The checkpoint is valid but does not fit what the caller runs (see ``differences``)."""

    def __init__(self, path: str | Path, differences: Sequence[str]):
        self.path = str(path)
        self.differences = tuple(differences)
        lines = "\n  - ".join(self.differences)
        super().__init__(f"{path}: checkpoint refused, it does not match this runtime:"
                         f"\n  - {lines}")
