"""The MuJoCo model the training worlds step: the project's one MJCF, edited in memory.

``hb_drake.models.g1_racket_mjcf()`` is the file Drake and MuJoCo both load. The env edits its
in-memory ``mujoco.MjSpec`` only (the shared file stays free of sensors, which Drake's parser
ignores with warnings):

  - the shuttle body is removed: the env flies the shuttle analytically (hb_drake.physics.drag)
    and resolves racket contact with hb_drake.physics.impact (see ``shuttle_flight``). In the
    MJCF the shuttle collides only with the floor and the net (collision bits), and both of those
    are analytic here too, so nothing of the robot's physics changes. The robot's qpos/qvel are
    the leading 36/35 entries of the full model's, so ``hb_drake.models.state_mapping`` still
    applies to them.
  - sensors are added, read by ``mujoco.rollout`` at every physics step: for each tracked body
    its frame (``xbody``, i.e. the body frame, not the inertial frame) position, quaternion,
    world linear and angular velocity; per foot a contact sensor against the floor ("found"
    count); per actuator its force.

MuJoCo evaluates sensors inside ``mj_step`` before integrating, so sample i of a rollout is the
kinematics at the start of physics step i (checked in tests/training/test_env_model.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from hb_drake.models import FLOOR_GEOM_NAME, JOINT_NAMES, SHUTTLE_BODY_NAME, g1_racket_mjcf
from hb_drake.models import robot_table

FULL_PHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS
NUM_BASE_QPOS = 7
NUM_BASE_QVEL = 6

_FRAME_KINDS = (
    ("pos", mujoco.mjtSensor.mjSENS_FRAMEPOS, 3),
    ("quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT, 4),
    ("linvel", mujoco.mjtSensor.mjSENS_FRAMELINVEL, 3),
    ("angvel", mujoco.mjtSensor.mjSENS_FRAMEANGVEL, 3),
)  # fmt: skip


@dataclass(frozen=True)
class SensorLayout:
    """Column indices into ``sensordata`` of the env's sensors.

    Attributes:
        body_pos: (B, 3) columns of framepos per tracked body (world frame, m).
        body_quat: (B, 4) columns of framequat (wxyz, body frame in world).
        body_linvel: (B, 3) columns of framelinvel (world frame, m/s, body-frame origin).
        body_angvel: (B, 3) columns of frameangvel (world frame, rad/s).
        foot_contacts: (F,) columns of the foot-floor contact counts.
        actuator_force: (29,) columns of the actuator forces (N m), JOINT_NAMES order.
    """

    body_pos: np.ndarray
    body_quat: np.ndarray
    body_linvel: np.ndarray
    body_angvel: np.ndarray
    foot_contacts: np.ndarray
    actuator_force: np.ndarray


class EnvModel:
    """The compiled training model, its sensor layout and the home standing state.

    Args:
        config: an ``HbConfig`` (default config when None); selects the MJCF.
        tracked_bodies: bodies to sense each physics step (must exist in the model).
        foot_bodies: bodies whose contact with the floor is reported.
    """

    def __init__(self, config, tracked_bodies: tuple[str, ...], foot_bodies: tuple[str, ...]):
        self.mjcf_path = g1_racket_mjcf(config)
        spec = mujoco.MjSpec.from_file(str(self.mjcf_path))
        spec.delete(spec.body(SHUTTLE_BODY_NAME))
        names = {b.name for b in spec.bodies}
        for name in (*tracked_bodies, *foot_bodies):
            if name not in names:
                raise ValueError(f"body {name!r} is not in the G1 model; bodies: {sorted(names)}")
        for body in tracked_bodies:
            for kind, sensor_type, _ in _FRAME_KINDS:
                spec.add_sensor(name=f"{body}_{kind}", type=sensor_type,
                                objtype=mujoco.mjtObj.mjOBJ_XBODY, objname=body)  # fmt: skip
        for foot in foot_bodies:
            # intprm = (data spec bit "found", reduce none, num 1): the number of contacts.
            spec.add_sensor(name=f"{foot}_floor_contact", type=mujoco.mjtSensor.mjSENS_CONTACT,
                            objtype=mujoco.mjtObj.mjOBJ_BODY, objname=foot,
                            reftype=mujoco.mjtObj.mjOBJ_GEOM, refname=FLOOR_GEOM_NAME,
                            intprm=[1, 0, 1])  # fmt: skip
        for joint in JOINT_NAMES:
            spec.add_sensor(name=f"{joint}_force", type=mujoco.mjtSensor.mjSENS_ACTUATORFRC,
                            objtype=mujoco.mjtObj.mjOBJ_ACTUATOR, objname=joint)  # fmt: skip
        self.model: mujoco.MjModel = spec.compile()
        self.tracked_bodies = tuple(tracked_bodies)
        self.foot_bodies = tuple(foot_bodies)
        self.layout = self._layout()
        m = self.model
        if m.nq != NUM_BASE_QPOS + len(JOINT_NAMES) or m.nu != len(JOINT_NAMES):
            raise RuntimeError(f"unexpected model sizes nq={m.nq} nu={m.nu}")
        for i, joint in enumerate(JOINT_NAMES):  # actuator order is JOINT_NAMES order
            if m.actuator(i).name != joint or m.joint(joint).qposadr[0] != NUM_BASE_QPOS + i:
                raise RuntimeError(f"actuator/joint order differs from JOINT_NAMES at {joint}")
        self.nstate = mujoco.mj_stateSize(m, FULL_PHYSICS)
        self.home_pelvis_height_m = self._home_pelvis_height()

    def _layout(self) -> SensorLayout:
        m = self.model

        def cols(name: str) -> np.ndarray:
            s = m.sensor(name)
            return np.arange(s.adr[0], s.adr[0] + s.dim[0])

        frame = {kind: np.stack([cols(f"{b}_{kind}") for b in self.tracked_bodies])
                 for kind, _, _ in _FRAME_KINDS}  # fmt: skip
        return SensorLayout(
            body_pos=frame["pos"], body_quat=frame["quat"], body_linvel=frame["linvel"],
            body_angvel=frame["angvel"],
            foot_contacts=np.array([cols(f"{f}_floor_contact")[0] for f in self.foot_bodies]),
            actuator_force=np.array([cols(f"{j}_force")[0] for j in JOINT_NAMES]))  # fmt: skip

    def _home_pelvis_height(self) -> float:
        """Pelvis height (m) that puts the lowest point of the feet's collision geoms on the
        floor in the home posture, by MuJoCo forward kinematics (not a hard-coded figure)."""
        m = self.model
        d = mujoco.MjData(m)
        d.qpos[:] = self.home_qpos(0.0, 0.0, 0.0, pelvis_height_m=0.0)
        mujoco.mj_kinematics(m, d)
        foot_ids = {m.body(b).id for b in self.foot_bodies}
        lowest = np.inf
        for g in range(m.ngeom):
            if m.geom_bodyid[g] not in foot_ids:
                continue
            if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_SPHERE:
                raise NotImplementedError("foot geoms other than spheres (the table uses spheres)")
            lowest = min(lowest, d.geom_xpos[g, 2] - m.geom_size[g, 0])
        return float(-lowest)

    def home_qpos(self, x_m: float, y_m: float, yaw_rad: float,
                  pelvis_height_m: float | None = None) -> np.ndarray:  # fmt: skip
        """qpos (36) of the robot standing in the home posture at (x, y) with heading yaw."""
        z = self.home_pelvis_height_m if pelvis_height_m is None else pelvis_height_m
        q = np.zeros(self.model.nq)
        q[:3] = (x_m, y_m, z)
        q[3:7] = (np.cos(0.5 * yaw_rad), 0.0, 0.0, np.sin(0.5 * yaw_rad))
        q[NUM_BASE_QPOS:] = robot_table().home_q_rad()
        return q
