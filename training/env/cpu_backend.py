"""CPU physics backend: ``mujoco.rollout`` with a persistent thread pool.

One ``Rollout.rollout`` call advances all N worlds; the pool lives as long as the backend (no
thread start per call). To read the kinematics of the *new* state without a Python loop of
``mj_forward`` per world, each call rolls out nstep + 1 steps and keeps the state after step
nstep: the extra step's sensor sample (taken before it integrates) is exactly the new state's
kinematics, and its integration result is discarded. That costs 1/nstep more physics (5% at
decimation 20), all inside the C++ pool, which measured cheaper than the serial Python loop.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
from mujoco import rollout

from training.env.mj_model import FULL_PHYSICS

# Model fields the env randomizes per world (see set_model_params).
RANDOMIZABLE_FIELDS = ("geom_friction", "actuator_gainprm", "actuator_biasprm", "body_mass",
                       "body_inertia")  # fmt: skip


class RolloutBackend:
    """N worlds stepped by ``mujoco.rollout``.

    Args:
        model: the compiled model.
        num_worlds: N.
        threads: rollout pool size (one MjData per thread).
        per_world_models: keep one MjModel copy per world (needed for domain randomization of
            model fields); False shares one model.
    """

    def __init__(self, model: mujoco.MjModel, num_worlds: int, threads: int,
                 per_world_models: bool):  # fmt: skip
        if num_worlds < 1 or threads < 1:
            raise ValueError(f"num_worlds ({num_worlds}) and threads ({threads}) must be >= 1")
        self.num_worlds = num_worlds
        self.model = model
        self.models = ([copy.copy(model) for _ in range(num_worlds)] if per_world_models
                       else [model] * num_worlds)  # fmt: skip
        self._per_world = per_world_models
        self._datas = [mujoco.MjData(model) for _ in range(threads)]
        self._pool = rollout.Rollout(nthread=threads)
        self.nstate = mujoco.mj_stateSize(model, FULL_PHYSICS)
        self._state = np.zeros((num_worlds, self.nstate))
        self._warmstart = np.zeros((num_worlds, model.nv))
        self._buffers: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def states(self) -> np.ndarray:
        return self._state

    def set_states(self, ids: np.ndarray, states: np.ndarray) -> None:
        self._state[ids] = states

    def _buffers_for(self, nstep: int):
        if nstep not in self._buffers:
            n, m = self.num_worlds, self.model
            self._buffers[nstep] = (
                np.zeros((n, nstep + 1, m.nu)),
                np.zeros((n, nstep + 1, self.nstate)),
                np.zeros((n, nstep + 1, m.nsensordata)),
            )  # fmt: skip
        return self._buffers[nstep]

    def advance(self, ctrl: np.ndarray, nstep: int) -> np.ndarray:
        control, state_out, sens_out = self._buffers_for(nstep)
        control[:] = ctrl[:, None, :]
        # An explicit (zero) warmstart: otherwise a world's first solver iteration starts from
        # whatever the thread's MjData last held, and results would depend on scheduling.
        self._pool.rollout(self.models, self._datas, self._state, control,
                           control_spec=mujoco.mjtState.mjSTATE_CTRL.value, skip_checks=True,
                           nstep=nstep + 1, initial_warmstart=self._warmstart, state=state_out,
                           sensordata=sens_out)  # fmt: skip
        self._state[:] = state_out[:, nstep - 1]
        return sens_out

    def set_model_params(self, ids: np.ndarray, params: dict[str, np.ndarray]) -> None:
        if not self._per_world:
            raise RuntimeError("per-world model parameters need per_world_models=True")
        for name, values in params.items():
            if name not in RANDOMIZABLE_FIELDS:
                raise ValueError(f"{name!r} is not a randomizable field {RANDOMIZABLE_FIELDS}")
            for row, i in enumerate(ids):
                getattr(self.models[i], name)[...] = values[row]

    def forward_sensors(self, ids: np.ndarray, ctrl: np.ndarray) -> np.ndarray:
        """Sensor values (len(ids), nsensordata) of the current states of worlds ``ids`` with
        ``ctrl`` (len(ids), nu) applied, each with its own model (``mj_forward``; no state
        changes)."""
        d = self._datas[0]
        out = np.empty((len(ids), self.model.nsensordata))
        for row, i in enumerate(ids):
            m = self.models[i]
            mujoco.mj_setState(m, d, self._state[i], FULL_PHYSICS)
            d.ctrl[:] = ctrl[row]
            mujoco.mj_forward(m, d)
            out[row] = d.sensordata
        return out

    def world_model(self, i: int) -> mujoco.MjModel:
        return self.models[i]

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool = None
