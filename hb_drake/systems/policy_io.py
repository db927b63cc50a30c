"""What the learned-policy systems share: loading a checkpoint against this runtime, computing
the named robot-state observation terms from the plant's instance state, and the held joint
target outputs of the two systems that command joints (LowLevelPolicy, JointPolicy)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from pydrake.systems.framework import BasicVector

from hb_drake.models.robot_table import JOINT_NAMES, NUM_JOINTS, robot_table
from hb_drake.policies.checkpoint import (
    CheckpointMismatch, ExpectedCheckpoint, PolicyCheckpoint, check_expected,
    load_policy_checkpoint,
)  # fmt: skip
from hb_drake.policies.observation_terms import (
    ROBOT_STATE_GROUPS, ObservationAssembler, robot_state_terms,
)  # fmt: skip
from hb_drake.systems.robot_state_layout import RobotStateLayout


def load_for_runtime(checkpoint: PolicyCheckpoint | str, *, kind: str, sim_cfg,
                     allowed_groups: Iterable[str], output_dim: int | None,
                     obs_names: Sequence[str] | None = None) -> PolicyCheckpoint:  # fmt: skip
    """Load (or take) a checkpoint and refuse it unless it fits this runtime.

    Checked: kind, format version, joint order (JOINT_NAMES), policy and physics rates (the
    config's), output dim (when given), and that every observation name is one this system
    can compute (``allowed_groups``); with ``obs_names``, the exact observation layout (names
    and order, the training method's one definition). The skill latent's size is the checkpoint's own
    (``latent_dim``, written by training from its ``networks.latent_dim``); the systems size
    their z ports by it.
    """
    expected = ExpectedCheckpoint(kind=kind, joint_names=JOINT_NAMES,
                                  policy_rate_hz=sim_cfg.policy_rate_hz,
                                  physics_rate_hz=sim_cfg.physics_rate_hz,
                                  output_dim=output_dim,
                                  obs_names=obs_names)  # fmt: skip
    if isinstance(checkpoint, PolicyCheckpoint):
        diffs = check_expected(checkpoint, expected)
        if diffs:
            raise CheckpointMismatch(checkpoint.path or "<checkpoint>", diffs)
        ck = checkpoint
    else:
        ck = load_policy_checkpoint(checkpoint, expected=expected)
    allowed = set(allowed_groups)
    bad = [n for n in ck.obs_names if n.partition("/")[0] not in allowed]
    if bad:
        raise CheckpointMismatch(ck.path or "<checkpoint>", [
            f"observation layout: a {kind} policy here can read only groups {sorted(allowed)}; "
            f"the checkpoint asks for {bad[:6]}{' ...' if len(bad) > 6 else ''}"])  # fmt: skip
    try:
        ObservationAssembler(ck.obs_names, ck.latent_dim)
    except ValueError as e:
        raise CheckpointMismatch(ck.path or "<checkpoint>", [f"observation layout: {e}"]) from None
    return ck


class RobotTerms:
    """Computes the robot-state observation groups from an instance state vector."""

    def __init__(self, layout: RobotStateLayout, groups: Iterable[str]):
        self._layout = layout
        self._home_q = robot_table().home_q_rad()
        self.needed = any(g in ROBOT_STATE_GROUPS for g in groups)

    def __call__(self, x: np.ndarray) -> dict[str, np.ndarray]:
        if not self.needed:
            return {}
        L = self._layout
        return robot_state_terms(x[L.p_WB], x[L.quat_wxyz], x[L.v_WB_W], x[L.w_WB_W],
                                 x[L.joint_q], x[L.joint_v], self._home_q)  # fmt: skip


# Discrete state of a joint-commanding policy: [last raw action (29), joint targets q_d (29), ...].
LAST_ACTION = slice(0, NUM_JOINTS)
JOINT_TARGETS = slice(NUM_JOINTS, 2 * NUM_JOINTS)


def declare_joint_target_outputs(system, state_index) -> None:
    """Declare ``system``'s outputs "desired_state" (58) = ``[q_d (29), v_d = 0 (29)]`` (for the
    plant's PD actuators) and "joint_targets" (29) = q_d (rad), read from the held discrete
    state ``state_index`` (layout :data:`LAST_ACTION`, :data:`JOINT_TARGETS`)."""
    ticket = {system.discrete_state_ticket(state_index)}

    def desired_state(context, output: BasicVector) -> None:
        q_d = context.get_discrete_state(state_index).value()[JOINT_TARGETS]
        output.SetFromVector(np.concatenate([q_d, np.zeros(NUM_JOINTS)]))

    def joint_targets(context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state(state_index).value()[JOINT_TARGETS])

    system.DeclareVectorOutputPort("desired_state", 2 * NUM_JOINTS, desired_state,
                                   prerequisites_of_calc=ticket)  # fmt: skip
    system.DeclareVectorOutputPort("joint_targets", NUM_JOINTS, joint_targets,
                                   prerequisites_of_calc=ticket)  # fmt: skip
