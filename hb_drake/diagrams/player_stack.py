"""The player systems of a rally, added to a builder in one place: the Drake rally
(``rally_build``) and the evaluator's plant-less player diagram (MuJoCo in lockstep) both call
:func:`add_player`, so both engines run the same systems wired the same way.

Players (``hb_drake.diagrams.policy_files.PolicyFiles``):

- model-based (no checkpoint): ``model_based_striker``; with ``balance.enabled`` the
  ``balance_controller`` (its torques replace the striker's ankle loop and feedforward); with
  ``legwork.jump_enabled`` / ``footwork_enabled`` the legwork systems
  (:mod:`hb_drake.diagrams.legwork_wiring`) between the estimator, the striker and the balance
  controller;
- ``joint_policy`` (direct-PPO / AMP exports);
- ``planner_policy`` -> ``low_level_policy`` (Stage 2/3 exports; without a planner z is held at
  0 by ``z_zero``).

Call :func:`player_config` and :func:`prepare_plant` before ``plant.Finalize()`` (the stance
gains are set on the model), then :func:`add_player`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.systems.primitives import ConstantVectorSource

from hb_drake.config import ConfigError
from hb_drake.diagrams.policy_files import PolicyFiles


# The player systems a rally's or the evaluator's handles name (None where absent).
PLAYER_SYSTEMS = ("striker", "balance", "legwork", "stance_drive", "joint_policy", "planner",
                  "low_level")  # fmt: skip


@dataclass
class PlayerPorts:
    """The player's command ports and systems (None where the player has none)."""

    desired: object  # OutputPort (58): q_d, v_d for the plant's PD actuators
    actuation: object | None  # OutputPort (29, N·m) added to the PD output, or None
    striker: object | None = None
    balance: object | None = None
    legwork: object | None = None
    stance_drive: object | None = None
    joint_policy: object | None = None
    planner: object | None = None
    low_level: object | None = None
    note: str = ""  # appended to the policy's name (e.g. the held z)


def is_model_based(files: PolicyFiles) -> bool:
    return files.low_level is None and files.joint_policy is None


def player_config(config, files: PolicyFiles):
    """The config the player runs with: for the model-based player with ``balance.enabled``,
    the striker's gains as the balance system wants them (it replaces the ankle loop)."""
    if is_model_based(files) and config.balance.enabled:
        from hb_drake.control.balance_model import balanced_striker_config

        return dataclasses.replace(config, striker=balanced_striker_config(
            config.striker, config.balance))  # fmt: skip
    return config


def prepare_plant(plant, robot, config, files: PolicyFiles) -> None:
    """Before ``Finalize()``: the model-based player's stance gains (``config`` from
    :func:`player_config`)."""
    if is_model_based(files):
        from hb_drake.control.stance_gains import apply_stance_gains

        apply_stance_gains(plant, robot, config.striker)


def add_player(builder, plant, robot, config, files: PolicyFiles, estimator,
               state_port) -> PlayerPorts:  # fmt: skip
    """Add the player's systems, fed by ``estimator`` (MocapEstimator) and ``state_port`` (the
    robot instance's [q, v]); returns the ports the caller connects to its physics."""

    def add(system, name):
        system.set_name(name)
        return builder.AddSystem(system)

    if is_model_based(files):
        return _add_model_based(builder, add, plant, robot, config, estimator, state_port)
    if files.joint_policy is not None:
        from hb_drake.systems.joint_policy import JointPolicy

        joint = add(JointPolicy(plant, robot, files.joint_policy, config.sim), "joint_policy")
        builder.Connect(estimator.GetOutputPort("planner_observation"),
                        joint.GetInputPort("planner_observation"))  # fmt: skip
        builder.Connect(state_port, joint.GetInputPort("robot_state"))
        return PlayerPorts(joint.GetOutputPort("desired_state"), None, joint_policy=joint)
    from hb_drake.systems.low_level_policy import LowLevelPolicy
    from hb_drake.systems.planner_policy import PlannerPolicy

    low = add(LowLevelPolicy(plant, robot, files.low_level, config.sim), "low_level_policy")
    builder.Connect(state_port, low.GetInputPort("robot_state"))
    ports = PlayerPorts(low.GetOutputPort("desired_state"), None, low_level=low)
    if files.planner is not None:
        planner = add(PlannerPolicy(plant, robot, files.planner, config.sim), "planner_policy")
        builder.Connect(estimator.GetOutputPort("planner_observation"),
                        planner.GetInputPort("planner_observation"))  # fmt: skip
        builder.Connect(state_port, planner.GetInputPort("robot_state"))
        builder.Connect(planner.GetOutputPort("z"), low.GetInputPort("z"))
        ports.planner = planner
    else:
        zero = add(ConstantVectorSource(np.zeros(low.z_input.size())), "z_zero")
        builder.Connect(zero.get_output_port(), low.GetInputPort("z"))
        ports.note = " (no planner.npz: z held at 0)"
    return ports


