"""The impact gate: RacketImpact's armed force applied on exactly its plant step, in C++."""

from __future__ import annotations


def make_impact_gate(plant, shuttle_body, *, name: str = "impact_gate"):
    """C++ system (``SymbolicVectorSystem``) turning RacketImpact's ``armed_force``
    [t_on_s, F_W (3)] into the plant's generalized force: F_W on the shuttle's linear-velocity
    entries during the plant step that starts at t_on, zero at every other step (so a force
    armed for one step of a W-step window acts on that step only, evaluated in C++ each step).

    Why the generalized-force port: see ``ShuttleAerodynamics`` (a quaternion floating joint's
    generalized forces on its linear entries are the world-frame force at the body origin).
    """
    from pydrake.symbolic import Expression, Variable, if_then_else, logical_and
    from pydrake.systems.primitives import SymbolicVectorSystem

    h = float(plant.time_step())
    t = Variable("t_s")
    u = [Variable(n) for n in ("t_on_s", "fx_N", "fy_N", "fz_N")]
    on = logical_and(t > u[0] - 0.5 * h, t < u[0] + 0.5 * h)
    out = [Expression(0.0)] * plant.num_velocities()
    start = int(shuttle_body.floating_velocities_start_in_v()) + 3
    for i in range(3):
        out[start + i] = if_then_else(on, u[1 + i], 0.0)
    gate = SymbolicVectorSystem(time=t, input=u, output=out)
    gate.set_name(name)
    return gate
