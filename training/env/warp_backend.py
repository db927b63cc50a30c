"""mujoco_warp physics backend: the same interface as the ``mujoco.rollout`` one, on a GPU or on
Warp's CPU device.

Per policy step, ``advance`` copies the joint targets to the device, runs ``nstep`` calls of
``mujoco_warp.step`` (each evaluates the sensors of the state it starts from, then integrates,
like ``mj_step``) copying each step's sensor sample, then one ``mujoco_warp.forward`` for the
sample of the new state, and copies the samples and the new state back to the host. On a CUDA
device those launches are one captured CUDA graph per ``nstep``; Warp's CPU device has no graphs,
so they run as launches from Python.

The host side (shuttle flight, swept racket contact, serves, task) stays batched NumPy on both
backends: it reads the racket's sensor samples of every physics step, which exist on the host
after one device-to-host copy per policy step ((N, nstep + 1, nsensordata) float32; the
benchmark ``env_throughput`` measures that copy). Porting it to Warp kernels would only pay
when that copy dominates, which it does not on the CPU device (measured there).

Numbers: mujoco_warp computes in float32 (MuJoCo C in float64) and its Newton solver keeps its
warm start across calls (the rollout backend starts every call from zero); the equivalence
tests (tests/training/test_warp_equivalence.py) state the measured differences and the bounds.
States cross the interface as float64 arrays like the rollout backend's.

Per-world model fields (domain randomization) are mujoco_warp's batched model arrays
(``put_model(batch_sizes=...)``: one row per world), written in place by ``set_model_params``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from training.env.cpu_backend import RANDOMIZABLE_FIELDS
from training.env.mj_model import FULL_PHYSICS
from training.env.warp_runtime import import_warp, resolve_device


class WarpBackend:
    """N worlds stepped by mujoco_warp on one Warp device.

    Args:
        model: the compiled model.
        num_worlds: N.
        device: "cpu" (Warp's CPU device), "cuda" / "cuda:N", or None (cuda:LOCAL_RANK under
            torchrun, else Warp's default device).
        per_world_models: one row per world of the randomizable model fields.
        nconmax_per_world / njmax_per_world: contact and constraint-row capacity per world.
    """

    def __init__(self, model: mujoco.MjModel, num_worlds: int, device: str | None = None,
                 per_world_models: bool = False, nconmax_per_world: int = 64,
                 njmax_per_world: int = 256):  # fmt: skip
        if num_worlds < 1:
            raise ValueError(f"num_worlds must be >= 1, got {num_worlds}")
        self._mjw, self._wp = import_warp()
        mjw, wp = self._mjw, self._wp
        self.device = resolve_device(wp, device)
        self.num_worlds = num_worlds
        self.model = model
        self.nstate = mujoco.mj_stateSize(model, FULL_PHYSICS)
        if self.nstate != 1 + model.nq + model.nv:
            raise NotImplementedError("warp backend handles states of time, qpos and qvel only")
        self._per_world = per_world_models
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        state = np.empty(self.nstate)
        mujoco.mj_getState(model, data, state, FULL_PHYSICS)
        self._state = np.tile(state, (num_worlds, 1))
        batch = {f: num_worlds for f in RANDOMIZABLE_FIELDS} if per_world_models else None
        with wp.ScopedDevice(self.device):
            self._m = mjw.put_model(model, batch_sizes=batch)
            self._d = mjw.put_data(model, data, nworld=num_worlds, nconmax=nconmax_per_world,
                                   njmax=njmax_per_world)  # fmt: skip
        self._graphs: dict[int, object] = {}
        self._samples: dict[int, object] = {}
        self._use_graphs = wp.get_device(self.device).is_cuda

    # -- state -----------------------------------------------------------------------------
    def states(self) -> np.ndarray:
        return self._state

    def set_states(self, ids: np.ndarray, states: np.ndarray) -> None:
        """Overwrite worlds ``ids``; their solver warm start restarts from zero, so a new
        episode does not depend on the one before."""
        self._state[ids] = states
        self._push_state()
        warm = self._d.qacc_warmstart.numpy()
        warm[ids] = 0.0
        self._d.qacc_warmstart.assign(warm)

    def _push_state(self) -> None:
        m, d, s = self.model, self._d, self._state
        d.time.assign(s[:, 0].astype(np.float32))
        d.qpos.assign(s[:, 1:1 + m.nq].astype(np.float32))
        d.qvel.assign(s[:, 1 + m.nq:].astype(np.float32))

    def _pull_state(self) -> None:
        m, d, s = self.model, self._d, self._state
        s[:, 0] = d.time.numpy()
        s[:, 1:1 + m.nq] = d.qpos.numpy()
        s[:, 1 + m.nq:] = d.qvel.numpy()

    # -- stepping --------------------------------------------------------------------------
    def _launches(self, nstep: int) -> None:
        """nstep steps copying each step's sensor sample, then a forward pass for the new
        state's sample."""
        mjw, wp, m, d = self._mjw, self._wp, self._m, self._d
        samples = self._samples[nstep]
        for i in range(nstep):
            mjw.step(m, d)
            wp.copy(samples[i], d.sensordata)
        mjw.forward(m, d)
        wp.copy(samples[nstep], d.sensordata)

    def _samples_for(self, nstep: int):
        if nstep not in self._samples:
            self._samples[nstep] = self._wp.zeros(
                (nstep + 1, self.num_worlds, self.model.nsensordata),
                dtype=self._d.sensordata.dtype)  # fmt: skip
        return self._samples[nstep]

    def _graph(self, nstep: int):
        """The CUDA graph of ``_launches(nstep)``. Capture needs the kernels loaded, so one
        eager run comes first; the state it advanced is then put back."""
        if nstep not in self._graphs:
            wp, d = self._wp, self._d
            warm, ctrl = d.qacc_warmstart.numpy(), d.ctrl.numpy()
            self._launches(nstep)
            self._push_state()
            d.qacc_warmstart.assign(warm)
            d.ctrl.assign(ctrl)
            with wp.ScopedCapture() as capture:
                self._launches(nstep)
            self._graphs[nstep] = capture.graph
        return self._graphs[nstep]

    def advance(self, ctrl: np.ndarray, nstep: int) -> np.ndarray:
        wp = self._wp
        with wp.ScopedDevice(self.device):
            samples = self._samples_for(nstep)
            self._d.ctrl.assign(np.asarray(ctrl, dtype=np.float32))
            if self._use_graphs:
                wp.capture_launch(self._graph(nstep))
            else:
                self._launches(nstep)
            out = np.swapaxes(samples.numpy(), 0, 1).astype(np.float64)
            self._pull_state()
        return out

    def forward_sensors(self, ids: np.ndarray, ctrl: np.ndarray) -> np.ndarray:
        """Sensor values (len(ids), nsensordata) of the current states of worlds ``ids`` with
        ``ctrl`` (len(ids), nu) applied, each with its own model: one forward pass of all
        worlds on the device (no world's state changes)."""
        wp, d = self._wp, self._d
        with wp.ScopedDevice(self.device):
            host_ctrl = d.ctrl.numpy()
            host_ctrl[ids] = ctrl
            d.ctrl.assign(host_ctrl)
            self._mjw.forward(self._m, d)
            return d.sensordata.numpy()[ids].astype(np.float64)

    def set_model_params(self, ids: np.ndarray, params: dict[str, np.ndarray]) -> None:
        if not self._per_world:
            raise RuntimeError("per-world model parameters need per_world_models=True")
        for name, values in params.items():
            if name not in RANDOMIZABLE_FIELDS:
                raise ValueError(f"{name!r} is not a randomizable field {RANDOMIZABLE_FIELDS}")
            field = getattr(self._m, name)
            host = field.numpy()
            host[ids] = np.asarray(values).reshape((len(ids), *host.shape[1:]))
            field.assign(host)  # in place: captured graphs stay valid

    def model_param(self, name: str) -> np.ndarray:
        """Per-world values (N, ...) of a randomizable model field as the device holds them."""
        host = getattr(self._m, name).numpy()
        return np.broadcast_to(host, (self.num_worlds, *host.shape[1:])).astype(np.float64)

    def close(self) -> None:
        self._graphs.clear()
        self._samples.clear()
