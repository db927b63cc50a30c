"""Warp set-up for the mujoco_warp backend: the import, the kernel cache directory, the device.

Kernel cache. Warp compiles mujoco_warp's kernels on first use (measured on the 2-core CPU
machine: ~45 s for the G1 model on the CPU device, ~2 s to load them from the cache later) and
caches the binaries on disk. The project chooses that directory so that every process of a run
(tests, benchmarks, torchrun ranks) shares one cache and compiles once:

  - ``$HB_WARP_KERNEL_CACHE`` when set;
  - else ``$XDG_CACHE_HOME/hb_drake/warp-kernels`` (``~/.cache/hb_drake/warp-kernels``).

Warp adds its own version as a sub-directory, so a Warp upgrade recompiles instead of loading
stale binaries. Deleting the directory forces a fresh compile (the benchmark's first-use figure
does that in a temporary directory).

Device: "cpu" is Warp's CPU device (mujoco_warp supports it for development and testing; it
is correct but slow), "cuda" / "cuda:N" a GPU. Under torchrun without an explicit device each
rank takes cuda:LOCAL_RANK.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

CACHE_ENV = "HB_WARP_KERNEL_CACHE"
_configured = False


def kernel_cache_dir() -> Path:
    """The project's Warp kernel cache directory (see the module docstring)."""
    explicit = os.environ.get(CACHE_ENV)
    if explicit:
        return Path(explicit).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "hb_drake" / "warp-kernels"


def _configure(wp) -> None:
    """Point Warp at the project's kernel cache and initialize it (once per process: Warp
    resolves the directory to its versioned sub-directory at init, and modules read the config
    when they build, so setting the base directory again later would move the cache)."""
    cache = kernel_cache_dir()
    cache.mkdir(parents=True, exist_ok=True)
    versioned = Path(os.path.realpath(cache)) / str(wp.config.version)
    wp.config.kernel_cache_dir = str(cache)
    if hasattr(wp, "LOG_WARNING"):  # Warp's greeting and per-module load lines are INFO
        wp.config.log_level = wp.LOG_WARNING
    else:
        wp.config.quiet = True
    wp.init()
    if Path(os.path.realpath(wp.config.kernel_cache_dir)) != versioned:
        # Warp was initialized before (by other code): its init did not see the setting.
        versioned.mkdir(parents=True, exist_ok=True)
        wp.config.kernel_cache_dir = str(versioned)
    if not any(versioned.iterdir()):
        print(f"mujoco_warp: empty kernel cache {versioned}: the first step compiles the "
              f"kernels (about a minute on a CPU)", file=sys.stderr)  # fmt: skip


def import_warp():
    """``(mujoco_warp, warp)`` with Warp initialized on the project's kernel cache.

    Raises:
        RuntimeError: mujoco_warp / warp-lang are not installed (the ``gpu`` extra).
    """
    try:
        import warp as wp
    except ImportError as e:  # depends on the environment
        raise RuntimeError(
            "backend 'warp' needs the optional extra 'gpu' (mujoco-warp, warp-lang): install "
            "requirements-gpu.lock, or use backend='cpu'") from e  # fmt: skip
    global _configured
    if not _configured:
        _configure(wp)
        _configured = True
    try:
        import mujoco_warp as mjw
    except ImportError as e:  # depends on the environment
        raise RuntimeError("backend 'warp' needs mujoco-warp (requirements-gpu.lock)") from e
    return mjw, wp


def resolve_device(wp, device: str | None) -> str:
    """The Warp device name for ``device`` ("cpu", "cuda", "cuda:N" or None).

    None means cuda:LOCAL_RANK under torchrun, else Warp's default device. A CUDA device that
    does not exist is a clear error, never a silent fall-back to the CPU.
    """
    if device is None:
        rank = os.environ.get("LOCAL_RANK")
        device = f"cuda:{rank}" if rank is not None else str(wp.get_device())
    device = str(device)
    if device == "cpu":
        return "cpu"
    if device == "cuda" or device.startswith("cuda:"):
        count = wp.get_cuda_device_count()
        index = 0 if device == "cuda" else int(device.split(":", 1)[1])
        if index >= count:
            raise RuntimeError(f"backend 'warp': device {device!r} requested but Warp sees "
                               f"{count} CUDA device(s); use device='cpu'")  # fmt: skip
        return f"cuda:{index}"
    raise ValueError(f"unknown warp device {device!r}; expected 'cpu' or 'cuda[:N]'")
