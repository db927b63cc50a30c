"""Training-env throughput: BatchedWorlds / TaskVecEnv on CPU vs the raw rate of
``mujoco.rollout`` on the same model with the same substeps (the machine's physical limit) and
vs a naive Python loop of ``mj_step`` per world.

Figures: policy steps x worlds per second and physics steps per second. The raw rollout steps
the project's MJCF as loaded (robot + MuJoCo shuttle body, no sensors), ``decimation``
substeps per call, with zero control (the machine's limit), and a second raw row with the
home-posture targets the env runs with (zero control lets the robot collapse, which changes the
contact load). The variants are timed call by call in one interleaved loop, so load from other
processes on the shared machine falls on all of them alike; rates and ratios are medians over the rounds (a load burst spoils a round, not the figure).
``--backend warp`` (``python -m benchmarks.run env_throughput --backend warp``) measures the
mujoco_warp backend on Warp's CPU device instead: kernel compile cost (first use and cached) and
physics steps/s against mujoco.rollout (benchmarks/env_throughput_warp.py). GPU sizes are
measured by benchmarks/gpu_check.sh.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
import torch
from mujoco import rollout

from benchmarks.registry import Figure, benchmark
from hb_drake.config import load_config
from hb_drake.models import g1_racket_mjcf
from training.env import BatchedWorlds, StandTask, TaskVecEnv, load_env_config
from training.env.mj_model import FULL_PHYSICS


class _RawRollout:
    """mujoco.rollout of the shared MJCF, one call per policy step, state carried over."""

    def __init__(self, n_worlds: int, substeps: int, threads: int, targets: np.ndarray | None):
        self.model = mujoco.MjModel.from_xml_path(str(g1_racket_mjcf()))
        data = mujoco.MjData(self.model)
        probe = BatchedWorlds(num_worlds=1)  # the home standing qpos (robot part of the model)
        data.qpos[:probe.model.nq] = probe.env_model.home_qpos(-2.5, 0.0, 0.0)
        probe.close()
        state = np.empty(mujoco.mj_stateSize(self.model, FULL_PHYSICS))
        mujoco.mj_getState(self.model, data, state, FULL_PHYSICS)
        self.states = np.tile(state, (n_worlds, 1))
        self.ctrl = np.zeros((n_worlds, substeps, self.model.nu))
        if targets is not None:
            self.ctrl[:] = targets
        self.datas = [mujoco.MjData(self.model) for _ in range(threads)]
        self.pool = rollout.Rollout(nthread=threads)

    def __call__(self) -> None:
        out, _ = self.pool.rollout(self.model, self.datas, self.states, self.ctrl)
        self.states = out[:, -1].copy()

    def close(self) -> None:
        self.pool.close()


def _worlds(n_worlds: int, threads: int, serves: bool, backend: str = "cpu") -> BatchedWorlds:
    """Worlds with every shuttle in flight from the start (serves=False: launched by hand, no
    serve sampling) or with the serve schedule in steady state (first serves staggered over one
    serve interval, so serve sampling runs at its average rate)."""
    cfg = load_config()
    lo, hi = cfg.serve.interval_range_s
    overrides = ({"first_serve_delay_range_s": [0.0, 0.5 * (lo + hi)]} if serves
                 else {"serves_enabled": False})  # fmt: skip
    return BatchedWorlds(cfg, n_worlds, seed=0, threads=threads, backend=backend,
                         device="cpu" if backend == "warp" else None,
                         env_cfg=load_env_config(overrides=overrides))  # fmt: skip


def _launch_by_hand(worlds: BatchedWorlds) -> None:
    n = worlds.num_worlds
    worlds.shuttle.launch(np.arange(n), np.tile([4.0, 0.0, 1.5], (n, 1)),
                          np.tile([-3.0, 0.0, 9.0], (n, 1)), np.full(n, 0.2))  # fmt: skip


def _python_loop_rate(n_worlds: int, substeps: int, calls: int) -> float:
    model = mujoco.MjModel.from_xml_path(str(g1_racket_mjcf()))
    datas = [mujoco.MjData(model) for _ in range(n_worlds)]
    t0 = time.perf_counter()
    for _ in range(calls):
        for d in datas:
            for _ in range(substeps):
                mujoco.mj_step(model, d)
    return n_worlds * substeps * calls / (time.perf_counter() - t0)


def _serve_cost_s(count: int = 5) -> float:
    from hb_drake.physics.serves import sample_serve

    cfg = load_config()
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    for _ in range(count):
        sample_serve(rng, cfg.serve, cfg.shuttle, np.array(cfg.robot.base_xy_m), 0.0)
    return (time.perf_counter() - t0) / count


def _warp_env_ratio(n_worlds: int = 64, rounds: int = 3, threads: int = 2) -> list[Figure]:
    """TaskVecEnv (StandTask, serves in steady state) on the warp backend vs raw rollout."""
    nstep = load_config().sim.decimation
    worlds = _worlds(n_worlds, threads, serves=True, backend="warp")
    env = TaskVecEnv(worlds, StandTask(n_worlds))
    raw = _RawRollout(n_worlds, nstep, threads, worlds.home_q_rad)
    zeros = torch.zeros(n_worlds, 29)
    env.step(zeros), raw()
    t_env, t_raw = [], []
    for _ in range(rounds):
        t0 = time.perf_counter()
        env.step(zeros)
        t_env.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        raw()
        t_raw.append(time.perf_counter() - t0)
    env.close(), raw.close()
    return [Figure("TaskVecEnv with serves on warp(CPU) / raw rollout",
                   float(np.sum(t_raw) / np.sum(t_env)), "x",
                   f"{n_worlds} worlds, summed over {rounds} rounds")]  # fmt: skip


def _time_parts(worlds: BatchedWorlds) -> dict[str, float]:
    """Accumulated seconds of the parts of ``worlds.step``: the backend's physics (with
    sensors), the serve draws (launch solves) and the shuttle's per-physics-step update
    (wrapping the instance's callables; the totals fill in as the worlds step)."""
    totals = {"physics": 0.0, "serve draws": 0.0, "shuttle": 0.0}

    def timed(name, fn):
        def wrapper(*args):
            t0 = time.perf_counter()
            out = fn(*args)
            totals[name] += time.perf_counter() - t0
            return out

        return wrapper

    worlds.backend.advance = timed("physics", worlds.backend.advance)
    worlds._draw_due_serves = timed("serve draws", worlds._draw_due_serves)
    worlds.shuttle.physics_step = timed("shuttle", worlds.shuttle.physics_step)
    return totals


@benchmark("env_throughput")
def run(n_worlds: int = 64, calls: int = 60, threads: int = 2, backend: str = "cpu"
        ) -> list[Figure]:  # fmt: skip
    if backend == "warp":
        from benchmarks.env_throughput_warp import warp_figures

        return warp_figures(threads=threads) + _warp_env_ratio(n_worlds, threads=threads)
    if backend != "cpu":
        raise ValueError(f"unknown backend {backend!r}; expected 'cpu' or 'warp'")
    substeps = load_config().sim.decimation
    home = BatchedWorlds(num_worlds=1)
    home_targets = home.home_q_rad
    home.close()
    raw_zero = _RawRollout(n_worlds, substeps, threads, None)
    raw_home = _RawRollout(n_worlds, substeps, threads, home_targets)
    worlds = _worlds(n_worlds, threads, serves=False)
    _launch_by_hand(worlds)
    env = TaskVecEnv(_worlds(n_worlds, threads, serves=False), StandTask(n_worlds))
    _launch_by_hand(env.worlds)
    env_serves = TaskVecEnv(_worlds(n_worlds, threads, serves=True), StandTask(n_worlds))
    parts = _time_parts(env_serves.worlds)
    targets = np.tile(home_targets, (n_worlds, 1))
    zeros = torch.zeros(n_worlds, 29)
    variants = {
        "raw_zero": raw_zero, "raw_home": raw_home, "worlds": lambda: worlds.step(targets),
        "env": lambda: env.step(zeros), "env_serves": lambda: env_serves.step(zeros),
    }  # fmt: skip
    times = {k: [] for k in variants}
    for fn in variants.values():  # warm-up (thread pools, caches)
        fn()
    for _ in range(calls):
        for name, fn in variants.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    breakdown = {k: 1e3 * v / (calls + 1) for k, v in parts.items()}  # + the warm-up call
    for closable in (raw_zero, raw_home, worlds, env, env_serves):
        closable.close()
    # Medians over rounds: a load burst from another process spoils a round, not the figure.
    t = {k: np.asarray(v) for k, v in times.items()}
    rate = {k: n_worlds * substeps / float(np.median(v)) for k, v in t.items()}

    def ratio(a: str, b: str) -> float:
        return float(np.median(t[b] / t[a]))

    loop = _python_loop_rate(min(n_worlds, 16), substeps, max(2, calls // 8))
    serve_s = _serve_cost_s()
    note = f"{n_worlds} worlds, {substeps} substeps, {threads} threads"
    return [
        Figure("raw mujoco.rollout, zero control", rate["raw_zero"], "phys steps/s", note),
        Figure("raw mujoco.rollout, home targets", rate["raw_home"], "phys steps/s", note),
        Figure("BatchedWorlds.step, shuttles in flight", rate["worlds"], "phys steps/s", note),
        Figure("TaskVecEnv.step (StandTask), shuttles in flight", rate["env"], "phys steps/s",
               note),  # fmt: skip
        Figure("TaskVecEnv.step (StandTask), shuttles in flight", rate["env"] / substeps,
               "pol steps*worlds/s", note),  # fmt: skip
        Figure("TaskVecEnv.step with serves (steady state)",
               n_worlds * substeps * calls / float(t["env_serves"].sum()), "phys steps/s",
               note + ", mean"),  # fmt: skip
        Figure("naive Python loop of mj_step (1 thread)", loop, "phys steps/s"),
        Figure("sample_serve (launch solve) per serve", serve_s * 1e3, "ms"),
        Figure("TaskVecEnv / raw rollout (zero control)", ratio("env", "raw_zero"), "x",
               "goal >= 0.8; median over rounds"),  # fmt: skip
        Figure("TaskVecEnv / raw rollout (home targets)", ratio("env", "raw_home"), "x",
               "goal >= 0.8"),  # fmt: skip
        # Serve draws happen in 1 round of every serve_draw_period_s: a median would hide them,
        # so this ratio is of the summed times (includes load bursts, hence conservative).
        Figure("TaskVecEnv with serves / raw (home targets)",
               float(t["raw_home"].sum() / t["env_serves"].sum()), "x",
               "goal >= 0.8; summed times"),  # fmt: skip
        Figure("TaskVecEnv / raw (home targets), summed times",
               float(t["raw_home"].sum() / t["env"].sum()), "x", "same rounds, for comparison"),
        *[Figure(f"TaskVecEnv with serves, per policy step: {k}", v, "ms", "mean")
          for k, v in breakdown.items()],
        Figure("BatchedWorlds / raw rollout (home targets)", ratio("worlds", "raw_home"), "x"),
        Figure("TaskVecEnv / naive Python loop", rate["env"] / loop, "x"),
    ]
