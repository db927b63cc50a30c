"""The player half of the rally diagram without the plant: mocap estimator + player, fed the
robot's instance state from outside, so another physics engine (MuJoCo) can drive exactly the
systems the Drake runtime runs, with the same periodic events at the same times.

:func:`build_player_diagram` returns the diagram (input port ``instance_state``: the robot model
instance's [q, v] in Drake's layout; output ports ``desired_state``: q_d (29), v_d (29) for the
joint PD, and ``actuation`` (29, N·m): the torques the rally adds to the PD output, the balance
controller's or the striker's feedforward, zeros for the policies) and :class:`PlayerHandles`.
The plant lives in its own, never-simulated diagram: the striker and the policies use it only
for kinematics and state layouts.

Lockstep with an engine stepping at the plant's period h (what the Drake rally's discrete plant
does): at step k, read ``desired_state`` (the command from the events before t_k, which is what
Drake's plant step at t_k sees), fix ``instance_state`` to the state at t_k, then
``AdvanceTo(t_k + h)`` (it runs the events due at t_k on that state), then step the physics.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from hb_drake.models.drake_plant import add_runtime_plant, set_home_state
from hb_drake.models.robot_table import NUM_JOINTS
from hb_drake.systems.robot_state_layout import RobotStateLayout

MODEL_BASED = "model-based"


@dataclass
class PlayerHandles:
    """What a caller of :func:`build_player_diagram` needs."""

    plant: object
    robot: object  # G1PlantHandles
    layout: RobotStateLayout
    model_diagram: object  # owns the plant
    estimator: object
    config: object  # the HbConfig the player was built with (balance's striker gains applied)
    striker: object | None = None
    balance: object | None = None
    planner: object | None = None
    low_level: object | None = None
    joint_policy: object | None = None


def build_player_diagram(config, player: str = MODEL_BASED, *, mocap_seed: int | None = None):
    """(diagram, PlayerHandles) for ``player`` (``model-based`` or a checkpoint, as
    ``hb_drake.diagrams.rally_build.resolve_policy`` reads it; a refused checkpoint raises)."""
    from hb_drake.control.stance_gains import apply_stance_gains
    from hb_drake.diagrams.rally_build import resolve_policy_files
    from hb_drake.systems.mocap_estimator import MocapEstimator

    files = resolve_policy_files(player)
    model_based = files.low_level is None and files.joint_policy is None
    mb = DiagramBuilder()
    plant, _, robot = add_runtime_plant(mb, config)
    if model_based:
        if config.balance.enabled:
            from hb_drake.control.balance_model import balanced_striker_config

            # As the rally builds it: the balance system replaces the striker's ankle loop and
            # sets the stance gains.
            config = dataclasses.replace(config, striker=balanced_striker_config(
                config.striker, config.balance))  # fmt: skip
        apply_stance_gains(plant, robot, config.striker)
    plant.Finalize()
    model_diagram = mb.Build()
    layout = RobotStateLayout.from_plant(plant, robot)

    b = DiagramBuilder()

    def add(system, name):
        system.set_name(name)
        return b.AddSystem(system)

    est = add(MocapEstimator(config, robot.shuttle.index(), robot.pelvis.index(), seed=mocap_seed,
                             instance_state_layout=(layout.state_size, layout.shuttle_p_W,
                                                    layout.quat_wxyz, layout.p_WB)),
              "mocap_estimator")  # fmt: skip
    b.ExportInput(est.GetInputPort("instance_state"), "instance_state")
    h = PlayerHandles(plant, robot, layout, model_diagram, est, config)
    actuation = None
    if model_based:
        from hb_drake.control.hit_point import hit_search_enabled
        from hb_drake.diagrams.rally_build import standing_reach_indicator
        from hb_drake.systems.model_based_striker import ModelBasedStriker

        reach = standing_reach_indicator(config) if hit_search_enabled(config.striker) else None
        s = add(ModelBasedStriker(plant, robot, config, reach_indicator=reach),
                "model_based_striker")  # fmt: skip
        b.Connect(est.GetOutputPort("predicted_crossing"), s.GetInputPort("predicted_crossing"))
        b.Connect(est.GetOutputPort("shuttle_estimate"), s.GetInputPort("shuttle_estimate"))
        b.Connect(est.GetOutputPort("estimator_status"), s.GetInputPort("estimator_status"))
        b.ConnectInput("instance_state", s.GetInputPort("robot_state"))
        desired, h.striker = s.GetOutputPort("desired_state"), s
        # The torques the rally adds to the PD (rally_build): the balance controller's, or the
        # striker's feedforward without it.
        if config.balance.enabled:
            from hb_drake.systems.balance_controller import BalanceController

            bal = add(BalanceController(plant, robot, config.balance), "balance_controller")
            b.ConnectInput("instance_state", bal.GetInputPort("robot_state"))
            b.Connect(desired, bal.GetInputPort("desired_state"))
            b.Connect(s.GetOutputPort("arm_plan"), bal.GetInputPort("arm_plan"))
            actuation, h.balance = bal.GetOutputPort("actuation"), bal
        elif config.striker.feedforward:
            actuation = s.GetOutputPort("feedforward_torque")
    elif files.joint_policy is not None:
        from hb_drake.systems.joint_policy import JointPolicy

        joint = add(JointPolicy(plant, robot, files.joint_policy, config.sim), "joint_policy")
        b.Connect(est.GetOutputPort("planner_observation"),
                  joint.GetInputPort("planner_observation"))  # fmt: skip
        b.ConnectInput("instance_state", joint.GetInputPort("robot_state"))
        desired, h.joint_policy = joint.GetOutputPort("desired_state"), joint
    else:
        from hb_drake.systems.low_level_policy import LowLevelPolicy
        from hb_drake.systems.planner_policy import PlannerPolicy

        low = add(LowLevelPolicy(plant, robot, files.low_level, config.sim), "low_level_policy")
        b.ConnectInput("instance_state", low.GetInputPort("robot_state"))
        if files.planner is not None:
            pl = add(PlannerPolicy(plant, robot, files.planner, config.sim), "planner_policy")
            b.Connect(est.GetOutputPort("planner_observation"),
                      pl.GetInputPort("planner_observation"))  # fmt: skip
            b.ConnectInput("instance_state", pl.GetInputPort("robot_state"))
            b.Connect(pl.GetOutputPort("z"), low.GetInputPort("z"))
            h.planner = pl
        else:
            zero = add(ConstantVectorSource(np.zeros(low.z_input.size())), "z_zero")
            b.Connect(zero.get_output_port(), low.GetInputPort("z"))
        desired, h.low_level = low.GetOutputPort("desired_state"), low
    b.ExportOutput(desired, "desired_state")
    if actuation is None:
        actuation = add(ConstantVectorSource(np.zeros(NUM_JOINTS)), "no_actuation").get_output_port()
    b.ExportOutput(actuation, "actuation")
    diagram = b.Build()
    diagram.set_name("player")
    return diagram, h


def home_instance_state(h: PlayerHandles, config) -> np.ndarray:
    """The instance state the rally starts from: the plant's default state with the robot in
    its home posture at ``config.robot``'s placement (``set_home_state``)."""
    ctx = h.plant.CreateDefaultContext()
    set_home_state(h.plant, ctx, h.robot, config.robot.base_xy_m, config.robot.base_yaw_rad)
    return h.plant.GetPositionsAndVelocities(ctx, h.robot.model_instance).copy()


def reset_player(h, root_context) -> None:
    """The player's state back to start-up (after a fall): the striker's home -> ready move, a
    policy's initial command. ``h``: :class:`PlayerHandles` or the rally's ``RallyHandles``
    (both name the player systems ``striker``, ``low_level``, ``planner``, ``joint_policy``)."""
    if h.striker is not None:
        h.striker.restart(h.striker.GetMyMutableContextFromRoot(root_context))
    for system in (getattr(h, "balance", None), h.low_level, h.planner,
                   getattr(h, "joint_policy", None)):
        if system is not None:
            ctx = system.GetMyMutableContextFromRoot(root_context)
            ctx.get_mutable_discrete_state().SetFrom(
                system.CreateDefaultContext().get_discrete_state())

