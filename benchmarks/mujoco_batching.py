"""MuJoCo mj_step rate of the G1+racket model: one world stepped in Python vs mujoco.rollout.

How much batching through ``mujoco.rollout`` (C++ loop, 2 threads) buys on this machine.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
from mujoco import rollout

from benchmarks.registry import Figure, benchmark
from hb_drake.models import g1_racket_mjcf


def _standing_state(model: mujoco.MjModel) -> np.ndarray:
    from hb_drake.models import robot_table

    data = mujoco.MjData(model)
    table = robot_table()
    adr = [model.joint(n).qposadr[0] for n in table.home_joint_positions_rad]
    data.qpos[adr] = list(table.home_joint_positions_rad.values())
    data.qpos[2] = 0.785
    state = np.zeros(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    return state


@benchmark("mujoco_batching")
def run(n_worlds: int = 32, n_steps: int = 200, threads: int = 2) -> list[Figure]:
    model = mujoco.MjModel.from_xml_path(str(g1_racket_mjcf()))
    data = mujoco.MjData(model)
    state0 = _standing_state(model)

    # Plain Python loop of mj_step over the same worlds.
    t0 = time.perf_counter()
    for _ in range(n_worlds):
        mujoco.mj_setState(model, data, state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        for _ in range(n_steps):
            mujoco.mj_step(model, data)
    loop_rate = n_worlds * n_steps / (time.perf_counter() - t0)

    initial = np.tile(state0, (n_worlds, 1))
    control = np.zeros((n_worlds, n_steps, model.nu))
    datas = [mujoco.MjData(model) for _ in range(threads)]
    with rollout.Rollout(nthread=threads) as r:
        r.rollout(model, datas, initial, control)  # warm-up (thread pool start)
        t0 = time.perf_counter()
        r.rollout(model, datas, initial, control)
        batch_rate = n_worlds * n_steps / (time.perf_counter() - t0)
    return [
        Figure("mj_step, Python loop, 1 thread", loop_rate, "steps/s"),
        Figure(f"mujoco.rollout, {threads} threads", batch_rate, "steps/s"),
        Figure("rollout / Python loop", batch_rate / loop_rate, "x",
               f"{n_worlds} worlds x {n_steps} steps"),
    ]
