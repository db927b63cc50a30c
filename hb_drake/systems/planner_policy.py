"""PlannerPolicy: the learned planner, planner observation + robot state -> skill latent z.

Ports:
    input  "planner_observation" (35): the MocapEstimator's output of the same name.
    input  "robot_state" (nq_i + nv_i): ``plant.get_state_output_port(model_instance)``.
    output "z" (8): the latent in [-1, 1]^8 (the checkpoint's output, clipped to [-1, 1]).

Rate: the output is computed from the inputs on demand and cached by Drake; its one consumer,
the LowLevelPolicy, samples it at its 50 Hz tick, so the planner runs once per policy tick and
its z reaches the low level in the same tick, as in training (no extra one-tick delay that a
second discrete state would add). The observation inputs are themselves sample-and-hold (the
estimator's mocap rate, the plant's 1 kHz state), so the system holds no state of its own.

Inference is NumPy on the checkpoint's weights (hb_drake.policies.checkpoint): no torch, no
thread pool; ``benchmarks/rally_rtf.py`` measures the per-call cost.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from hb_drake.policies.checkpoint import PolicyCheckpoint
from hb_drake.policies.observation_terms import (
    PLANNER_OBS_DIM, ROBOT_STATE_GROUPS, ObservationAssembler,
)  # fmt: skip
from hb_drake.systems.policy_io import RobotTerms, load_for_runtime
from hb_drake.systems.robot_state_layout import RobotStateLayout

PLANNER_GROUPS = ("planner_obs", *ROBOT_STATE_GROUPS)


class PlannerPolicy(LeafSystem):
    """Learned planner (kind "planner" checkpoint): planner observation + robot state -> z."""

    def __init__(self, plant, handles, checkpoint: PolicyCheckpoint | str, sim_cfg):
        """
        Args:
            plant, handles: the finalized plant and ``add_g1_racket`` handles (state layout).
            checkpoint: a path or a loaded checkpoint; refused unless it fits (CheckpointMismatch).
            sim_cfg: ``HbConfig.sim`` (the rates the checkpoint must match).
        """
        super().__init__()
        self.checkpoint = load_for_runtime(checkpoint, kind="planner", sim_cfg=sim_cfg,
                                           allowed_groups=PLANNER_GROUPS,
                                           output_dim=None)  # fmt: skip
        # A planner's output is its z (the checkpoint refuses output_dim != latent_dim).
        nz = self.checkpoint.latent_dim
        self._layout = RobotStateLayout.from_plant(plant, handles)
        self._asm = ObservationAssembler(self.checkpoint.obs_names, nz)
        self._terms = RobotTerms(self._layout, self._asm.groups)
        self.planner_observation_input = self.DeclareVectorInputPort(
            "planner_observation", PLANNER_OBS_DIM)
        self.robot_state_input = self.DeclareVectorInputPort(
            "robot_state", self._layout.state_size)
        self.z_output = self.DeclareVectorOutputPort("z", nz, self._calc_z)

    def observation(self, context) -> np.ndarray:
        """The network input (raw, before normalization) for the current inputs."""
        terms = self._terms(self.robot_state_input.Eval(context))
        terms["planner_obs"] = self.planner_observation_input.Eval(context)
        return self._asm.assemble(terms)

    def _calc_z(self, context, output: BasicVector) -> None:
        _, z = self.checkpoint.act(self.observation(context))
        output.SetFromVector(np.clip(z, -1.0, 1.0))
