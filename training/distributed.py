"""Multi-process training: rsl-rl-lib's OnPolicyRunner with the collective backend chosen by
device.

rsl-rl-lib's ``OnPolicyRunner._configure_multi_gpu`` always initializes NCCL and requires the
device cuda:LOCAL_RANK. :class:`DistributedOnPolicyRunner` keeps that for CUDA devices and, on
the CPU, initializes gloo instead (NCCL has no CPU transport), so

    torchrun --nproc_per_node=2 -m training.train --stage 1 --device cpu ...

runs data-parallel PPO on one machine's cores: every rank steps its own worlds (the CLI seeds
rank r with seed + 1000 r), rsl-rl broadcasts rank 0's parameters before learning and averages
the gradients of every update (``PPO.reduce_parameters``), so the weights stay identical; only
rank 0's logger writes (rsl-rl's ``Logger`` disables the others) and only rank 0 checkpoints.
"""

from __future__ import annotations

import os

import torch
import torch.distributed as dist
from rsl_rl.runners import OnPolicyRunner


def collective_backend(device: str | torch.device) -> str:
    """The torch.distributed backend for ``device``: "nccl" on CUDA, "gloo" on the CPU."""
    kind = torch.device(device).type
    if kind == "cuda":
        return "nccl"
    if kind == "cpu":
        return "gloo"
    raise ValueError(f"no collective backend for device {device!r} (expected cpu or cuda)")


class DistributedOnPolicyRunner(OnPolicyRunner):
    """OnPolicyRunner whose multi-process set-up picks gloo on the CPU (see the module)."""

    def _configure_multi_gpu(self) -> None:
        world_size = int(os.getenv("WORLD_SIZE", "1"))
        if world_size <= 1 or collective_backend(self.device) == "nccl":
            super()._configure_multi_gpu()  # rsl-rl's own path: single process, or NCCL
            return
        self.gpu_world_size = world_size
        self.is_distributed = True
        self.gpu_local_rank = int(os.getenv("LOCAL_RANK", "0"))
        self.gpu_global_rank = int(os.getenv("RANK", "0"))
        if not 0 <= self.gpu_global_rank < world_size:
            raise ValueError(f"RANK {self.gpu_global_rank} is outside WORLD_SIZE {world_size}")
        # The keys rsl-rl's algorithms read (PPO's multi_gpu_cfg).
        self.cfg["multi_gpu"] = {"global_rank": self.gpu_global_rank,
                                 "local_rank": self.gpu_local_rank, "world_size": world_size}
        if not dist.is_initialized():
            dist.init_process_group(backend="gloo", rank=self.gpu_global_rank,
                                    world_size=world_size)  # fmt: skip


def shutdown() -> None:
    """Tear the process group down at the end of a run (no-op when none was started)."""
    if dist.is_available() and dist.is_initialized():
        dist.destroy_process_group()
