"""ShuttleAerodynamics: quadratic drag on the shuttle free body, evaluated in C++.

The force law is ``hb_drake.physics.drag`` (v' = g - k|v|v): the plant applies gravity, this
system adds only the aerodynamic force F = -m k |v| v at the shuttle's centre (no torque: the
shuttle is a sphere in the model), as the plant's *generalized* force on the shuttle's floating
joint. Frames: world W = court frame C. The discrete plant samples it from the step-start state
and integrates semi-implicit Euler: the step law of ``hb_drake.physics.flight``.

Why a symbolic expression and not a Python LeafSystem: the plant samples this force at every
1 kHz step, and a Python output-port callback costs ~40-60 us a call (measured:
``benchmarks.rally_rtf``), a fifth of the plant's own step. Drake's ``SymbolicVectorSystem``
evaluates the same law in C++ (~9 us a step, no Python at all), so the drag is written once, as
an expression, and never re-implemented: ``tests`` check it against ``drag_force_N``.

Why the generalized-force port: a quaternion floating joint's generalized velocities are
[w_WB, v_WB] in W and its generalized forces the dual [torque, force] at the body origin in W,
so the drag on the shuttle's translational entries is exactly the spatial force
``ExternallyAppliedSpatialForce`` would apply, with a plain vector instead of a list of
Python-built force objects.
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, Variable, sqrt
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, Multiplexer, SymbolicVectorSystem

from hb_drake.systems.robot_state_layout import free_body_state_indices


def make_shuttle_aerodynamics(plant, shuttle_body, *, name: str = "shuttle_aerodynamics"):
    """The drag system for ``shuttle_body`` of the finalized ``plant``: a Diagram of C++ leaves.

    Input ports:
        instance_state: ``plant.get_state_output_port(shuttle_body.model_instance())``
            (``[q_i, v_i]``; v_WS is read from it).
        drag_k_per_m (1): the current shuttle's k (1/m): wire ServeMachine's ``drag_k_per_m``
            output (or a ``ConstantVectorSource``), so each serve flies with its own k.

    Output ports:
        generalized_force (plant.num_velocities()): -m k |v_WS| v_WS on the shuttle's linear
            velocity entries, zero elsewhere (N). Sum it with other generalized forces
            (``Adder``) into ``plant.get_applied_generalized_force_input_port()``.

    Bad input is never a silent wrong force: a non-finite velocity or a k < 0 raises ValueError
    ("sqrt(...) : numerical argument out of domain") when the force is evaluated.
    """
    if not plant.is_finalized():
        raise ValueError("make_shuttle_aerodynamics: finalize the plant first")
    if plant.time_step() <= 0.0:
        # Drake's stateless SymbolicVectorSystem asserts when a continuous integrator asks it
        # for time derivatives; the project's plants are all discrete (1 kHz).
        raise ValueError("make_shuttle_aerodynamics: the plant must be discrete")
    mass_kg = float(shuttle_body.default_mass())
    if not (np.isfinite(mass_kg) and mass_kg > 0.0):
        raise ValueError(f"shuttle mass must be > 0, got {mass_kg}")
    inst = shuttle_body.model_instance()
    nx = plant.num_multibody_states(inst)
    nv = plant.num_velocities()
    _, v_local = free_body_state_indices(plant, shuttle_body)
    v_full = shuttle_body.floating_velocities_start_in_v() + 3 + np.arange(3)

    builder = DiagramBuilder()
    pick = np.zeros((3, nx))
    pick[np.arange(3), v_local] = 1.0
    select = builder.AddNamedSystem("select_v_WS", MatrixGain(pick))
    mux = builder.AddNamedSystem("v_WS_and_k", Multiplexer([3, 1]))
    u = [Variable(n) for n in ("vx_mps", "vy_mps", "vz_mps", "k_per_m")]
    v, k = np.array(u[:3]), u[3]
    speed = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    # k as sqrt(k)^2: the same value for k >= 0, and a k < 0 (no physical shuttle speeds up
    # in still air) raises "sqrt(k) : numerical argument out of domain" instead of flying.
    gain = -mass_kg * sqrt(k) ** 2 * speed
    out = [Expression(0.0)] * nv
    for i in range(3):
        out[v_full[i]] = gain * v[i]
    drag = builder.AddNamedSystem("quadratic_drag",
                                  SymbolicVectorSystem(input=u, output=out))  # fmt: skip
    builder.Connect(select.get_output_port(), mux.get_input_port(0))
    builder.Connect(mux.get_output_port(), drag.get_input_port())
    builder.ExportInput(select.get_input_port(), "instance_state")
    builder.ExportInput(mux.get_input_port(1), "drag_k_per_m")
    builder.ExportOutput(drag.get_output_port(), "generalized_force")
    diagram = builder.Build()
    diagram.set_name(name)
    return diagram
