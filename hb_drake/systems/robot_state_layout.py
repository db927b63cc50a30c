"""Where the robot's pelvis pose/twist and 29 joints sit in a model instance's state vector.

The plant's per-instance state output (``plant.get_state_output_port(instance)``) is
``[q_i, v_i]`` of that instance; the shuttle free body shares the robot's instance (one MJCF), so
the layout is read from the plant rather than assumed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from hb_drake.models.drake_plant import G1PlantHandles


def _local(plant: MultibodyPlant, instance, full_index: np.ndarray, positions: bool) -> np.ndarray:
    n = plant.num_positions() if positions else plant.num_velocities()
    marker = np.arange(n, dtype=float)
    local = (plant.GetPositionsFromArray(instance, marker) if positions
             else plant.GetVelocitiesFromArray(instance, marker))  # fmt: skip
    where = {int(round(f)): i for i, f in enumerate(local)}
    return np.array([where[int(j)] for j in np.atleast_1d(full_index)], dtype=np.intp)


def free_body_state_indices(plant: MultibodyPlant, body) -> tuple[np.ndarray, np.ndarray]:
    """Where a quaternion free body's position p_WB (3) and linear velocity v_WB_W (3) sit in
    its model instance's state vector ``[q_i, v_i]`` (its joint's q = [quat (4), p (3)],
    v = [w (3), v (3)], both in W)."""
    inst = body.model_instance()
    q0, v0 = body.floating_positions_start(), body.floating_velocities_start_in_v()
    q_local = _local(plant, inst, np.arange(q0, q0 + 7), True)
    v_local = _local(plant, inst, np.arange(v0, v0 + 6), False)
    return q_local[4:7], plant.num_positions(inst) + v_local[3:6]


@dataclass(frozen=True)
class RobotStateLayout:
    """Index arrays into an instance state vector ``x = [q_i, v_i]``.

    Attributes:
        quat_wxyz: pelvis orientation quaternion (4) in x.
        p_WB: pelvis position (3) in x.
        w_WB_W, v_WB_W: pelvis angular / linear velocity expressed in W (3 each) in x.
        joint_q, joint_v: the 29 joints (JOINT_NAMES order) in x.
        robot_q, robot_v: every robot (non-shuttle) position / velocity, in q_i order, in x.
        robot_q_names: names of ``robot_q`` (for logs).
        shuttle_p_W, shuttle_v_W: the shuttle free body's position / linear velocity (in W)
            in x: exactly its ``body_poses`` translation / ``body_spatial_velocities``
            translational part (the floating joint's frames are W and the body frame).
    """

    quat_wxyz: np.ndarray
    p_WB: np.ndarray
    w_WB_W: np.ndarray
    v_WB_W: np.ndarray
    joint_q: np.ndarray
    joint_v: np.ndarray
    robot_q: np.ndarray
    robot_v: np.ndarray
    robot_q_names: tuple[str, ...]
    state_size: int
    shuttle_p_W: np.ndarray
    shuttle_v_W: np.ndarray

    @staticmethod
    def from_plant(plant: MultibodyPlant, handles: G1PlantHandles) -> RobotStateLayout:
        inst = handles.model_instance
        nq = plant.num_positions(inst)
        qs = handles.pelvis.floating_positions_start()
        vs = handles.pelvis.floating_velocities_start_in_v()
        q_base = _local(plant, inst, np.arange(qs, qs + 7), True)
        v_base = _local(plant, inst, np.arange(vs, vs + 6), False)
        jq = _local(plant, inst, handles.joint_position_indices(plant), True)
        jv = _local(plant, inst, handles.joint_velocity_indices(plant), False)
        sq = handles.shuttle.floating_positions_start()
        sv = handles.shuttle.floating_velocities_start_in_v()
        shuttle_q = set(_local(plant, inst, np.arange(sq, sq + 7), True).tolist())
        shuttle_v = set(_local(plant, inst, np.arange(sv, sv + 6), False).tolist())
        shuttle_p_W, shuttle_v_W = free_body_state_indices(plant, handles.shuttle)
        robot_q = np.array([i for i in range(nq) if i not in shuttle_q], dtype=np.intp)
        robot_v = np.array([i for i in range(plant.num_velocities(inst)) if i not in shuttle_v],
                           dtype=np.intp)  # fmt: skip
        names = plant.GetPositionNames(inst, add_model_instance_prefix=False)
        return RobotStateLayout(
            quat_wxyz=q_base[:4], p_WB=q_base[4:7], w_WB_W=nq + v_base[:3],
            v_WB_W=nq + v_base[3:6], joint_q=jq, joint_v=nq + jv, robot_q=robot_q,
            robot_v=nq + robot_v, robot_q_names=tuple(names[i] for i in robot_q),
            state_size=nq + plant.num_velocities(inst), shuttle_p_W=shuttle_p_W,
            shuttle_v_W=shuttle_v_W)  # fmt: skip
