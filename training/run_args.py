"""What every ``python -m training.train`` entry point (Stage 1, Stages 2/3 and the baselines)
does with its shared arguments: config overrides, the torch device under torchrun, the run
directory's checkpoints, the per-rank and per-resume seed, the resume message."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import torch

from training.env.backend import backend_for_device
from training.runner import checkpoints

RESUME_SEED_STRIDE = 7919  # a resumed run draws fresh episodes: seed + stride x (iteration + 1)
RANK_SEED_STRIDE = 1000  # each torchrun rank its own worlds: seed + stride x rank


class ArgumentError(ValueError):
    """A command line that cannot run; the message is printed as ``error: ...`` (exit 2)."""


def run_overrides(args, *, threads: bool = True) -> dict:
    """The stage config overrides of ``--num-envs``, ``--iterations``, ``--threads`` (when
    ``threads``) and ``--seed``."""
    o: dict = {"training": {}}
    if args.num_envs is not None:
        o["training"]["num_envs"] = args.num_envs
    if args.iterations is not None:
        o["training"]["iterations"] = args.iterations
    if threads and getattr(args, "threads", None) is not None:
        o["training"]["env_threads"] = args.threads
    if args.seed is not None:
        o["seed"] = args.seed
    return o


def resolve_device(device: str, backend: str | None, *,
                   multi_process_cpu: bool) -> tuple[str, str]:  # fmt: skip
    """(torch device, physics backend) of ``--device`` and ``--backend`` (None: the device's
    default backend): under torchrun (WORLD_SIZE > 1) a cuda device becomes cuda:LOCAL_RANK
    (rsl-rl requires it); ``multi_process_cpu`` False refuses multi-process CPU runs.

    Raises:
        ArgumentError: cuda without a CUDA device, or a refused multi-process CPU run.
    """
    if int(os.getenv("WORLD_SIZE", "1")) > 1:
        if device.startswith("cuda"):
            device = f"cuda:{int(os.getenv('LOCAL_RANK', '0'))}"
        elif not multi_process_cpu:
            raise ArgumentError("multi-process training (WORLD_SIZE > 1) needs --device cuda")
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ArgumentError("--device cuda but torch sees no CUDA device")
    return device, backend or backend_for_device(device)


def existing_checkpoints(out: Path, resume: bool) -> list[Path]:
    """The run directory's checkpoints, oldest first, when resuming ([] for a new run).

    Raises:
        ArgumentError: ``out`` holds checkpoints and ``resume`` is False.
    """
    existing = checkpoints(out) if out.is_dir() else []
    if existing and not resume:
        raise ArgumentError(f"{out} already holds checkpoints; pass --resume to continue or "
                            f"choose another --out")  # fmt: skip
    return existing if resume else []


def run_seed(seed: int, existing: list[Path]) -> int:
    """The env seed of this process: the config seed, per torchrun rank, per resume."""
    seed += RANK_SEED_STRIDE * int(os.getenv("RANK", "0"))
    if existing:
        seed += RESUME_SEED_STRIDE * (int(existing[-1].stem.split("_")[1]) + 1)
    return seed


def resume(runner, existing: list[Path]) -> None:
    """Load the newest checkpoint into ``runner`` when resuming, saying where it continues."""
    if existing:
        nxt = runner.resume_from(existing[-1])
        print(f"resumed from {existing[-1]} (continuing at iteration {nxt})", file=sys.stderr)
