"""Batched observation groups of the runtime vocabulary (``hb_drake.policies.observation_terms``)
computed from the training worlds, and an assembler that lays them out by a checkpoint's names.

The same quantities as ``robot_state_terms`` in the runtime, over N worlds: MuJoCo's sensors
give the pelvis velocities in C, rotated into B here (B = pelvis frame, C = court frame).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from hb_drake.policies.observation_layouts import PLANNER_STATE_GROUPS  # noqa: F401  (re-exported)
from hb_drake.policies.observation_terms import group_elements
from training.rewards.rotations import gravity_in_frame, quat_rotate, quat_rotate_inverse



def robot_state_groups(worlds, home_q_rad: np.ndarray) -> dict[str, np.ndarray]:
    """Every robot-state group (N, dim) of the worlds' current state."""
    q = worlds.root_quat_wxyz
    n = q.shape[0]
    ex = quat_rotate(q, np.tile([1.0, 0.0, 0.0], (n, 1)))[:, :2]
    norm = np.linalg.norm(ex, axis=1, keepdims=True)
    heading = np.where(norm > 1e-9, ex / np.maximum(norm, 1e-12), np.array([1.0, 0.0]))
    jp = worlds.joint_pos_rad
    return {
        "base_pos_C": worlds.root_pos_m.copy(),
        "base_heading_C": heading,
        "base_lin_vel_B": quat_rotate_inverse(q, worlds.root_linvel_mps),
        "base_ang_vel_B": quat_rotate_inverse(q, worlds.root_angvel_radps),
        "projected_gravity_B": gravity_in_frame(q),
        "joint_pos": jp.copy(),
        "joint_pos_rel": jp - home_q_rad,
        "joint_vel": worlds.joint_vel_radps.copy(),
    }


class BatchedAssembler:
    """Lays out batched groups (N, dim) in the order of a checkpoint's ``obs_names``."""

    def __init__(self, names: Sequence[str], latent_dim: int = 8):
        self.names = tuple(names)
        self.groups: list[str] = []
        picks = []
        for name in self.names:
            g, _, e = name.partition("/")
            elems = group_elements(g, latent_dim)  # KeyError names an unknown group
            if e not in elems:
                raise ValueError(f"observation name {name!r}: {e!r} is not an element of {g!r}")
            if g not in self.groups:
                self.groups.append(g)
            picks.append((g, elems.index(e)))
        sizes = {g: len(group_elements(g, latent_dim)) for g in self.groups}
        offsets, off = {}, 0
        for g in self.groups:
            offsets[g], off = off, off + sizes[g]
        self._sizes = sizes
        self.index = np.array([offsets[g] + i for g, i in picks], dtype=np.intp)

    def assemble(self, terms: Mapping[str, np.ndarray]) -> np.ndarray:
        parts = []
        for g in self.groups:
            v = np.asarray(terms[g], dtype=float)
            if v.shape[-1] != self._sizes[g]:
                raise ValueError(f"term {g}: expected {self._sizes[g]} columns, got {v.shape}")
            parts.append(v)
        return np.concatenate(parts, axis=-1)[:, self.index]
