"""The rally Diagram: built by :func:`build_rally_diagram`, which returns the diagram and the
:class:`RallyHandles` a caller needs (the runner in :mod:`hb_drake.diagrams.rally_run`, tests,
benchmarks).

:func:`build_rally_diagram` wires (every subsystem named; one job each):

- ``plant`` (MultibodyPlant, discrete at ``sim.time_step_s`` = 1 ms, SAP) + ``scene_graph``: the
  G1 + racket + shuttle + court of ``add_g1_racket``; joints driven by the plant's PD-controlled
  actuators through ``plant.get_desired_state_input_port(robot)`` (effort limits clip the PD
  torque inside the plant). Gains: the table's (what training uses) for learned policies, the
  striker's stance gains (``apply_stance_gains``) for the model-based default.
- ``serve_machine`` (ServeMachine): seeded serve schedule; the runner launches each serve
  between ``Simulator.AdvanceTo`` calls (``rally_run.launch_serve``: ``launch_shuttle`` and
  ``RacketImpact.disarm``).
- ``shuttle_aerodynamics`` (drag, C++ symbolic) and ``racket_impact`` (string-bed impulse)
  generalized forces -> ``shuttle_forces`` (Adder) -> the plant's applied generalized force
  (:func:`hb_drake.diagrams.shuttle_physics.add_shuttle_physics`).
- ``mocap_estimator`` (MocapEstimator): planner observation, shuttle estimate, predicted crossing.
- ``rally_referee`` (RallyReferee): per-serve outcomes and metrics, judged every
  ``rally.referee_period_s`` (5 ms).
- policy stack: ``model_based_striker`` (default), ``planner_policy`` -> ``low_level_policy``
  (learned, from checkpoints; without a planner checkpoint z is held at 0 by ``z_zero``), or
  ``joint_policy`` (a joint-space baseline: the estimator's planner observation and the robot
  state in, joint targets out, at the 50 Hz policy rate like the low level).
- ``balance_controller`` (BalanceController, model-based player with ``balance.enabled``): the
  whole-body balance QP's torques into the plant's actuation input (added to the PD), fed by the
  striker's desired state; the striker's ankle-only loop is then off and the stance PD gains are
  ``balance.*_scale`` (``balanced_striker_config``) instead of ``striker.*_scale``.
- ``legwork``, ``legwork_desired``, ``stance_drive`` (``legwork.jump_enabled`` /
  ``footwork_enabled``): :mod:`hb_drake.diagrams.legwork_wiring`.
- loggers (VectorLogSink, named ``log_*``) at ``rally.log_rate_hz`` (50 Hz = the policy rate by
  default): robot+shuttle state, estimate, crossing, desired state, net actuation (and z).

A checkpoint ``policy``: a directory holding ``low_level.npz`` (and optionally ``planner.npz``)
or ``joint_policy.npz``, as ``training.export`` writes, or one ``low_level`` or ``joint_policy``
checkpoint file.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from hb_drake.config import ConfigError
from hb_drake.diagrams.player_stack import (  # noqa: F401  (standing_reach_indicator: re-exported)
    PLAYER_SYSTEMS, add_player, is_model_based, player_config, prepare_plant,
    standing_reach_indicator,
)
from hb_drake.diagrams.policy_files import (  # noqa: F401  (resolve_policy: the callers' name)
    MODEL_BASED, PolicyFiles, resolve_policy, resolve_policy_files,
)
from hb_drake.models.drake_plant import add_runtime_plant
from hb_drake.models.robot_table import JOINT_NAMES
from hb_drake.systems.robot_state_layout import RobotStateLayout


@dataclass
class RallyHandles:
    """What a caller of :func:`build_rally_diagram` needs (systems of the built diagram)."""

    config: object
    plant: object
    scene_graph: object
    robot: object  # G1PlantHandles
    layout: RobotStateLayout
    serve_machine: object
    aerodynamics: object
    impact: object
    estimator: object
    referee: object
    policy_name: str
    striker: object | None = None
    balance: object | None = None  # BalanceController (model-based player, balance.enabled)
    legwork: object | None = None  # Legwork (legwork.jump_enabled / footwork_enabled)
    stance_drive: object | None = None  # StanceDrive (with legwork)
    planner: object | None = None
    low_level: object | None = None
    joint_policy: object | None = None  # JointPolicy (direct-ppo / AMP exports)
    loggers: dict = field(default_factory=dict)


def _check_rates(config) -> None:
    ratio = config.sim.physics_rate_hz / config.rally.log_rate_hz
    if abs(ratio - round(ratio)) > 1e-9:
        raise ConfigError(f"rally.log_rate_hz ({config.rally.log_rate_hz}) must divide "
                          f"sim.physics_rate_hz ({config.sim.physics_rate_hz})")  # fmt: skip
    for key in ("referee_period_s", "impact_check_period_s"):
        steps = getattr(config.rally, key) / config.sim.time_step_s
        if abs(steps - round(steps)) > 1e-9:
            raise ConfigError(f"rally.{key} ({getattr(config.rally, key)}) must be a multiple "
                              f"of sim.time_step_s ({config.sim.time_step_s})")  # fmt: skip


def build_rally_diagram(config, policy: str = MODEL_BASED, *, mocap_seed: int | None = None):
    """Build the rally Diagram.

    Args:
        config: ``HbConfig``.
        mocap_seed: the mocap noise seed (default ``config.seed``, which also seeds the serves).
        policy: ``"model-based"`` (the embedded default) or a checkpoint path (see module doc).

    Returns:
        (diagram, :class:`RallyHandles`).

    Raises:
        CheckpointError / CheckpointMismatch: a checkpoint that is unreadable or does not fit.
    """
    from hb_drake.diagrams.shuttle_physics import add_shuttle_physics
    from hb_drake.systems.mocap_estimator import MocapEstimator
    from hb_drake.systems.rally_referee import RallyReferee
    from hb_drake.systems.serve_machine import ServeMachine

    _check_rates(config)
    files = resolve_policy_files(policy)
    builder = DiagramBuilder()
    plant, scene_graph, robot = add_runtime_plant(builder, config)
    config = player_config(config, files)
    prepare_plant(plant, robot, config, files)
    plant.Finalize()
    inst = robot.model_instance
    actuator_names = [plant.get_joint_actuator(i).joint().name()
                      for i in plant.GetJointActuatorIndices(inst)]  # fmt: skip
    if actuator_names != list(JOINT_NAMES):
        # Every 29-vector of this project (desired state, torques) is in JOINT_NAMES order and the
        # plant orders its per-instance actuation by actuator index; they must agree.
        raise RuntimeError(f"plant actuator order {actuator_names[:3]}... differs from JOINT_NAMES")
    layout = RobotStateLayout.from_plant(plant, robot)
    state_port = plant.get_state_output_port(inst)

    def add(system, name):
        system.set_name(name)
        return builder.AddSystem(system)

    serve_machine = add(ServeMachine(config), "serve_machine")
    # Shuttle forces: drag + string-bed impulse -> the plant, k from the current serve.
    shuttle = add_shuttle_physics(builder, plant, robot, serve_machine.GetOutputPort(
        "drag_k_per_m"), config=config, check_period_s=config.rally.impact_check_period_s)
    aero, impact = shuttle.aerodynamics, shuttle.impact
    estimator = add(MocapEstimator(config, robot.shuttle.index(), robot.pelvis.index(),
                                   seed=mocap_seed,
                                   instance_state_layout=(layout.state_size, layout.shuttle_p_W,
                                                          layout.quat_wxyz, layout.p_WB)),
                    "mocap_estimator")  # fmt: skip
    referee = add(RallyReferee(plant, robot, config.court, config.shuttle.contact_radius_m,
                               period_s=config.rally.referee_period_s,
                               pelvis_min_height_m=config.robot.fall_pelvis_height_m),
                  "rally_referee")  # fmt: skip
    _connect_estimator(builder, plant, robot, estimator)
    _connect_referee(builder, plant, robot, serve_machine, impact, estimator, referee)

    handles = RallyHandles(config=config, plant=plant, scene_graph=scene_graph, robot=robot,
                           layout=layout, serve_machine=serve_machine, aerodynamics=aero,
                           impact=impact, estimator=estimator, referee=referee,
                           policy_name=MODEL_BASED if is_model_based(files)
                           else str(policy))  # fmt: skip
    player = add_player(builder, plant, robot, config, files, estimator, state_port)
    handles.policy_name += player.note
    for name in PLAYER_SYSTEMS:
        setattr(handles, name, getattr(player, name))
    desired = player.desired
    if player.actuation is not None:
        builder.Connect(player.actuation, plant.get_actuation_input_port(inst))
    builder.Connect(desired, plant.get_desired_state_input_port(inst))

    period = 1.0 / config.rally.log_rate_hz
    sources = {
        "state": state_port,
        "estimate": estimator.GetOutputPort("shuttle_estimate"),
        "crossing": estimator.GetOutputPort("predicted_crossing"),
        "desired": desired,
        "tau": plant.get_net_actuation_output_port(inst),
    }
    if handles.low_level is not None:
        sources["z"] = handles.low_level.GetOutputPort("latent")
    for name, port in sources.items():
        sink = add(VectorLogSink(port.size(), period), f"log_{name}")
        builder.Connect(port, sink.get_input_port())
        handles.loggers[name] = sink
    diagram = builder.Build()
    diagram.set_name("rally")
    return diagram, handles


def _connect_estimator(builder, plant, robot, estimator) -> None:
    # The frames from the instance state (the same poses as the all-body list, cheaper).
    builder.Connect(plant.get_state_output_port(robot.model_instance),
                    estimator.GetInputPort("instance_state"))  # fmt: skip


def _connect_referee(builder, plant, robot, serve_machine, impact, estimator, referee) -> None:
    # Shuttle p / v and pelvis height from the instance state (same numbers as the body ports).
    builder.Connect(plant.get_state_output_port(robot.model_instance),
                    referee.GetInputPort("instance_state"))  # fmt: skip
    builder.Connect(plant.get_contact_results_output_port(),
                    referee.GetInputPort("contact_results"))  # fmt: skip
    builder.Connect(serve_machine.GetOutputPort("serve_record"),
                    referee.GetInputPort("serve_record"))  # fmt: skip
    builder.Connect(impact.GetOutputPort("hit"), referee.GetInputPort("racket_hit"))
