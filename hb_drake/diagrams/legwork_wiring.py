"""The model-based player's legwork in the rally Diagram (``legwork.jump_enabled`` /
``footwork_enabled`` / ``lean_enabled``, with ``balance.enabled``):

- ``legwork`` (Legwork): reads the estimator's predicted crossing and shuttle estimate and the
  robot state; hands the striker both less the body's planned move at the hit (a jump's rise, a
  step's lateral move, a lean's move still to come), so the striker's arm plan meets the
  shuttle from the moved body, and the time its legs are free for a jump; its leg offsets are
  added to the striker's desired state by ``legwork_desired`` (Adder); its support weights, CoM
  reference and the jump phase's momentum gains go to the balance controller.
- ``stance_drive`` (StanceDrive): between the balance controller's torques and the plant's
  actuation input; it replaces the leg torques in a jump's push and landing.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from pydrake.systems.primitives import Adder

from hb_drake.models.robot_table import NUM_JOINTS


@dataclass
class LegworkPorts:
    """The systems added and the ports the rest of the rally wires through them."""

    legwork: object
    drive: object
    crossing_for_striker: object  # OutputPort (5)
    estimate_for_striker: object  # OutputPort (7)
    adder: object

    def desired_state(self):
        return self.adder.get_output_port()


def add_legwork(builder, plant, robot, config, predicted_crossing, state_port,
                shuttle_estimate) -> LegworkPorts:  # fmt: skip
    """Add Legwork, the desired-state Adder and the StanceDrive; connect what does not depend on
    the striker or the balance controller (see :func:`connect_legwork`)."""
    from hb_drake.control.stance_drive import DriveGains
    from hb_drake.systems.legwork import Legwork
    from hb_drake.systems.stance_drive import StanceDrive

    c = config.legwork
    legwork = Legwork(plant, robot, config, enable_footwork=c.footwork_enabled,
                      enable_jump=c.jump_enabled, planted_height_m=c.planted_height_m,
                      enable_stance_return=c.stance_return_enabled,
                      enable_jump_gate=c.jump_gate_enabled, enable_lean=c.lean_enabled)
    legwork.set_name("legwork")
    builder.AddSystem(legwork)
    drive = StanceDrive(plant, robot, c.drive_rate_hz, c.planted_height_m,
                        DriveGains(**dataclasses.asdict(c.drive)))
    drive.set_name("stance_drive")
    builder.AddSystem(drive)
    adder = Adder(2, 2 * NUM_JOINTS)
    adder.set_name("legwork_desired")
    builder.AddSystem(adder)
    builder.Connect(predicted_crossing, legwork.GetInputPort("predicted_crossing"))
    builder.Connect(state_port, legwork.GetInputPort("robot_state"))
    builder.Connect(shuttle_estimate, legwork.GetInputPort("shuttle_estimate"))
    builder.Connect(state_port, drive.GetInputPort("robot_state"))
    builder.Connect(legwork.GetOutputPort("leg_offset"), adder.get_input_port(1))
    for name in ("jump_phase", "com_reference", "pelvis_pitch"):
        builder.Connect(legwork.GetOutputPort(name), drive.GetInputPort(name))
    return LegworkPorts(legwork, drive, legwork.GetOutputPort("crossing_for_striker"),
                        legwork.GetOutputPort("estimate_for_striker"), adder)


def connect_legwork(builder, ports: LegworkPorts, striker_desired, balance):
    """Sum the striker's desired state with the leg offsets, feed the balance controller the
    legs' support and CoM reference, and put the stance drive after it. Returns (the desired
    state for the plant and the balance controller, the actuation for the plant)."""
    builder.Connect(striker_desired, ports.adder.get_input_port(0))
    builder.Connect(ports.legwork.GetOutputPort("support"), balance.GetInputPort("support"))
    builder.Connect(ports.legwork.GetOutputPort("com_reference"),
                    balance.GetInputPort("com_reference"))  # fmt: skip
    builder.Connect(ports.legwork.GetOutputPort("momentum_gains"),
                    balance.GetInputPort("momentum_gains"))  # fmt: skip
    builder.Connect(balance.GetOutputPort("actuation"),
                    ports.drive.GetInputPort("balance_actuation"))  # fmt: skip
    return ports.desired_state(), ports.drive.GetOutputPort("actuation")
