"""LowLevelPolicy: the learned skill policy, z + robot state + last action -> 29 joint targets.

Ports:
    input  "z" (8): the skill latent (PlannerPolicy's "z", or a constant source).
    input  "robot_state" (nq_i + nv_i): ``plant.get_state_output_port(model_instance)``.
    output "desired_state" (58): ``[q_d (29), v_d = 0 (29)]`` in JOINT_NAMES (= actuator) order,
        for ``plant.get_desired_state_input_port(model_instance)`` (the plant's PD actuators).
    output "joint_targets" (29): q_d alone (rad).
    output "latent" (8): the z used at the last tick (for logs).

Rate: a periodic discrete update at ``sim.policy_period_s`` (50 Hz) reads z and the robot state,
runs the network and holds ``[last_action (29), q_d (29), z (8)]`` in the context's discrete
state; the outputs read that state, so between ticks the plant's 1 kHz PD tracks a constant
target, exactly as the MuJoCo training env (decimation 20). Initial state: last action 0, q_d the
command for action 0 (the checkpoint's offset), z 0.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from hb_drake.models.robot_table import NUM_JOINTS
from hb_drake.policies.checkpoint import PolicyCheckpoint
from hb_drake.policies.observation_terms import ROBOT_STATE_GROUPS, ObservationAssembler
from hb_drake.systems.policy_io import (
    JOINT_TARGETS as _Q, LAST_ACTION as _A, RobotTerms, declare_joint_target_outputs,
    load_for_runtime,
)  # fmt: skip
from hb_drake.systems.robot_state_layout import RobotStateLayout

LOW_LEVEL_GROUPS = ("z", "last_action", *ROBOT_STATE_GROUPS)
# Discrete state layout: last raw action, joint targets q_d (policy_io), then the z used (the
# checkpoint's size).


class LowLevelPolicy(LeafSystem):
    """Learned low-level policy (kind "low_level" checkpoint) at the policy rate."""

    def __init__(self, plant, handles, checkpoint: PolicyCheckpoint | str, sim_cfg):
        """
        Args:
            plant, handles: the finalized plant and ``add_g1_racket`` handles (state layout).
            checkpoint: a path or a loaded checkpoint; refused unless it fits (CheckpointMismatch).
            sim_cfg: ``HbConfig.sim``: the tick period and the rates the checkpoint must match.
        """
        super().__init__()
        self.checkpoint = load_for_runtime(checkpoint, kind="low_level", sim_cfg=sim_cfg,
                                           allowed_groups=LOW_LEVEL_GROUPS,
                                           output_dim=NUM_JOINTS)  # fmt: skip
        self._layout = RobotStateLayout.from_plant(plant, handles)
        nz = self.checkpoint.latent_dim
        self._z = slice(2 * NUM_JOINTS, 2 * NUM_JOINTS + nz)
        self._asm = ObservationAssembler(self.checkpoint.obs_names, nz)
        self._terms = RobotTerms(self._layout, self._asm.groups)
        self.z_input = self.DeclareVectorInputPort("z", nz)
        self.robot_state_input = self.DeclareVectorInputPort(
            "robot_state", self._layout.state_size)
        x0 = np.zeros(2 * NUM_JOINTS + nz)
        x0[_Q] = self.checkpoint.command(np.zeros(NUM_JOINTS))
        self._state = self.DeclareDiscreteState(x0)
        self.DeclarePeriodicDiscreteUpdateEvent(sim_cfg.policy_period_s, 0.0, self._tick)
        declare_joint_target_outputs(self, self._state)
        self.DeclareVectorOutputPort(
            "latent", nz,
            lambda ctx, out: out.SetFromVector(
                ctx.get_discrete_state(self._state).value()[self._z]),
            prerequisites_of_calc={self.discrete_state_ticket(self._state)})

    def observation(self, context) -> np.ndarray:
        """The network input (raw) from the current inputs and the held last action."""
        terms = self._terms(self.robot_state_input.Eval(context))
        terms["z"] = self.z_input.Eval(context)
        terms["last_action"] = context.get_discrete_state(self._state).value()[_A]
        return self._asm.assemble(terms)

    def _tick(self, context, discrete_state) -> None:
        z = self.z_input.Eval(context)
        a, q_d = self.checkpoint.act(self.observation(context))
        x = np.empty(self._z.stop)
        x[_A], x[_Q], x[self._z] = a, q_d, z
        discrete_state.set_value(self._state, x)
