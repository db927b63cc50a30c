"""The Stage 1 low-level policy, frozen, as Stage 2 and 3 run it: [z, s, a_{t-1}] -> joint targets.

Loaded from what Stage 1 leaves behind: a run directory or ``model_*.pt`` (exported on the spot
with ``training.export``, the same export the Drake runtime loads) or an export directory
holding ``low_level.npz``. Inference is the checkpoint's network as a torch module with
``requires_grad`` off, run under ``no_grad`` and never handed to an optimizer: Stages 2 and 3
train only the planner. Torch rather than the checkpoint's own NumPy ``act``: batched over
worlds, NumPy's BLAS took 180-190 ms per policy step for 32 worlds on the shared 2-core machine
against 8 ms for torch on one thread (measured in one run); the outputs agree to float32
round-off (tested). The exact file the
weights came from is recorded (``source``) and its SHA-256 (``sha256``), so a run states which
low-level it was trained over.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import torch

from hb_drake.policies.checkpoint import PolicyCheckpoint, load_policy_checkpoint
from training.export_common import file_sha256
from training.tasks.stage2_terms import BatchedAssembler

LOW_LEVEL_FILE = "low_level.npz"


def resolve_low_level(source: str | Path, export_dir: str | Path | None = None) -> Path:
    """The ``low_level.npz`` for ``source``: an export directory or file as is; a Stage 1 run
    directory / ``model_*.pt`` is exported into ``export_dir`` (default ``<run>/export``)."""
    p = Path(source)
    if not str(source):
        raise ValueError("no low-level policy given (--low-level RUN_OR_CKPT or task.low_level)")
    if p.is_file() and p.suffix == ".npz":
        return p
    if p.is_dir() and (p / LOW_LEVEL_FILE).is_file():
        return p / LOW_LEVEL_FILE
    if p.is_dir() and (p / "export" / LOW_LEVEL_FILE).is_file() and export_dir is None:
        return p / "export" / LOW_LEVEL_FILE
    if (p.is_dir() and any(p.glob("model_*.pt"))) or (p.is_file() and p.suffix == ".pt"):
        from training.export import export_stage1

        run = p if p.is_dir() else p.parent
        out = Path(export_dir) if export_dir is not None else run / "export"
        return export_stage1(p, out)["low_level"]
    raise FileNotFoundError(f"{source}: not a low_level.npz, an export directory, a Stage 1 run "
                            f"directory or a model_*.pt")  # fmt: skip


class FrozenLowLevel:
    """A ``low_level`` checkpoint run batched: z (N, 8) + named robot groups -> (raw action,
    joint targets rad), both (N, 29)."""

    def __init__(self, checkpoint: PolicyCheckpoint | str | Path):
        if isinstance(checkpoint, PolicyCheckpoint):
            self.checkpoint = checkpoint
        else:
            self.checkpoint = load_policy_checkpoint(checkpoint)
        ck = self.checkpoint
        if ck.kind != "low_level":
            raise ValueError(f"{ck.path}: a {ck.kind!r} checkpoint, the planner needs a low_level")
        self.source = ck.path
        self.sha256 = file_sha256(ck.path) if ck.path else ""
        self.latent_dim = int(ck.latent_dim)
        self.num_actions = int(ck.arch.output_dim)
        self.assembler = BatchedAssembler(ck.obs_names, self.latent_dim)
        self.action_scale = np.asarray(ck.action_scale)
        self.action_offset = np.asarray(ck.action_offset)
        self.net = ck.torch_module().eval()
        for p in self.net.parameters():
            p.requires_grad_(False)
        self._mean = torch.as_tensor(ck.obs_mean, dtype=torch.float32)
        self._inv_std = torch.as_tensor(1.0 / ck.obs_std, dtype=torch.float32)

    @property
    def groups(self) -> list[str]:
        return self.assembler.groups

    def act(self, z: np.ndarray, terms: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """(raw action, joint targets) for latents ``z`` and the other groups in ``terms``."""
        obs = self.assembler.assemble({**terms, "z": np.clip(z, -1.0, 1.0)})
        with torch.no_grad():
            x = (torch.as_tensor(obs, dtype=torch.float32) - self._mean) * self._inv_std
            raw = self.net(x).double().numpy()
        return raw, self.checkpoint.command(raw)

    def parameter_digest(self) -> str:
        """SHA-256 of the in-memory weights, the checkpoint's and the torch module's (to show
        they never change)."""
        h = hashlib.sha256()
        for k in sorted(self.checkpoint.params):
            h.update(k.encode())
            h.update(np.ascontiguousarray(self.checkpoint.params[k]).tobytes())
        for k, v in sorted(self.net.state_dict().items()):
            h.update(k.encode())
            h.update(v.detach().contiguous().numpy().tobytes())
        return h.hexdigest()
