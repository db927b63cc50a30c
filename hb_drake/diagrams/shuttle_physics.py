"""The shuttle's forces in a Drake diagram: drag + string-bed impact -> the plant.

One wiring shared by the rally runtime and the parity rig, so both fly the same shuttle.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.primitives import Adder

from hb_drake.systems.impact_gate import make_impact_gate
from hb_drake.systems.racket_impact import RacketImpact
from hb_drake.systems.shuttle_aerodynamics import make_shuttle_aerodynamics


@dataclass
class ShuttlePhysics:
    """The systems :func:`add_shuttle_physics` added."""

    aerodynamics: object  # the ShuttleAerodynamics diagram (C++ leaves)
    impact: RacketImpact
    impact_gate: object  # C++: the armed impact force on its one step
    forces: Adder  # drag + impact -> plant.get_applied_generalized_force_input_port()


def add_shuttle_physics(builder, plant, handles, k_port, *, params=None, config=None,
                        check_period_s: float | None = None) -> ShuttlePhysics:  # fmt: skip
    """Add ``shuttle_aerodynamics``, ``racket_impact`` (+ its C++ ``impact_gate``) and
    ``shuttle_forces`` (their sum) and connect them to the finalized, discrete ``plant``
    (sampled output ports).

    Args:
        builder: the DiagramBuilder holding ``plant``.
        handles: ``G1PlantHandles`` (``.shuttle``, ``.racket``, ``.model_instance``).
        k_port: an output port carrying the current shuttle's drag k (1/m), e.g. ServeMachine's
            ``drag_k_per_m`` or a ``ConstantVectorSource``; the drag uses it, and the impact
            uses it to cancel the drag of the hit step exactly.
        params, config: the string-bed parameters (``default_string_bed_params(config)`` when
            None).
        check_period_s: RacketImpact's prediction window (a whole number of plant steps; one
            step, the exact per-step check, when None).

    The plant's applied generalized-force input is taken; its applied spatial-force input stays
    free for other forces (pushes).
    """
    aero = builder.AddNamedSystem("shuttle_aerodynamics",
                                  make_shuttle_aerodynamics(plant, handles.shuttle))  # fmt: skip
    impact = builder.AddNamedSystem("racket_impact", RacketImpact(
        plant, handles, params, config, check_period_s=check_period_s))  # fmt: skip
    gate = builder.AddSystem(make_impact_gate(plant, handles.shuttle))
    forces = builder.AddNamedSystem("shuttle_forces", Adder(2, plant.num_velocities()))
    builder.Connect(plant.get_state_output_port(handles.shuttle.model_instance()),
                    aero.GetInputPort("instance_state"))  # fmt: skip
    state = plant.get_state_output_port(handles.model_instance)
    builder.Connect(k_port, aero.GetInputPort("drag_k_per_m"))
    builder.Connect(state, impact.GetInputPort("instance_state"))
    builder.Connect(k_port, impact.GetInputPort("drag_k_per_m"))
    builder.Connect(plant.get_body_spatial_accelerations_output_port(),
                    impact.GetInputPort("body_spatial_accelerations"))  # fmt: skip
    builder.Connect(aero.GetOutputPort("generalized_force"), forces.get_input_port(0))
    builder.Connect(impact.GetOutputPort("armed_force"), gate.get_input_port())
    builder.Connect(gate.get_output_port(), forces.get_input_port(1))
    builder.Connect(forces.get_output_port(), plant.get_applied_generalized_force_input_port())
    return ShuttlePhysics(aero, impact, gate, forces)
