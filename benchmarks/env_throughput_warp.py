"""The mujoco_warp backend's figures for ``python -m benchmarks.run env_throughput --backend warp``.

  - Kernel compile cost: a fresh interpreter builds a warp backend on Warp's CPU device and
    steps it once, first with an empty kernel cache (a temporary directory: the first-use cost)
    and then with the project's cache (training.env.warp_runtime) warm (the cached cost).
    Each runs in its own process because Warp keeps loaded kernels for a process's lifetime.
  - Physics steps/s of the two backends on the same env model (sensors included), the same
    targets, at 16 and 64 worlds: ``RolloutBackend.advance`` (mujoco.rollout) against
    ``WarpBackend.advance`` on the CPU device, timed call by call in one interleaved loop so
    load from other processes falls on both alike (ratios are medians over the rounds).
  - The device-to-host copy of one policy step's sensor samples (on the CPU device a view).
TaskVecEnv with serves on the warp backend against raw mujoco.rollout (the ratio the CPU env is
measured by) is in benchmarks/env_throughput.py.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.registry import Figure
from hb_drake.config import load_config
from training.env import load_env_config
from training.env.mj_model import EnvModel

REPO = Path(__file__).resolve().parents[1]
PROBE = ("from benchmarks.env_throughput_warp import compile_probe; compile_probe()")


def compile_probe(num_worlds: int = 4) -> None:
    """In a subprocess: JSON timings (s) of one warp backend's set-up on the CPU device."""
    t0 = time.perf_counter()
    from training.env.warp_runtime import import_warp

    import_warp()
    from training.env.warp_backend import WarpBackend

    t1 = time.perf_counter()
    env_cfg = load_env_config()
    model = EnvModel(load_config(), env_cfg.tracked_bodies, env_cfg.foot_bodies).model
    t2 = time.perf_counter()
    backend = WarpBackend(model, num_worlds, device="cpu", per_world_models=True)
    ctrl = np.zeros((num_worlds, model.nu))
    backend.advance(ctrl, 20)
    t3 = time.perf_counter()
    backend.advance(ctrl, 20)
    t4 = time.perf_counter()
    print(json.dumps({"import_s": t1 - t0, "first_use_s": t3 - t2, "next_step_s": t4 - t3}))


def _probe(cache_dir: str | None) -> dict:
    env = dict(os.environ)
    if cache_dir is not None:
        env["HB_WARP_KERNEL_CACHE"] = cache_dir
    r = subprocess.run([sys.executable, "-c", PROBE], cwd=REPO, env=env, capture_output=True,
                       text=True, timeout=900)  # fmt: skip
    if r.returncode != 0:
        raise RuntimeError(f"compile probe failed:\n{r.stderr[-2000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def compile_figures() -> list[Figure]:
    with tempfile.TemporaryDirectory(prefix="hb-warp-cache-") as fresh:
        first = _probe(fresh)
    _probe(None)  # fills the project cache if it was empty
    cached = _probe(None)
    note = "4 worlds, CPU device: backend build + first policy step (20 physics steps)"
    return [
        Figure("warp: first use, empty kernel cache", first["first_use_s"], "s", note),
        Figure("warp: first use, project kernel cache warm", cached["first_use_s"], "s", note),
        Figure("warp: one policy step after that", cached["next_step_s"], "s", "4 worlds"),
        Figure("warp: import + init", cached["import_s"], "s"),
    ]


def throughput_figures(sizes=(16, 64), rounds: int = 4, threads: int = 2) -> list[Figure]:
    from training.env.cpu_backend import RolloutBackend
    from training.env.warp_backend import WarpBackend

    env_cfg = load_env_config()
    env_model = EnvModel(load_config(), env_cfg.tracked_bodies, env_cfg.foot_bodies)
    model = env_model.model
    home = env_model.home_qpos(-2.5, 0.0, 0.0)
    state = np.concatenate([[0.0], home, np.zeros(model.nv)])
    nstep = load_config().sim.decimation
    figures = []
    for n in sizes:
        cpu = RolloutBackend(model, n, threads, per_world_models=False)
        warp = WarpBackend(model, n, device="cpu")
        for b in (cpu, warp):
            b.set_states(np.arange(n), np.tile(state, (n, 1)))
        ctrl = np.tile(home[7:], (n, 1))
        times: dict[str, list[float]] = {"rollout": [], "warp": [], "copy": []}
        cpu.advance(ctrl, nstep), warp.advance(ctrl, nstep)  # warm-up
        for _ in range(rounds):
            for name, b in (("rollout", cpu), ("warp", warp)):
                t0 = time.perf_counter()
                b.advance(ctrl, nstep)
                times[name].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            warp._samples[nstep].numpy()
            times["copy"].append(time.perf_counter() - t0)
        t = {k: np.asarray(v) for k, v in times.items()}
        note = f"{n} worlds, {nstep} substeps, rollout {threads} threads, median of {rounds}"
        figures += [
            Figure(f"mujoco.rollout backend, {n} worlds", n * nstep / np.median(t["rollout"]),
                   "phys steps/s", note),  # fmt: skip
            Figure(f"warp backend on CPU, {n} worlds", n * nstep / np.median(t["warp"]),
                   "phys steps/s", note),  # fmt: skip
            Figure(f"warp on CPU / mujoco.rollout, {n} worlds",
                   float(np.median(t["rollout"] / t["warp"])), "x", "same rounds"),
            Figure(f"warp: device->host copy of the samples, {n} worlds",
                   float(np.median(t["copy"])) * 1e3, "ms",
                   "per policy step; on the CPU device a view, not a copy"),
        ]  # fmt: skip
        cpu.close(), warp.close()
    return figures


def warp_figures(threads: int = 2) -> list[Figure]:
    return compile_figures() + throughput_figures(threads=threads)
