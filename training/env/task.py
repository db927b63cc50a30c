"""The Task protocol: what a training task tells :class:`training.env.vec_env.TaskVecEnv`.

A task reads :class:`training.env.worlds.BatchedWorlds` arrays (never MuJoCo structs) and keeps
its own per-world buffers (previous action, references, hit targets). Everything is batched
over worlds; numpy in, numpy out.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Task(Protocol):
    """A training task on batched worlds.

    Attributes:
        num_actions: policy action dimension.
    """

    num_actions: int

    def observations(self, worlds) -> dict[str, np.ndarray]:
        """Observation groups, at least "policy" and "critic", each (N, dim) float."""

    def rewards(self, worlds) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(total reward (N,), per-term weighted rewards name -> (N,)) for the last step."""

    def terminations(self, worlds) -> tuple[np.ndarray, np.ndarray]:
        """(terminated (N,) bool: failure, time_out (N,) bool: task-side truncation). The env
        adds its own episode-length time-out."""

    def reset(self, worlds, ids: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """Start new episodes in worlds ``ids``. The task calls ``worlds.reset(ids, qpos,
        qvel)`` itself (so it chooses the initial state, e.g. a reference frame) and resets
        its buffers; ``rngs[i]`` is world i's generator."""

    def action_to_targets(self, actions: np.ndarray) -> np.ndarray:
        """Joint position targets (N, 29) rad for actions (N, num_actions); may record the
        actions (e.g. for an action-rate term)."""
