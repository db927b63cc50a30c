"""Map generalized coordinates between MuJoCo (qpos, qvel) and Drake (q, v) for the one model.

MuJoCo free joint: qpos = [p_WB (3), quat_WB (wxyz)], qvel = [v_WB in W (3), w_WB in B (3)].
Drake quaternion floating joint: q = [quat_WB (wxyz), p_WB (3)], v = [w_WB in W (3), v_WB in W (3)].
Hinge joints keep the same order (JOINT_NAMES) in both engines for this generated model; the
indices are looked up by name, so a reordering would show up as a test failure, not a silent swap.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from hb_drake.models.mjcf_writer import SHUTTLE_JOINT_NAME
from hb_drake.models.robot_table import BASE_JOINT_NAME, JOINT_NAMES


@dataclass(frozen=True)
class StateMap:
    """Index maps between a MuJoCo model and a Drake plant of the same MJCF."""

    mj_free: tuple[tuple[int, int], ...]     # (qpos adr, dof adr) of pelvis, shuttle
    dk_free: tuple[tuple[int, int], ...]     # (q start, v start) of pelvis, shuttle
    mj_hinge_q: np.ndarray
    mj_hinge_v: np.ndarray
    dk_hinge_q: np.ndarray
    dk_hinge_v: np.ndarray
    nq_drake: int
    nv_drake: int

    @classmethod
    def build(cls, mj_model: mujoco.MjModel, plant, instance) -> StateMap:
        def mj_joint(name):
            j = mj_model.joint(name)
            return int(j.qposadr[0]), int(j.dofadr[0])

        def dk_joint(name):
            j = plant.GetJointByName(name, instance)
            return j.position_start(), j.velocity_start()

        free_bodies = ("pelvis", "shuttle")  # Drake names free joints after their bodies
        mjf = tuple(mj_joint(n) for n in (BASE_JOINT_NAME, SHUTTLE_JOINT_NAME))
        dkf = tuple(dk_joint(n) for n in free_bodies)
        mjh = np.array([mj_joint(n) for n in JOINT_NAMES])
        dkh = np.array([dk_joint(n) for n in JOINT_NAMES])
        return cls(mjf, dkf, mjh[:, 0], mjh[:, 1], dkh[:, 0], dkh[:, 1],
                   plant.num_positions(), plant.num_velocities())  # fmt: skip

    def q_from_mujoco(self, qpos: np.ndarray) -> np.ndarray:
        q = np.zeros(self.nq_drake)
        for (qa, _), (qs, _) in zip(self.mj_free, self.dk_free):
            q[qs:qs + 4] = qpos[qa + 3:qa + 7]
            q[qs + 4:qs + 7] = qpos[qa:qa + 3]
        q[self.dk_hinge_q] = qpos[self.mj_hinge_q]
        return q

    def qpos_from_drake(self, q: np.ndarray, nq_mujoco: int) -> np.ndarray:
        qpos = np.zeros(nq_mujoco)
        for (qa, _), (qs, _) in zip(self.mj_free, self.dk_free):
            qpos[qa:qa + 3] = q[qs + 4:qs + 7]
            qpos[qa + 3:qa + 7] = q[qs:qs + 4]
        qpos[self.mj_hinge_q] = q[self.dk_hinge_q]
        return qpos

    def velocity_map(self, qpos: np.ndarray, nv_mujoco: int) -> np.ndarray:
        """T with v_drake = T @ qvel_mujoco at configuration ``qpos`` (MuJoCo layout)."""
        T = np.zeros((self.nv_drake, nv_mujoco))
        for (qa, da), (_, vs) in zip(self.mj_free, self.dk_free):
            w, x, y, z = qpos[qa + 3:qa + 7]
            R_WB = Rotation.from_quat([x, y, z, w]).as_matrix()
            T[vs:vs + 3, da + 3:da + 6] = R_WB       # w_W = R_WB w_B
            T[vs + 3:vs + 6, da:da + 3] = np.eye(3)  # v_W
        T[self.dk_hinge_v, self.mj_hinge_v] = 1.0
        return T
