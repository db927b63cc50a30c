"""GPU physics backend: ``mujoco_warp`` (optional extra ``gpu``), same interface as the CPU one.

UNTESTED HERE: the development machine has no GPU and ``mujoco_warp`` is not installed, so this
class has never been run. It is written against mujoco_warp's documented API (``put_model``,
``put_data(nworld=...)``, ``step``, ``forward``, CUDA graph capture with ``wp.ScopedCapture``)
and keeps the shape the CPU backend has, so that a GPU session can finish it. Known open points:
the per-world randomized model fields rely on mujoco_warp broadcasting a leading world axis of
model arrays (how mjlab randomizes), and the host <-> device copies per policy step (sensor
samples for the shuttle, which stays in numpy) would dominate at 4096 worlds unless the
shuttle update is ported to warp/torch as well.
"""

from __future__ import annotations

import os

import mujoco
import numpy as np

from training.env.mj_model import FULL_PHYSICS


def _import_warp():
    try:
        import mujoco_warp as mjw
        import warp as wp
    except ImportError as e:  # pragma: no cover - depends on the machine
        raise RuntimeError(
            "backend 'warp' needs the optional GPU extra: pip install 'hb_drake[gpu]' "
            "(mujoco-warp and an NVIDIA GPU with CUDA); use backend='cpu' otherwise") from e
    if not wp.get_cuda_device_count():  # pragma: no cover
        raise RuntimeError("backend 'warp': no CUDA device found; use backend='cpu'")
    return mjw, wp


class WarpBackend:
    """N worlds stepped by mujoco_warp on one GPU (see the module docstring: untested)."""

    def __init__(self, model: mujoco.MjModel, num_worlds: int, device: str | None = None,
                 nconmax_per_world: int = 64, njmax_per_world: int = 256):  # fmt: skip
        self._mjw, self._wp = _import_warp()
        mjw, wp = self._mjw, self._wp
        # One GPU per process: the given device, else cuda:LOCAL_RANK under torchrun.
        rank = os.environ.get("LOCAL_RANK")
        device = device if device is not None else (f"cuda:{rank}" if rank is not None else None)
        if device is not None and device != "cpu":
            wp.set_device(device)
        self.num_worlds = num_worlds
        self.model = model
        self.nstate = mujoco.mj_stateSize(model, FULL_PHYSICS)
        if self.nstate != 1 + model.nq + model.nv:
            raise NotImplementedError("warp backend handles states of time, qpos and qvel only")
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        self._m = mjw.put_model(model)
        # nconmax / njmax per world (the meaning in current mujoco_warp; early releases took
        # nconmax for all worlds).
        self._d = mjw.put_data(model, data, nworld=num_worlds, nconmax=nconmax_per_world,
                               njmax=njmax_per_world)  # fmt: skip
        self._graphs: dict[int, object] = {}
        self._samples: dict[int, object] = {}

    # -- state -----------------------------------------------------------------------------
    def states(self) -> np.ndarray:
        d, m = self._d, self.model
        out = np.empty((self.num_worlds, self.nstate))
        out[:, 0] = d.time.numpy()
        out[:, 1:1 + m.nq] = d.qpos.numpy()
        out[:, 1 + m.nq:] = d.qvel.numpy()
        return out

    def set_states(self, ids: np.ndarray, states: np.ndarray) -> None:
        d, m, wp = self._d, self.model, self._wp
        qpos, qvel, time = d.qpos.numpy(), d.qvel.numpy(), d.time.numpy()
        qpos[ids] = states[:, 1:1 + m.nq]
        qvel[ids] = states[:, 1 + m.nq:]
        time[ids] = states[:, 0]
        wp.copy(d.qpos, wp.array(qpos, dtype=d.qpos.dtype))
        wp.copy(d.qvel, wp.array(qvel, dtype=d.qvel.dtype))
        wp.copy(d.time, wp.array(time, dtype=d.time.dtype))

    # -- stepping --------------------------------------------------------------------------
    def _graph(self, nstep: int):
        """A CUDA graph of nstep steps copying each step's sensor sample, then a forward pass
        for the new state's sample (mjw.step, like mj_step, evaluates sensors before
        integrating)."""
        if nstep in self._graphs:
            return self._graphs[nstep]
        mjw, wp = self._mjw, self._wp
        m, d = self._m, self._d
        samples = wp.zeros((nstep + 1, self.num_worlds, self.model.nsensordata),
                           dtype=d.sensordata.dtype)  # fmt: skip
        with wp.ScopedCapture() as capture:
            for i in range(nstep):
                mjw.step(m, d)
                wp.copy(samples[i], d.sensordata)
            mjw.forward(m, d)
            wp.copy(samples[nstep], d.sensordata)
        self._graphs[nstep] = capture.graph
        self._samples[nstep] = samples
        return capture.graph

    def advance(self, ctrl: np.ndarray, nstep: int) -> np.ndarray:
        wp = self._wp
        graph = self._graph(nstep)
        wp.copy(self._d.ctrl, wp.array(ctrl, dtype=self._d.ctrl.dtype))
        wp.capture_launch(graph)
        return np.ascontiguousarray(np.swapaxes(self._samples[nstep].numpy(), 0, 1))

    def set_model_params(self, ids: np.ndarray, params: dict[str, np.ndarray]) -> None:
        """Per-world model fields: the first call expands a field to one row per world (a new
        device array, so captured graphs are dropped once); later calls write into it in place
        (graphs stay valid)."""
        wp = self._wp
        for name, values in params.items():
            field = getattr(self._m, name)
            host = field.numpy()
            expanded = host.shape[0] == self.num_worlds and self.num_worlds > 1
            if not expanded:
                host = np.repeat(host[:1] if host.ndim > 1 else host[None], self.num_worlds, 0)
            host[ids] = values
            if expanded:
                wp.copy(field, wp.array(host, dtype=field.dtype))
            else:
                setattr(self._m, name, wp.array(host, dtype=field.dtype))
                self._graphs.clear()

    def world_model(self, i: int) -> mujoco.MjModel:
        return self.model

    def close(self) -> None:
        self._graphs.clear()
