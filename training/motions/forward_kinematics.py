"""Forward kinematics of clips on the project's model (Drake MultibodyPlant of the one MJCF).

Gives, per frame of a :class:`~training.motions.clip.MotionClip`, the racket pose X_CR (the
reference racket pose for augmentation and rewards), the foot poses, and the robot's centre of
mass. The court frame C is Drake's world frame W here.

The MJCF also holds the shuttle (a 5 g free body in the same model instance). Kinematic queries
here concern the robot only, so the shuttle is parked at a fixed pose and its mass is set to zero
in the context (a context parameter), which removes it from every centre-of-mass computation.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RigidBody

from hb_drake.models.drake_plant import G1PlantHandles, add_g1_racket, foot_contact_points_F
from hb_drake.models.robot_table import FOOT_BODY_NAMES, robot_table

from training.motions.clip import MotionClip

# Where the (massless) shuttle sits in kinematic contexts: a fixed, harmless pose.
SHUTTLE_PARK_P_W_M = np.array([0.0, 0.0, 3.0])


@dataclass(frozen=True)
class ClipPlant:
    """A continuous-time plant of the project's model for kinematics, with its handles."""

    plant: MultibodyPlant
    handles: G1PlantHandles
    q_joint_idx: np.ndarray  # (29,) joint positions in q, JOINT_NAMES order
    q_base_idx: np.ndarray  # (7,) pelvis quaternion wxyz then position, in q
    q_shuttle_idx: np.ndarray  # (7,) shuttle quaternion wxyz then position, in q

    def new_context(self):
        """A context with the shuttle parked and massless (see the module docstring)."""
        ctx = self.plant.CreateDefaultContext()
        self.handles.shuttle.SetMass(ctx, 0.0)
        q = self.plant.GetPositions(ctx).copy()
        q[self.q_shuttle_idx] = np.concatenate([[1.0, 0.0, 0.0, 0.0], SHUTTLE_PARK_P_W_M])
        self.plant.SetPositions(ctx, q)
        return ctx

    def q_of(self, joint_pos_rad, root_pos_C_m, root_quat_wxyz) -> np.ndarray:
        """The plant's q for one frame (shuttle parked)."""
        q = np.zeros(self.plant.num_positions())
        q[self.q_shuttle_idx] = np.concatenate([[1.0, 0.0, 0.0, 0.0], SHUTTLE_PARK_P_W_M])
        q[self.q_base_idx[:4]] = root_quat_wxyz
        q[self.q_base_idx[4:]] = root_pos_C_m
        q[self.q_joint_idx] = joint_pos_rad
        return q

    def split_q(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(joint_pos_rad (29), root_pos_C_m (3), root_quat_wxyz (4, normalized)) from q."""
        quat = np.asarray(q[self.q_base_idx[:4]], dtype=float)
        return (np.asarray(q[self.q_joint_idx], dtype=float).copy(),
                np.asarray(q[self.q_base_idx[4:]], dtype=float).copy(),
                quat / np.linalg.norm(quat))  # fmt: skip


@functools.lru_cache(maxsize=1)
def clip_plant() -> ClipPlant:
    """The (cached) kinematics plant of the default model."""
    plant = MultibodyPlant(0.0)
    handles = add_g1_racket(plant)
    plant.Finalize()
    if not (handles.pelvis.is_floating_base_body() and handles.shuttle.is_floating_base_body()):
        raise RuntimeError("expected free pelvis and shuttle bodies in the model")
    base0 = handles.pelvis.floating_positions_start()
    sh0 = handles.shuttle.floating_positions_start()
    return ClipPlant(plant=plant, handles=handles,
                     q_joint_idx=handles.joint_position_indices(plant),
                     q_base_idx=np.arange(base0, base0 + 7),
                     q_shuttle_idx=np.arange(sh0, sh0 + 7))  # fmt: skip


def sole_half_height_m() -> float:
    """Height of a foot body's frame origin above the floor when its sole is flat on it, m.

    The sole is four spheres at z = -0.025 m in the foot frame (radius from the table).
    """
    table = robot_table()
    pts = foot_contact_points_F()[FOOT_BODY_NAMES[0]]
    radius = min(g.size[0] for b in table.bodies if b.name in FOOT_BODY_NAMES
                 for g in b.geoms if g.kind == "sphere")  # fmt: skip
    return float(-np.min(pts[:, 2]) + radius)


def _frames(clip: MotionClip):
    cp = clip_plant()
    ctx = cp.new_context()
    for i in range(clip.num_frames):
        cp.plant.SetPositions(ctx, cp.q_of(clip.joint_pos_rad[i], clip.root_pos_C_m[i],
                                           clip.root_quat_wxyz[i]))  # fmt: skip
        yield cp, ctx


def body_poses_C(clip: MotionClip, bodies: list[RigidBody]) -> tuple[np.ndarray, np.ndarray]:
    """Positions (T, B, 3) m and rotations (T, B, 3, 3) of ``bodies``' frames in C."""
    p = np.zeros((clip.num_frames, len(bodies), 3))
    R = np.zeros((clip.num_frames, len(bodies), 3, 3))
    for i, (cp, ctx) in enumerate(_frames(clip)):
        for j, b in enumerate(bodies):
            X = cp.plant.EvalBodyPoseInWorld(ctx, b)
            p[i, j], R[i, j] = X.translation(), X.rotation().matrix()
    return p, R


def racket_pose_C(clip: MotionClip) -> tuple[np.ndarray, np.ndarray]:
    """The reference racket pose per frame: p_CR (T, 3) m (string-bed centre) and R_CR (T, 3, 3).

    Column 2 of R_CR is the forehand face normal +z_R in C; -z_R is the backhand face.
    """
    p, R = body_poses_C(clip, [clip_plant().handles.racket])
    return p[:, 0], R[:, 0]


def racket_velocity_C(clip: MotionClip) -> np.ndarray:
    """(T, 3) velocity of the string-bed centre in C by central differences, m/s."""
    p, _ = racket_pose_C(clip)
    return np.gradient(p, clip.dt_s, axis=0)


def foot_poses_C(clip: MotionClip) -> tuple[np.ndarray, np.ndarray]:
    """Foot body frames [left, right]: positions (T, 2, 3) m and rotations (T, 2, 3, 3)."""
    return body_poses_C(clip, list(clip_plant().handles.feet))


def com_C(clip: MotionClip) -> np.ndarray:
    """(T, 3) robot centre of mass in C, m (racket included, shuttle excluded)."""
    out = np.zeros((clip.num_frames, 3))
    for i, (cp, ctx) in enumerate(_frames(clip)):
        out[i] = cp.plant.CalcCenterOfMassPositionInWorld(ctx)
    return out