def _add_model_based(builder, add, plant, robot, config, estimator, state_port) -> PlayerPorts:
    from hb_drake.control.hit_point import hit_search_enabled
    from hb_drake.systems.model_based_striker import ModelBasedStriker

    reach = standing_reach_indicator(config) if hit_search_enabled(config.striker) else None
    striker = add(ModelBasedStriker(plant, robot, config, reach_indicator=reach),
                  "model_based_striker")  # fmt: skip
    legs = None
    crossing = estimator.GetOutputPort("predicted_crossing")
    estimate = estimator.GetOutputPort("shuttle_estimate")
    if config.legwork.moves_feet:
        from hb_drake.diagrams.legwork_wiring import add_legwork

        if not config.balance.enabled:
            raise ConfigError("legwork.jump_enabled / footwork_enabled / lean_enabled need "
                              "balance.enabled")  # fmt: skip
        legs = add_legwork(builder, plant, robot, config, crossing, state_port, estimate)
        crossing, estimate = legs.crossing_for_striker, legs.estimate_for_striker
        if config.legwork.jump_enabled:  # the striker picks the jump returns, the legs jump
            builder.Connect(striker.GetOutputPort("jump_request"),
                            legs.legwork.GetInputPort("jump_request"))  # fmt: skip
            builder.Connect(legs.legwork.GetOutputPort("legs_free_s"),
                            striker.GetInputPort("legs_free_s"))  # fmt: skip
    builder.Connect(crossing, striker.GetInputPort("predicted_crossing"))
    builder.Connect(estimate, striker.GetInputPort("shuttle_estimate"))
    builder.Connect(estimator.GetOutputPort("estimator_status"),
                    striker.GetInputPort("estimator_status"))  # fmt: skip
    builder.Connect(state_port, striker.GetInputPort("robot_state"))
    ports = PlayerPorts(striker.GetOutputPort("desired_state"), None, striker=striker)
    if legs is not None:
        ports.legwork, ports.stance_drive = legs.legwork, legs.drive
    # Torques into the plant's actuation input, which the plant adds to the PD output: the
    # balance controller's or, without it, the striker's feedforward. The balance QP's torques
    # already carry the arm's inverse dynamics (the plan's accelerations through the whole-body
    # dynamics), so with it on the striker's feedforward is not added (it would count them
    # twice).
    if config.balance.enabled:
        from hb_drake.systems.balance_controller import BalanceController

        bal = add(BalanceController(plant, robot, config.balance), "balance_controller")
        builder.Connect(state_port, bal.GetInputPort("robot_state"))
        ports.actuation, ports.balance = bal.GetOutputPort("actuation"), bal
        if legs is not None:
            from hb_drake.diagrams.legwork_wiring import connect_legwork

            ports.desired, ports.actuation = connect_legwork(builder, legs, ports.desired, bal)
        builder.Connect(ports.desired, bal.GetInputPort("desired_state"))
        builder.Connect(striker.GetOutputPort("arm_plan"), bal.GetInputPort("arm_plan"))
    elif config.striker.feedforward:
        ports.actuation = striker.GetOutputPort("feedforward_torque")
    return ports


def standing_reach_indicator(config):
    """The analytic verification's standing reachability map as p_B (N, 3) -> (N,) in [0, 1]
    (the striker's hit-point search reads it; from the verification's disk cache, computed
    once when missing, which takes minutes)."""
    from hb_drake.verification.jump_apex import estimate_jump_apex
    from hb_drake.verification.reachability import (_standing_plant, compute_reachability,
                                                    striker_map_config)  # fmt: skip

    config = striker_map_config(config)
    vcfg = config.verification
    world = _standing_plant(config)
    apex = estimate_jump_apex(world["plant"], world["handles"], vcfg.jump_crouch_knee_rad,
                              vcfg.jump_takeoff_knee_rad)  # fmt: skip
    rmap, _ = compute_reachability(config, apex_com_height_m=apex.apex_com_height_m,
                                   modes=("standing",))  # fmt: skip
    return rmap.indicator("standing")
