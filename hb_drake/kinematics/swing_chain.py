"""The racket's kinematic chain from the pelvis: the G1 model with only the waist and right-arm
joints left movable, for the striker's held-stance IK.

With the stance held, the racket pose in the pelvis frame P depends on the waist (yaw, roll,
pitch) and the seven right-arm joints alone; the legs, the left arm, the floating base and the
shuttle's free body do not enter it. Solving on the full plant still makes all 43 positions
decision variables (with unit-norm constraints on both quaternions) and differentiates every
constraint with respect to all of them. This plant is the same parsed model
(``hb_drake.models.drake_plant.add_g1_racket``) with the pelvis and the shuttle welded to the
world and every other joint removed (``MultibodyPlant.RemoveJoint``) and welded in its place, so
q has 10 entries and the same joint limits.

Its world frame is the full plant's pelvis frame P: a target p_W goes in as p_P = X_PW p_W. The
chain is checked against the full plant's forward kinematics when built
(:func:`swing_chain`), and every IK result is checked again on the caller's plant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant

from hb_drake.models.robot_table import JOINT_NAMES

# The chain from the pelvis to the racket (JOINT_NAMES spellings).
CHAIN_JOINT_NAMES = ("waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint",
                     "right_shoulder_pitch_joint", "right_shoulder_roll_joint",
                     "right_shoulder_yaw_joint", "right_elbow_joint", "right_wrist_roll_joint",
                     "right_wrist_pitch_joint", "right_wrist_yaw_joint")  # fmt: skip

# Forward kinematics of the chain must match the full plant's to this (m, and rad for the
# rotation's entries): the two are the same parsed model, so they agree to rounding.
_FK_MATCH_TOL = 1e-9


@dataclass
class SwingChain:
    """The reduced plant and what a solver needs from it.

    Attributes:
        plant: finalized MultibodyPlant (continuous); its world frame is the full plant's pelvis
            frame.
        context: a context of ``plant`` to solve in (the callers are sequential).
        racket: the racket body of ``plant``.
        q_index: {joint name: index into ``plant``'s q} for ``CHAIN_JOINT_NAMES``.
        joint_pos: (10,) JOINT_NAMES positions of ``CHAIN_JOINT_NAMES``, in order.
        chain_q_index: (10,) ``plant`` q indices of ``CHAIN_JOINT_NAMES``, in order.
    """

    plant: MultibodyPlant
    context: object
    racket: object
    q_index: dict
    joint_pos: np.ndarray
    chain_q_index: np.ndarray

    def chain_q(self, q_joints: np.ndarray) -> np.ndarray:
        """The chain plant's q from a (29,) JOINT_NAMES-order joint vector."""
        q = np.zeros(self.plant.num_positions())
        q[self.chain_q_index] = np.asarray(q_joints, float)[self.joint_pos]
        return q


def build_swing_chain(config=None) -> SwingChain:
    """Parse the G1 + racket model (``config``: the court and shuttle of the MJCF; they do not
    enter the chain) and reduce it to ``CHAIN_JOINT_NAMES``."""
    from hb_drake.models.drake_plant import add_g1_racket
    from hb_drake.models.mjcf_writer import SHUTTLE_BODY_NAME

    plant = MultibodyPlant(0.0)
    handles = add_g1_racket(plant, None, config)
    inst = handles.model_instance
    for name in JOINT_NAMES:
        if name in CHAIN_JOINT_NAMES:
            continue
        joint = plant.GetJointByName(name, inst)
        plant.RemoveJointActuator(plant.GetJointActuatorByName(name, inst))
        frame_on_parent, frame_on_child = joint.frame_on_parent(), joint.frame_on_child()
        plant.RemoveJoint(joint)
        plant.WeldFrames(frame_on_parent, frame_on_child, RigidTransform())
    world = plant.world_frame()
    plant.WeldFrames(world, handles.pelvis.body_frame(), RigidTransform())
    plant.WeldFrames(world, plant.GetBodyByName(SHUTTLE_BODY_NAME, inst).body_frame(),
                     RigidTransform())  # fmt: skip
    plant.Finalize()
    q_index = {n: int(plant.GetJointByName(n, inst).position_start()) for n in CHAIN_JOINT_NAMES}
    return SwingChain(
        plant=plant, context=plant.CreateDefaultContext(),
        racket=plant.GetBodyByName(handles.racket.name(), inst), q_index=q_index,
        joint_pos=np.array([JOINT_NAMES.index(n) for n in CHAIN_JOINT_NAMES]),
        chain_q_index=np.array([q_index[n] for n in CHAIN_JOINT_NAMES]))  # fmt: skip


def check_against(chain: SwingChain, plant, plant_context, handles) -> float:
    """Largest difference (m; rotation entries) between the racket pose in the pelvis frame by
    the chain and by ``plant``, at ``plant_context``'s q and at that q with every chain joint
    turned by 0.3 rad; raises if above rounding."""
    q_idx = handles.joint_position_indices(plant)
    ctx = plant.CreateDefaultContext()
    chain_ctx = chain.plant.CreateDefaultContext()
    err = 0.0
    for turn_rad in (0.0, 0.3):
        q = plant.GetPositions(plant_context).copy()
        q[q_idx[chain.joint_pos]] += turn_rad
        plant.SetPositions(ctx, q)
        X_PR = plant.EvalBodyPoseInWorld(ctx, handles.pelvis).InvertAndCompose(
            plant.EvalBodyPoseInWorld(ctx, handles.racket))
        chain.plant.SetPositions(chain_ctx, chain.chain_q(q[q_idx]))
        X_PR_chain = chain.plant.EvalBodyPoseInWorld(chain_ctx, chain.racket)
        err = max(err, float(np.max(np.abs(X_PR.translation() - X_PR_chain.translation()))),
                  float(np.max(np.abs(X_PR.rotation().matrix()
                                      - X_PR_chain.rotation().matrix()))))  # fmt: skip
    if err > _FK_MATCH_TOL:
        raise RuntimeError(f"swing chain: racket pose differs from the plant's by {err:.3g} "
                           "(the chain was built from another model?)")  # fmt: skip
    return err


# One chain per process (every plant holds the same robot model), checked once against each
# plant it serves (by id: a plant is not kept alive for it).
_CHAIN: list = []
_CHECKED: set = set()


def swing_chain(plant, plant_context, handles) -> SwingChain:
    """The chain for ``plant``: built on first use, checked against ``plant``'s forward
    kinematics the first time ``plant`` asks."""
    if not _CHAIN:
        _CHAIN.append(build_swing_chain())
    chain = _CHAIN[0]
    if id(plant) not in _CHECKED:
        check_against(chain, plant, plant_context, handles)
        _CHECKED.add(id(plant))
    return chain
