"""ShuttleAerodynamics: the force against hand-computed drag, the flight of a plant's free body
against scipy's solve_ivp, the per-shuttle k input, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource
from scipy.integrate import solve_ivp

from hb_drake.physics.drag import drag_acceleration
from hb_drake.systems.shuttle_aerodynamics import ShuttleAerodynamics

MASS_KG = 0.005


def _force(system, ctx):
    (f,) = system.GetOutputPort("spatial_forces").Eval(ctx)
    return f


def test_force_is_hand_computed_drag_at_the_body_origin():
    aero = ShuttleAerodynamics(shuttle_body_index=2, mass_kg=MASS_KG, k_per_m=0.2)
    ctx = aero.CreateDefaultContext()
    vels = [SpatialVelocity(), SpatialVelocity(), SpatialVelocity(np.zeros(3), [3.0, 0.0, 4.0])]
    aero.GetInputPort("body_spatial_velocities").FixValue(ctx, AbstractValue.Make(vels))
    f = _force(aero, ctx)
    assert int(f.body_index) == 2
    np.testing.assert_allclose(f.p_BoBq_B, 0.0)
    # |v| = 5: F = -m k |v| v = -0.005 * 0.2 * 5 * (3, 0, 4)
    np.testing.assert_allclose(f.F_Bq_W.translational(), [-0.015, 0.0, -0.02], atol=1e-15)
    np.testing.assert_allclose(f.F_Bq_W.rotational(), 0.0)
    # The parameter is per context; the input port, when connected, overrides it.
    aero.set_drag_k(ctx, 0.3)
    np.testing.assert_allclose(_force(aero, ctx).F_Bq_W.translational(), [-0.0225, 0, -0.03])
    aero.GetInputPort("drag_k_per_m").FixValue(ctx, [0.1])
    assert aero.drag_k(ctx) == 0.1
    np.testing.assert_allclose(_force(aero, ctx).F_Bq_W.translational(), [-0.0075, 0, -0.01])


def test_bad_input_raises():
    with pytest.raises(ValueError, match="k >= 0"):
        ShuttleAerodynamics(0, MASS_KG, k_per_m=-0.1)
    aero = ShuttleAerodynamics(0, MASS_KG)
    ctx = aero.CreateDefaultContext()
    port = aero.GetInputPort("body_spatial_velocities")
    port.FixValue(ctx, AbstractValue.Make([SpatialVelocity(np.zeros(3), [np.nan, 0.0, 1.0])]))
    with pytest.raises(ValueError, match="non-finite shuttle velocity"):
        _force(aero, ctx)
    port.FixValue(ctx, AbstractValue.Make([SpatialVelocity(np.zeros(3), [1.0, 0.0, 1.0])]))
    with pytest.raises(ValueError, match="k >= 0"):
        aero.set_drag_k(ctx, -0.2)
    aero.GetInputPort("drag_k_per_m").FixValue(ctx, [-0.05])
    with pytest.raises(ValueError, match="input port drag_k_per_m"):
        _force(aero, ctx)


def _shuttle_diagram(time_step_s: float, k_per_m: float, k_from_port: bool):
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(time_step_s))
    body = plant.AddRigidBody("shuttle", SpatialInertia.SolidSphereWithMass(MASS_KG, 0.014))
    plant.Finalize()
    k_param = 0.0 if k_from_port else k_per_m
    aero = builder.AddSystem(ShuttleAerodynamics.from_plant(plant, body, k_per_m=k_param))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    aero.GetInputPort("body_spatial_velocities"))  # fmt: skip
    builder.Connect(aero.GetOutputPort("spatial_forces"),
                    plant.get_applied_spatial_force_input_port())  # fmt: skip
    if k_from_port:
        k_src = builder.AddSystem(ConstantVectorSource([k_per_m]))
        builder.Connect(k_src.get_output_port(), aero.GetInputPort("drag_k_per_m"))
    return builder.Build(), plant, body


def _reference(p0, v0, k, t_end):
    def f(_, y):
        return np.concatenate([y[3:], drag_acceleration(y[3:], k)])

    return solve_ivp(f, (0, t_end), np.concatenate([p0, v0]), rtol=1e-10, atol=1e-12).y[:, -1]


@pytest.mark.parametrize("k_per_m,k_from_port", [(0.15, False), (0.30, True)])
def test_plant_flight_matches_solve_ivp_to_1mm(k_per_m, k_from_port):
    """A continuous plant (error-controlled integrator) flying the shuttle with this system's
    force follows the drag ODE to 1 mm over 1.5 s: gravity from the plant, drag from us."""
    diagram, plant, body = _shuttle_diagram(0.0, k_per_m, k_from_port)
    sim = Simulator(diagram)
    sim.get_mutable_integrator().set_target_accuracy(1e-9)
    ctx = sim.get_mutable_context()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    p0, v0 = np.array([4.2, 0.4, 1.3]), np.array([-14.0, -0.6, 8.0])
    plant.SetFreeBodyPose(pc, body, RigidTransform(p0))
    plant.SetFreeBodySpatialVelocity(pc, body, SpatialVelocity(np.zeros(3), v0))
    sim.AdvanceTo(1.5)
    ref = _reference(p0, v0, k_per_m, 1.5)
    p = plant.EvalBodyPoseInWorld(pc, body).translation()
    assert np.linalg.norm(p - ref[:3]) < 1e-3
    no_drag = p0 + 1.5 * v0 + 0.5 * np.array([0, 0, -9.81]) * 1.5**2
    assert np.linalg.norm(p - no_drag) > 1.0  # the drag acted (metres over 1.5 s)


def _discrete_flight_error_m(time_step_s):
    diagram, plant, body = _shuttle_diagram(time_step_s, 0.225, False)
    sim = Simulator(diagram)
    pc = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    p0, v0 = np.array([4.2, 0.4, 1.3]), np.array([-14.0, -0.6, 8.0])
    plant.SetFreeBodyPose(pc, body, RigidTransform(p0))
    plant.SetFreeBodySpatialVelocity(pc, body, SpatialVelocity(np.zeros(3), v0))
    sim.AdvanceTo(1.5)
    ref = _reference(p0, v0, 0.225, 1.5)
    return float(np.linalg.norm(plant.EvalBodyPoseInWorld(pc, body).translation() - ref[:3]))


def test_discrete_plant_flight_error_is_first_order_in_the_step():
    """At the rally's 1 kHz discrete step the plant's first-order time stepping (not the force)
    limits accuracy: the error halves with the step, and stays a few cm over 1.5 s at 1 kHz."""
    e1, e2 = _discrete_flight_error_m(1e-3), _discrete_flight_error_m(5e-4)
    assert 1.7 < e1 / e2 < 2.3
    assert e1 < 0.03
