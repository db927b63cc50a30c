"""Runs an evaluation: the protocol's blocks across a process pool, every finished serve written
at once (``hb_drake.evaluation.records``), a progress bar with the success rate so far, and the
outputs (serves.csv, metrics.json) rewritten after every block and on every exit path (Ctrl-C,
a crash), so a stopped run keeps every finished serve and says how many.

Blocks whose serves are all in the run directory already are skipped (a stopped run resumes).
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import queue as queue_mod
import signal
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

from hb_drake.evaluation.protocol import blocks
from hb_drake.evaluation.records import load_rows, write_serve

ENGINES = ("drake", "mujoco")
_ENGINE_CACHE: dict = {}
_PARENT_POLL_S = 1.0  # how often a worker checks that the evaluation that started it is alive


class Terminated(BaseException):
    """The evaluation got SIGTERM: raised in its main thread so the stop runs the same path as
    Ctrl-C (workers stopped, outputs written with every finished serve)."""


@contextlib.contextmanager
def sigterm_stops():
    """While inside, SIGTERM raises :class:`Terminated` (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def _raise(signum, frame):
        raise Terminated("SIGTERM")

    previous = signal.signal(signal.SIGTERM, _raise)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _exit_with_parent(parent_pid: int) -> None:
    """Worker initializer: end this worker when the evaluation process is gone (killed outright,
    so its own clean-up never ran) instead of playing on into its run directory."""

    def watch():
        while True:
            time.sleep(_PARENT_POLL_S)
            if os.getppid() != parent_pid:
                os._exit(3)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def make_engine(engine: str, config, player: str):
    """The engine object for ``engine`` (``drake`` | ``mujoco``)."""
    if engine == "drake":
        from hb_drake.evaluation.drake_engine import DrakeEngine

        return DrakeEngine(config, player)
    if engine == "mujoco":
        from training.evaluation.mujoco_engine import MujocoEngine

        return MujocoEngine(config, player)
    raise ValueError(f"unknown engine {engine!r}; choose one of {ENGINES}")


@dataclass(frozen=True)
class BlockTask:
    engine: str
    config: object
    player: str
    out_dir: str
    block_index: int
    first: int
    stop: int


def play_block(task: BlockTask, progress=None) -> int:
    """Play one block, writing each serve as it is judged; returns the serves written.
    ``progress``: a queue (or callable) told (serve_index, outcome) per serve."""
    key = (task.engine, task.player, task.config)  # HbConfig is frozen (hashable)
    if key not in _ENGINE_CACHE:
        _ENGINE_CACHE.clear()
        _ENGINE_CACHE[key] = make_engine(task.engine, task.config, task.player)
    engine = _ENGINE_CACHE[key]
    count = 0

    def on_serve(result):
        nonlocal count
        write_serve(task.out_dir, result)
        count += 1
        if progress is not None:
            item = (result.row["serve_index"], result.row["outcome"])
            progress(item) if callable(progress) else progress.put(item)

    engine.play_block(task.block_index, task.first, task.stop, on_serve)
    return count


def pending_blocks(out_dir: Path, serves: int, block_serves: int) -> list[tuple[int, int, int]]:
    """(block index, first, stop) of the blocks not yet complete in ``out_dir``."""
    done = {r["serve_index"] for r in load_rows(out_dir)}
    return [(b, a, z) for b, (a, z) in enumerate(blocks(serves, block_serves))
            if not all(j in done for j in range(a, z))]  # fmt: skip


def run_blocks(tasks: list[BlockTask], workers: int, on_progress, on_block_done) -> None:
    """Play ``tasks`` in-process (workers = 1) or on a pool of ``workers`` processes.
    ``on_progress((j, outcome))`` per serve, ``on_block_done()`` per finished block."""
    if workers <= 1:
        for t in tasks:
            play_block(t, on_progress)
            on_block_done()
        return
    ctx = mp.get_context("spawn")  # no forked copies of the parent's Drake/MuJoCo objects
    with ctx.Manager() as manager:
        q = manager.Queue()
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                   initializer=_exit_with_parent, initargs=(os.getpid(),))
        try:
            futures = {pool.submit(play_block, t, q) for t in tasks}
            while futures:
                done, futures = wait(futures, timeout=0.5, return_when=FIRST_COMPLETED)
                _drain(q, on_progress)
                for f in done:
                    f.result()  # re-raise a worker's exception here
                    on_block_done()
            _drain(q, on_progress)
        except BaseException:
            for f in futures:
                f.cancel()
            _drain(q, on_progress)
            _stop_workers(pool)
            raise
        pool.shutdown(wait=True)


def _drain(q, on_progress) -> None:
    while True:
        try:
            on_progress(q.get_nowait())
        except queue_mod.Empty:
            return


def _stop_workers(pool) -> None:
    """Terminate the pool's worker processes (their finished serves are already on disk)."""
    procs = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    deadline = time.monotonic() + 10.0
    for p in procs:
        p.join(max(0.0, deadline - time.monotonic()))
