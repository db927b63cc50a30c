"""After a fall: the robot back to its ready stance and the player back to start-up.

One rule for every runner of the rally diagram (the rally runner, the evaluator's Drake engine)
and for the MuJoCo engine's player: a fall (the rally referee's: the pelvis below
``robot.fall_pelvis_height_m``, or a robot body other than the feet on the floor) fails the serve
and resets the robot, as the reference evaluation does. The check runs every
``FALL_CHECK_S`` of simulated time, between ``Simulator.AdvanceTo`` calls
(:func:`advance_with_fall_checks`, the loop every Drake runner advances the rally with, so they
all check at the same simulated times and simulate the same rally).

The reset puts the robot's joints and base back in the home posture at rest at
``config.robot``'s placement (the shuttle keeps flying), the striker back to its home -> ready
move and every other player system (balance, legwork, policies) to its default state.
"""

from __future__ import annotations

from collections.abc import Callable

FALL_CHECK_S = 0.05  # simulated time between fall checks (s)


def reset_player(h, root_context) -> None:
    """The player's state back to start-up (after a fall): a system with a ``restart`` (the
    striker: its home -> ready move; Legwork: no plan) by it, which keeps its log of decisions
    or plans; every other player system's state (policies, balance) at its default. ``h``: the
    evaluation's ``PlayerHandles`` or the rally's ``RallyHandles`` (both name the player systems
    as ``hb_drake.diagrams.player_stack.PLAYER_SYSTEMS``)."""
    from hb_drake.diagrams.player_stack import PLAYER_SYSTEMS

    for name in PLAYER_SYSTEMS:
        system = getattr(h, name, None)
        if system is None:
            continue
        context = system.GetMyMutableContextFromRoot(root_context)
        restart = getattr(system, "restart", None)
        if restart is not None:
            restart(context)
        else:
            system.SetDefaultContext(context)


def reset_robot(rs, config) -> None:
    """Back to the ready stance after a fall (module docstring); the shuttle is kept.
    ``rs``: the ``RallySimulation`` of ``hb_drake.diagrams.rally_run.start_rally``."""
    from hb_drake.models.drake_plant import set_home_state

    h, plant, pc = rs.handles, rs.handles.plant, rs.plant_context
    X_S = plant.GetFreeBodyPose(pc, h.robot.shuttle)
    V_S = plant.EvalBodySpatialVelocityInWorld(pc, h.robot.shuttle)
    set_home_state(plant, pc, h.robot, config.robot.base_xy_m, config.robot.base_yaw_rad)
    plant.SetFreeBodyPose(pc, h.robot.shuttle, X_S)
    plant.SetFreeBodySpatialVelocity(pc, h.robot.shuttle, V_S)
    reset_player(h, rs.root)


def check_and_reset(rs, config) -> bool:
    """Reset the robot if the referee saw it down at its last judging tick; True if it did."""
    h = rs.handles
    if not h.referee.fallen(h.referee.GetMyContextFromRoot(rs.root)):
        return False
    reset_robot(rs, config)
    return True


def advance_with_fall_checks(
    rs, config, t_target_s: float, on_chunk: Callable[[float, bool], None] | None = None, *,
    poll_s: float | None = None, on_poll: Callable[[], None] | None = None,
    advance_to: Callable[[float], None] | None = None,
) -> None:
    """Advance the rally ``rs`` to ``t_target_s`` (s) in ``FALL_CHECK_S`` chunks, checking for a
    fall (:func:`check_and_reset`) after each; then ``on_chunk(t_s, reset)`` with the chunk's
    end time and whether it reset the robot. ``poll_s``: each chunk advanced in steps of at
    most this, ``on_poll()`` after each (the chunks, and so the simulation, are unchanged).
    ``advance_to``: what advances the simulator (default ``rs.simulator.AdvanceTo``; a runner
    timing the simulation wraps it)."""
    if poll_s is not None and not poll_s > 0.0:
        raise ValueError(f"poll_s must be > 0, got {poll_s}")
    advance_to = advance_to or rs.simulator.AdvanceTo
    root = rs.root
    while root.get_time() < t_target_s - 1e-12:
        t_check = min(t_target_s, root.get_time() + FALL_CHECK_S)
        if poll_s is None:
            advance_to(t_check)
        else:
            while root.get_time() < t_check - 1e-12:
                advance_to(min(t_check, root.get_time() + poll_s))
                if on_poll is not None:
                    on_poll()
        reset = check_and_reset(rs, config)
        if on_chunk is not None:
            on_chunk(t_check, reset)
