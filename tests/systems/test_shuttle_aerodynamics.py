"""ShuttleAerodynamics: the force against hand-computed drag, the flight of a plant's free body
against scipy's solve_ivp, the per-shuttle k input, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource
from scipy.integrate import solve_ivp

from hb_drake.physics.drag import drag_acceleration, drag_force_N
from hb_drake.systems.shuttle_aerodynamics import make_shuttle_aerodynamics

MASS_KG = 0.005


def _lone_shuttle(time_step_s: float = 1e-3, extra_body: bool = True):
    """A plant with a free sphere (and another free body first, so the shuttle's entries are
    not at the start of v)."""
    plant = MultibodyPlant(time_step_s)
    if extra_body:
        plant.AddRigidBody("other", SpatialInertia.SolidSphereWithMass(1.0, 0.1))
    body = plant.AddRigidBody("shuttle", SpatialInertia.SolidSphereWithMass(MASS_KG, 0.014))
    plant.Finalize()
    return plant, body


def _state(plant, body, v_W):
    ctx = plant.CreateDefaultContext()
    plant.SetFreeBodySpatialVelocity(ctx, body, SpatialVelocity(np.zeros(3), np.asarray(v_W)))
    return plant.GetPositionsAndVelocities(ctx, body.model_instance())


def _force(aero, ctx):
    return aero.GetOutputPort("generalized_force").Eval(ctx)


def test_force_is_hand_computed_drag_on_the_shuttle_entries():
    plant, body = _lone_shuttle()
    aero = make_shuttle_aerodynamics(plant, body)
    assert aero.get_name() == "shuttle_aerodynamics"
    ctx = aero.CreateDefaultContext()
    aero.GetInputPort("instance_state").FixValue(ctx, _state(plant, body, [3.0, 0.0, 4.0]))
    aero.GetInputPort("drag_k_per_m").FixValue(ctx, [0.2])
    f = _force(aero, ctx)
    assert f.shape == (plant.num_velocities(),)
    i = body.floating_velocities_start_in_v()
    assert i == 6  # after the other body's 6 velocities
    # |v| = 5: F = -m k |v| v = -0.005 * 0.2 * 5 * (3, 0, 4), on the linear entries only.
    np.testing.assert_allclose(f[i + 3:i + 6], [-0.015, 0.0, -0.02], atol=1e-15)
    assert np.all(np.delete(f, np.arange(i + 3, i + 6)) == 0.0)
    # The k input follows the serve; the shared drag model agrees to rounding.
    rng = np.random.default_rng(0)
    for _ in range(20):
        v, k = rng.normal(0.0, 10.0, 3), rng.uniform(0.0, 0.4)
        aero.GetInputPort("instance_state").FixValue(ctx, _state(plant, body, v))
        aero.GetInputPort("drag_k_per_m").FixValue(ctx, [k])
        np.testing.assert_allclose(_force(aero, ctx)[i + 3:i + 6], drag_force_N(v, k, MASS_KG),
                                   rtol=1e-12, atol=1e-18)  # fmt: skip


def test_bad_input_raises():
    plant, body = _lone_shuttle()
    aero = make_shuttle_aerodynamics(plant, body)
    ctx = aero.CreateDefaultContext()
    aero.GetInputPort("instance_state").FixValue(ctx, _state(plant, body, [1.0, 0.0, 1.0]))
    aero.GetInputPort("drag_k_per_m").FixValue(ctx, [-0.05])
    with pytest.raises(ValueError, match="sqrt"):
        _force(aero, ctx)
    # A non-finite velocity raises on the plant's step (sqrt of a NaN |v|^2).
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(1e-3))
    body = plant.AddRigidBody("shuttle", SpatialInertia.SolidSphereWithMass(MASS_KG, 0.014))
    plant.Finalize()
    aero = builder.AddSystem(make_shuttle_aerodynamics(plant, body))
    k = builder.AddSystem(ConstantVectorSource([0.2]))
    builder.Connect(plant.get_state_output_port(body.model_instance()),
                    aero.GetInputPort("instance_state"))  # fmt: skip
    builder.Connect(k.get_output_port(), aero.GetInputPort("drag_k_per_m"))
    builder.Connect(aero.GetOutputPort("generalized_force"),
                    plant.get_applied_generalized_force_input_port())  # fmt: skip
    sim = Simulator(builder.Build())
    pc = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    plant.SetFreeBodySpatialVelocity(pc, body, SpatialVelocity(np.zeros(3), [np.nan, 0.0, 1.0]))
    with pytest.raises(ValueError, match="sqrt.*nan"):
        sim.AdvanceTo(0.01)
    with pytest.raises(ValueError, match="finalize"):
        make_shuttle_aerodynamics(MultibodyPlant(1e-3), body)
    continuous, body = _lone_shuttle(time_step_s=0.0)
    with pytest.raises(ValueError, match="discrete"):
        make_shuttle_aerodynamics(continuous, body)


def _shuttle_diagram(time_step_s: float, k_per_m: float):
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(time_step_s))
    body = plant.AddRigidBody("shuttle", SpatialInertia.SolidSphereWithMass(MASS_KG, 0.014))
    plant.Finalize()
    aero = builder.AddSystem(make_shuttle_aerodynamics(plant, body))
    builder.Connect(plant.get_state_output_port(body.model_instance()),
                    aero.GetInputPort("instance_state"))  # fmt: skip
    builder.Connect(aero.GetOutputPort("generalized_force"),
                    plant.get_applied_generalized_force_input_port())  # fmt: skip
    k_src = builder.AddSystem(ConstantVectorSource([k_per_m]))
    builder.Connect(k_src.get_output_port(), aero.GetInputPort("drag_k_per_m"))
    return builder.Build(), plant, body


def _reference(p0, v0, k, t_end):
    def f(_, y):
        return np.concatenate([y[3:], drag_acceleration(y[3:], k)])

    return solve_ivp(f, (0, t_end), np.concatenate([p0, v0]), rtol=1e-10, atol=1e-12).y[:, -1]


def _discrete_flight(time_step_s, k_per_m):
    diagram, plant, body = _shuttle_diagram(time_step_s, k_per_m)
    sim = Simulator(diagram)
    pc = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    p0, v0 = np.array([4.2, 0.4, 1.3]), np.array([-14.0, -0.6, 8.0])
    plant.SetFreeBodyPose(pc, body, RigidTransform(p0))
    plant.SetFreeBodySpatialVelocity(pc, body, SpatialVelocity(np.zeros(3), v0))
    sim.AdvanceTo(1.5)
    return plant.EvalBodyPoseInWorld(pc, body).translation(), p0, v0


@pytest.mark.parametrize("k_per_m", [0.15, 0.30])
def test_plant_flight_matches_solve_ivp_to_1mm(k_per_m):
    """The plant flying the shuttle with this system's force follows the drag ODE: its
    first-order time stepping cancels in the Richardson extrapolation 2 x(h/2) - x(h) of two
    discrete runs, which must land within 1 mm of solve_ivp over 1.5 s (gravity from the
    plant, drag from us). (A continuous plant cannot be used: Drake's stateless
    SymbolicVectorSystem asserts when a continuous integrator asks it for derivatives.)"""
    p_h, p0, v0 = _discrete_flight(1e-3, k_per_m)
    p_h2, _, _ = _discrete_flight(5e-4, k_per_m)
    ref = _reference(p0, v0, k_per_m, 1.5)
    assert np.linalg.norm(2.0 * p_h2 - p_h - ref[:3]) < 1e-3
    no_drag = p0 + 1.5 * v0 + 0.5 * np.array([0, 0, -9.81]) * 1.5**2
    assert np.linalg.norm(p_h - no_drag) > 1.0  # the drag acted (metres over 1.5 s)


def _discrete_flight_error_m(time_step_s):
    p, p0, v0 = _discrete_flight(time_step_s, 0.225)
    return float(np.linalg.norm(p - _reference(p0, v0, 0.225, 1.5)[:3]))


def test_discrete_plant_flight_error_is_first_order_in_the_step():
    """At the rally's 1 kHz discrete step the plant's first-order time stepping (not the force)
    limits accuracy: the error halves with the step, and stays a few cm over 1.5 s at 1 kHz."""
    e1, e2 = _discrete_flight_error_m(1e-3), _discrete_flight_error_m(5e-4)
    assert 1.7 < e1 / e2 < 2.3
    assert e1 < 0.03
