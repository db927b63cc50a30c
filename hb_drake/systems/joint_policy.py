"""JointPolicy: a joint-space learned policy (the direct-PPO and AMP baselines), planner
observation + robot state + last action -> 29 joint targets.

Ports:
    input  "planner_observation" (35): the MocapEstimator's output of the same name.
    input  "robot_state" (nq_i + nv_i): ``plant.get_state_output_port(model_instance)``.
    output "desired_state" (58): ``[q_d (29), v_d = 0 (29)]`` in JOINT_NAMES (= actuator) order,
        for ``plant.get_desired_state_input_port(model_instance)`` (the plant's PD actuators).
    output "joint_targets" (29): q_d alone (rad).
    output "observation" (131): the network input the next tick reads (raw, before
        normalization), in the checkpoint's order: the current inputs and the held last action.

The checkpoint (kind "joint_policy") must hold exactly the layout the baselines train with,
:data:`hb_drake.policies.observation_layouts.JOINT_POLICY_GROUPS` ([planner_obs (35), the robot
state s (67), last_action (29)]); any other is refused with the difference named.

Rate: as the LowLevelPolicy, a periodic discrete update at ``sim.policy_period_s`` (50 Hz) reads
the inputs, runs the network and holds ``[last_action (29), q_d (29)]`` in the context's discrete
state; between ticks the plant's 1 kHz PD tracks the held target (the training env's decimation
20). Initial state: last action 0 (training's reset), q_d the checkpoint's offset.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from hb_drake.models.robot_table import NUM_JOINTS
from hb_drake.policies.checkpoint import PolicyCheckpoint
from hb_drake.policies.observation_layouts import JOINT_POLICY_GROUPS, joint_policy_obs_names
from hb_drake.policies.observation_terms import PLANNER_OBS_DIM, ObservationAssembler
from hb_drake.systems.policy_io import (
    JOINT_TARGETS, LAST_ACTION, RobotTerms, declare_joint_target_outputs, load_for_runtime,
)  # fmt: skip
from hb_drake.systems.robot_state_layout import RobotStateLayout


class JointPolicy(LeafSystem):
    """Learned joint-space policy (kind "joint_policy" checkpoint) at the policy rate."""

    def __init__(self, plant, handles, checkpoint: PolicyCheckpoint | str, sim_cfg):
        """
        Args:
            plant, handles: the finalized plant and ``add_g1_racket`` handles (state layout).
            checkpoint: a path or a loaded checkpoint; refused unless it fits (CheckpointMismatch).
            sim_cfg: ``HbConfig.sim``: the tick period and the rates the checkpoint must match.
        """
        super().__init__()
        self.checkpoint = load_for_runtime(checkpoint, kind="joint_policy", sim_cfg=sim_cfg,
                                           allowed_groups=JOINT_POLICY_GROUPS,
                                           output_dim=NUM_JOINTS,
                                           obs_names=joint_policy_obs_names())  # fmt: skip
        self._layout = RobotStateLayout.from_plant(plant, handles)
        self._asm = ObservationAssembler(self.checkpoint.obs_names)
        self._terms = RobotTerms(self._layout, self._asm.groups)
        self.DeclareVectorInputPort("planner_observation", PLANNER_OBS_DIM)
        self.DeclareVectorInputPort("robot_state", self._layout.state_size)
        x0 = np.zeros(2 * NUM_JOINTS)
        x0[JOINT_TARGETS] = self.checkpoint.command(np.zeros(NUM_JOINTS))
        self._state = self.DeclareDiscreteState(x0)
        self.DeclarePeriodicDiscreteUpdateEvent(sim_cfg.policy_period_s, 0.0, self._tick)
        declare_joint_target_outputs(self, self._state)
        self.DeclareVectorOutputPort("observation", self.checkpoint.arch.input_dim,
                                     self._calc_observation)  # fmt: skip

    def observation(self, context) -> np.ndarray:
        """The network input (raw) from the current inputs and the held last action."""
        terms = self._terms(self.GetInputPort("robot_state").Eval(context))
        terms["planner_obs"] = self.GetInputPort("planner_observation").Eval(context)
        terms["last_action"] = context.get_discrete_state(self._state).value()[LAST_ACTION]
        return self._asm.assemble(terms)

    def _calc_observation(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.observation(context))

    def _tick(self, context, discrete_state) -> None:
        a, q_d = self.checkpoint.act(self.observation(context))
        x = np.empty(2 * NUM_JOINTS)
        x[LAST_ACTION], x[JOINT_TARGETS] = a, q_d
        discrete_state.set_value(self._state, x)
