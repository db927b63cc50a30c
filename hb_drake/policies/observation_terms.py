"""Named observation terms: the vocabulary of ``obs_names`` in a policy checkpoint.

Every network input is named ``"<group>/<element>"`` so the checkpoint records the exact layout it
was trained with, and the Drake policy systems assemble their input vector by name (in the
checkpoint's order) rather than by a hard-coded convention. Training writes its names with
:func:`obs_names` and computes the same quantities in MuJoCo; the runtime refuses a checkpoint
with a name it does not know.

Groups (frames in the names; B = pelvis body frame, C = court/world frame, z up):

================= ======================== ===================================================
group             elements                 value
================= ======================== ===================================================
base_pos_C        x, y, z                  pelvis origin in C (m)
base_heading_C    cos, sin                 pelvis yaw as a unit vector
base_lin_vel_B    x, y, z                  pelvis linear velocity, expressed in B (m/s)
base_ang_vel_B    x, y, z                  pelvis angular velocity, expressed in B (rad/s)
projected_gravity_B x, y, z                unit gravity direction (0, 0, -1)_C expressed in B
joint_pos         JOINT_NAMES              joint angles (rad)
joint_pos_rel     JOINT_NAMES              joint angles minus the home posture (rad)
joint_vel         JOINT_NAMES              joint velocities (rad/s)
last_action       JOINT_NAMES              the low-level policy's previous raw network output
z                 0 .. latent_dim-1        the skill latent in [-1, 1]
planner_obs       0 .. 34                  the MocapEstimator's "planner_observation" vector
================= ======================== ===================================================
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from hb_drake.models.robot_table import JOINT_NAMES

PLANNER_HISTORY_LENGTH = 5  # shuttle positions in the planner observation (the reference design)
# [history in C (3 H), history in the yaw frame (3 H), base position (3), cos yaw, sin yaw]
PLANNER_OBS_DIM = 6 * PLANNER_HISTORY_LENGTH + 5
_XYZ = ("x", "y", "z")


def group_elements(group: str, latent_dim: int | None = None) -> tuple[str, ...]:
    """The element names of ``group`` (raises KeyError for an unknown group). ``latent_dim``:
    the size of the skill latent z (a checkpoint's ``latent_dim``), needed for group "z"."""
    if group == "z" and latent_dim is None:
        raise ValueError("observation group 'z' needs latent_dim (the skill latent's size)")
    table = {
        "base_pos_C": _XYZ, "base_heading_C": ("cos", "sin"), "base_lin_vel_B": _XYZ,
        "base_ang_vel_B": _XYZ, "projected_gravity_B": _XYZ, "joint_pos": JOINT_NAMES,
        "joint_pos_rel": JOINT_NAMES, "joint_vel": JOINT_NAMES, "last_action": JOINT_NAMES,
        "z": tuple(str(i) for i in range(latent_dim or 0)),
        "planner_obs": tuple(str(i) for i in range(PLANNER_OBS_DIM)),
    }  # fmt: skip
    if group not in table:
        raise KeyError(f"unknown observation group {group!r}; known: {sorted(table)}")
    return table[group]


ROBOT_STATE_GROUPS = ("base_pos_C", "base_heading_C", "base_lin_vel_B", "base_ang_vel_B",
                      "projected_gravity_B", "joint_pos", "joint_pos_rel", "joint_vel")  # fmt: skip


def obs_names(groups: Sequence[str], latent_dim: int | None = None) -> list[str]:
    """The flat list of names for ``groups`` in order, e.g. ``["z/0", ..., "joint_vel/..."]``."""
    return [f"{g}/{e}" for g in groups for e in group_elements(g, latent_dim)]


def planner_observation(history_C_m, base_C_m, base_yaw_rad) -> np.ndarray:
    """The planner's observation (35, or (..., 35) batched) from the last
    ``PLANNER_HISTORY_LENGTH`` (5) shuttle positions ``history_C_m`` (..., 5, 3) (oldest first, m, C), the base position (..., 3) and yaw (...,)
    (rad): [history in C (15), history in the yaw frame Y (15), base (3), cos yaw, sin yaw] with
    p_Y = Rz(-yaw) (p_C - p_base). One implementation for the Drake estimator (its
    ``planner_observation`` output) and training."""
    hist = np.asarray(history_C_m, dtype=float)
    base = np.asarray(base_C_m, dtype=float)
    yaw = np.asarray(base_yaw_rad, dtype=float)
    c, sn = np.cos(yaw)[..., None], np.sin(yaw)[..., None]
    d = hist - base[..., None, :]
    hist_Y = np.stack([c * d[..., 0] + sn * d[..., 1], -sn * d[..., 0] + c * d[..., 1], d[..., 2]],
                      axis=-1)  # fmt: skip
    lead = hist.shape[:-2]
    return np.concatenate([hist.reshape(lead + (-1,)), hist_Y.reshape(lead + (-1,)), base,
                           np.cos(yaw)[..., None], np.sin(yaw)[..., None]], axis=-1)  # fmt: skip


def quat_wxyz_to_R(q: np.ndarray) -> np.ndarray:
    """Rotation matrix R_CB of a unit quaternion (w, x, y, z) (normalized here)."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def robot_state_terms(p_CB_m, quat_CB_wxyz, v_CB_C_mps, w_CB_C_radps, joint_pos_rad,
                      joint_vel_radps, home_q_rad) -> dict[str, np.ndarray]:  # fmt: skip
    """All robot-state groups from the pelvis pose/twist (in C) and the 29 joints.

    Velocities are given expressed in C (Drake's free-body v); MuJoCo's free-joint angular
    velocity is already in B, so the training side rotates only the linear one.
    """
    R_CB = quat_wxyz_to_R(quat_CB_wxyz)
    heading = R_CB[:2, 0]
    n = np.linalg.norm(heading)
    heading = heading / n if n > 1e-9 else np.array([1.0, 0.0])
    q = np.asarray(joint_pos_rad, dtype=float)
    return {
        "base_pos_C": np.asarray(p_CB_m, dtype=float),
        "base_heading_C": heading,
        "base_lin_vel_B": R_CB.T @ np.asarray(v_CB_C_mps, dtype=float),
        "base_ang_vel_B": R_CB.T @ np.asarray(w_CB_C_radps, dtype=float),
        "projected_gravity_B": R_CB.T @ np.array([0.0, 0.0, -1.0]),
        "joint_pos": q,
        "joint_pos_rel": q - np.asarray(home_q_rad, dtype=float),
        "joint_vel": np.asarray(joint_vel_radps, dtype=float),
    }


class ObservationAssembler:
    """Builds a network input in the order of a checkpoint's ``obs_names``.

    Construction checks every name against the vocabulary; :meth:`assemble` concatenates the
    groups it needs and gathers with one precomputed index array.
    """

    def __init__(self, names: Sequence[str], latent_dim: int | None = None):
        self.names = tuple(names)
        unknown, groups, picks = [], [], []
        for name in self.names:
            group, _, elem = name.partition("/")
            try:
                elems = group_elements(group, latent_dim)
            except KeyError:
                unknown.append(name)
                continue
            if elem not in elems:
                unknown.append(name)
                continue
            if group not in groups:
                groups.append(group)
            picks.append((group, elems.index(elem)))
        if unknown:
            raise ValueError(f"observation names not in the vocabulary of "
                             f"hb_drake.policies.observation_terms: {unknown[:8]}"
                             f"{' ...' if len(unknown) > 8 else ''}")  # fmt: skip
        self.groups = tuple(groups)
        offsets, off = {}, 0
        for g in self.groups:
            offsets[g] = off
            off += len(group_elements(g, latent_dim))
        self._sizes = {g: len(group_elements(g, latent_dim)) for g in self.groups}
        self._index = np.array([offsets[g] + i for g, i in picks], dtype=np.intp)

    def assemble(self, terms: Mapping[str, np.ndarray]) -> np.ndarray:
        """The input vector from a mapping group -> values (must hold every used group)."""
        parts = []
        for g in self.groups:
            v = np.asarray(terms[g], dtype=float).reshape(-1)
            if v.shape[0] != self._sizes[g]:
                raise ValueError(f"term {g}: expected {self._sizes[g]} values, got {v.shape[0]}")
            parts.append(v)
        return np.concatenate(parts)[self._index]
