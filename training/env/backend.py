"""The physics backend interface of the batched worlds, and the factory choosing one.

A backend owns the MuJoCo state of N worlds and advances all of them ``nstep`` physics steps
under constant position targets, returning the sensor samples at the step boundaries
t_0 ... t_nstep (nstep + 1 samples: sample i is the kinematics at the start of step i, the last
one the kinematics of the new state). Backends: "cpu" (``mujoco.rollout`` thread pool,
:mod:`training.env.cpu_backend`) and "warp" (``mujoco_warp`` on a GPU or on Warp's CPU device,
:mod:`training.env.warp_backend`).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

BACKENDS = ("cpu", "warp")


class PhysicsBackend(Protocol):
    """What :class:`training.env.worlds.BatchedWorlds` needs from a physics backend."""

    num_worlds: int

    def states(self) -> np.ndarray:
        """Current full-physics states (N, nstate) (mjSTATE_FULLPHYSICS layout)."""

    def set_states(self, ids: np.ndarray, states: np.ndarray) -> None:
        """Overwrite the states of worlds ``ids`` with rows of ``states``."""

    def advance(self, ctrl: np.ndarray, nstep: int) -> np.ndarray:
        """Step all worlds ``nstep`` times with ``ctrl`` (N, nu) held; sensors (N, nstep+1, ns)."""

    def forward_sensors(self, ids: np.ndarray, ctrl: np.ndarray) -> np.ndarray:
        """Sensor values (len(ids), nsensordata) of the current states of worlds ``ids`` with
        ``ctrl`` (len(ids), nu) applied, each world with its own model; no state changes."""

    def set_model_params(self, ids: np.ndarray, params: dict[str, np.ndarray]) -> None:
        """Set per-world model fields (name -> (len(ids), ...) values), e.g. geom_friction."""

    def close(self) -> None:
        """Release threads / device memory."""


def backend_for_device(device: str) -> str:
    """The backend a ``--device`` choice means: "cpu" -> "cpu", "cuda"/"cuda:N" -> "warp"."""
    d = str(device)
    if d == "cpu":
        return "cpu"
    if d == "cuda" or d.startswith("cuda:"):
        return "warp"
    raise ValueError(f"unknown device {device!r}; expected 'cpu' or 'cuda[:N]'")


def make_backend(name: str, model, num_worlds: int, threads: int, per_world_models: bool,
                 device: str | None = None):  # fmt: skip
    """The backend ``name`` ("cpu" | "warp") for ``model`` (an ``mujoco.MjModel``); ``device``
    ("cpu", "cuda:1", ...) picks the Warp device of the warp backend."""
    if name == "cpu":
        from training.env.cpu_backend import RolloutBackend

        return RolloutBackend(model, num_worlds, threads, per_world_models)
    if name == "warp":
        from training.env.warp_backend import WarpBackend

        return WarpBackend(model, num_worlds, device=device, per_world_models=per_world_models)
    raise ValueError(f"unknown backend {name!r}; expected one of {BACKENDS}")
