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

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, PassThrough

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
    legwork: object | None = None
    stance_drive: object | None = None


def build_player_diagram(config, player: str = MODEL_BASED, *, mocap_seed: int | None = None):
    """(diagram, PlayerHandles) for ``player`` (``model-based`` or a checkpoint, as
    ``hb_drake.diagrams.rally_build.resolve_policy`` reads it; a refused checkpoint raises)."""
    from hb_drake.diagrams.player_stack import (
        PLAYER_SYSTEMS, add_player, player_config, prepare_plant,
    )  # fmt: skip
    from hb_drake.diagrams.rally_build import resolve_policy_files
    from hb_drake.systems.mocap_estimator import MocapEstimator

    files = resolve_policy_files(player)
    mb = DiagramBuilder()
    plant, _, robot = add_runtime_plant(mb, config)
    config = player_config(config, files)  # as the rally builds it
    prepare_plant(plant, robot, config, files)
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
    # One port carries the exported instance state to every system, as the plant's state
    # output does in the rally.
    state = add(PassThrough(layout.state_size), "instance_state")
    b.ExportInput(state.get_input_port(), "instance_state")
    b.Connect(state.get_output_port(), est.GetInputPort("instance_state"))
    h = PlayerHandles(plant, robot, layout, model_diagram, est, config)
    player = add_player(b, plant, robot, config, files, est, state.get_output_port())
    for name in PLAYER_SYSTEMS:
        setattr(h, name, getattr(player, name))
    desired, actuation = player.desired, player.actuation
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
