"""RacketImpact: unit tests on a fixed context and a small diagram (plant + impact + drag)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource

from hb_drake.models import robot_table
from hb_drake.models.drake_plant import add_g1_racket, set_home_state
from hb_drake.physics.drag import drag_force_N
from hb_drake.models.string_bed import default_string_bed_params
from hb_drake.physics.impact import impact_velocity
from hb_drake.systems.impact_gate import make_impact_gate
from hb_drake.systems.racket_impact import (
    RACKET_HIT_FIELDS, RacketHit, RacketImpact,
)  # fmt: skip
from hb_drake.systems.shuttle_aerodynamics import make_shuttle_aerodynamics

K_DRAG = 0.2


def _plant(builder, approximation="sap", sampled=True):
    config = MultibodyPlantConfig(time_step=1e-3, use_sampled_output_ports=sampled,
                                  discrete_contact_approximation=approximation)  # fmt: skip
    plant, sg = AddMultibodyPlant(config, builder)
    handles = add_g1_racket(plant, sg)
    plant.Finalize()
    return plant, handles


@pytest.fixture(scope="module", params=[("lagged", 1), ("sap", 1), ("sap", 5)],
                ids=["lagged-1-step", "sap-1-step", "sap-5-step-window"])
def rig(request):
    """The diagram with the default (lagged) and the SAP contact approximation, predicting one
    step or a 5-step window at a time: the step after the hit must end at v_out in each (the
    window's shuttle follows the plant's own step law, and a static racket is extrapolated
    exactly). The impact's k is its parameter (0 unless ``set_drag_k``), so a test can leave the
    drag uncompensated."""
    builder = DiagramBuilder()
    approximation, window = request.param
    plant, handles = _plant(builder, approximation)
    impact = builder.AddSystem(RacketImpact(plant, handles, check_period_s=window * 1e-3))
    gate = builder.AddSystem(make_impact_gate(plant, handles.shuttle))
    aero = builder.AddSystem(make_shuttle_aerodynamics(plant, handles.shuttle))
    k = builder.AddSystem(ConstantVectorSource([K_DRAG]))
    forces = builder.AddSystem(Adder(2, plant.num_velocities()))
    state = plant.get_state_output_port(handles.model_instance)
    builder.Connect(state, impact.GetInputPort("instance_state"))
    builder.Connect(plant.get_body_spatial_accelerations_output_port(),
                    impact.GetInputPort("body_spatial_accelerations"))  # fmt: skip
    builder.Connect(state, aero.GetInputPort("instance_state"))
    builder.Connect(k.get_output_port(), aero.GetInputPort("drag_k_per_m"))
    builder.Connect(impact.GetOutputPort("armed_force"), gate.get_input_port())
    builder.Connect(gate.get_output_port(), forces.get_input_port(0))
    builder.Connect(aero.GetOutputPort("generalized_force"), forces.get_input_port(1))
    builder.Connect(forces.get_output_port(), plant.get_applied_generalized_force_input_port())
    diagram = builder.Build()
    return plant, handles, impact, diagram


def test_unsampled_plant_and_bad_window_are_refused():
    """The update reads the state the plant's step just produced, which only a plant with
    sampled output ports (it steps in an unrestricted update) offers; the window is whole
    steps."""
    plant, handles = _plant(DiagramBuilder(), sampled=False)
    with pytest.raises(ValueError, match="sampled output ports"):
        RacketImpact(plant, handles)
    plant, handles = _plant(DiagramBuilder())
    for bad in (0.0025, 5e-4):
        with pytest.raises(ValueError, match="whole number"):
            RacketImpact(plant, handles, check_period_s=bad)


def _place_shuttle(plant, pc, handles, offset_R, v_R, v_extra_W=np.zeros(3)):
    """Shuttle at racket-frame offset with racket-frame velocity (robot at home)."""
    set_home_state(plant, pc, handles, base_xy_m=(-2.5, 0.0))
    X_WR = plant.EvalBodyPoseInWorld(pc, handles.racket)
    R = X_WR.rotation().matrix()
    p = X_WR.translation() + R @ np.asarray(offset_R)
    plant.SetFreeBodyPose(pc, handles.shuttle, RigidTransform(p))
    plant.SetFreeBodySpatialVelocity(
        pc, handles.shuttle, SpatialVelocity(np.zeros(3), R @ np.asarray(v_R) + v_extra_W))
    return R


def _start(rig):
    plant, handles, impact, diagram = rig
    ctx = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    table = robot_table()
    plant.get_desired_state_input_port(handles.model_instance).FixValue(
        pc, np.concatenate([table.home_q_rad(), np.zeros(29)]))
    plant.get_actuation_input_port(handles.model_instance).FixValue(pc, np.zeros(29))
    return ctx, pc


def _update(system, context):
    """Run the system's 1 kHz discrete update once on its own context (the same handler is
    declared as a forced event)."""
    xd = context.get_discrete_state().Clone()
    system.CalcForcedDiscreteVariableUpdate(context, xd)
    context.SetDiscreteState(xd)


def _shuttle_force(plant, handles, impact, context, t_on=None):
    """The force (N, W) the impact armed (and the step start it is armed for, checked)."""
    armed = impact.GetOutputPort("armed_force").Eval(context)
    if t_on is not None:
        assert armed[0] == pytest.approx(t_on, abs=1e-12)
    return armed[1:4]


def test_gate_applies_the_armed_force_on_its_step_only():
    plant, handles = _plant(DiagramBuilder())
    gate = make_impact_gate(plant, handles.shuttle)
    ctx = gate.CreateDefaultContext()
    gate.get_input_port().FixValue(ctx, [0.012, 1.0, -2.0, 3.0])
    i = handles.shuttle.floating_velocities_start_in_v()
    for t, on in ((0.011, False), (0.0115, False), (0.012, True), (0.0124, True),
                  (0.013, False)):  # fmt: skip
        ctx.SetTime(t)
        f = gate.get_output_port().Eval(ctx)
        assert f.shape == (plant.num_velocities(),)
        np.testing.assert_array_equal(f[i + 3:i + 6], [1.0, -2.0, 3.0] if on else [0.0] * 3)
        assert np.all(np.delete(f, np.arange(i + 3, i + 6)) == 0.0)


def test_ports_and_layout(rig):
    plant, _, impact, _ = rig
    assert impact.GetOutputPort("hit").size() == len(RACKET_HIT_FIELDS) == 19
    assert impact.GetOutputPort("armed_force").size() == 4
    assert [impact.get_input_port(i).get_name() for i in range(impact.num_input_ports())] == [
        "instance_state", "body_spatial_accelerations", "drag_k_per_m"]
    assert impact.params == default_string_bed_params()


def test_fixed_inputs_force_and_hit_record(rig):
    """FixValue the state input on the system's own context; run updates; Eval the outputs.
    The input is the state at the start of the next step (t + dt, see the module docstring):
    an update at t = 0 arms the force for [dt, 2 dt]; the next update publishes the record."""
    plant, handles, impact, diagram = rig
    ctx, pc = _start(rig)
    R = _place_shuttle(plant, pc, handles, [0.0, 0.0, 0.025], [0.0, 0.0, -10.0])
    sc = impact.CreateDefaultContext()
    port = impact.GetInputPort("instance_state")
    port.FixValue(sc, plant.GetPositionsAndVelocities(pc, handles.model_instance))
    np.testing.assert_array_equal(impact.GetOutputPort("armed_force").Eval(sc), [-1, 0, 0, 0])
    _update(impact, sc)
    m = handles.shuttle.default_mass()
    v_in = R @ np.array([0.0, 0.0, -10.0])
    v_racket = plant.EvalBodySpatialVelocityInWorld(pc, handles.racket).translational()
    assert np.linalg.norm(v_racket) < 1e-9  # robot at rest
    v_out = R @ np.array([0.0, 0.0, 5.0])  # e = 0.5 on a static face, hand-computed
    f_expected = m * ((v_out - v_in) / 1e-3 - np.array([0.0, 0.0, -9.81]))
    np.testing.assert_allclose(_shuttle_force(plant, handles, impact, sc, t_on=1e-3), f_expected,
                               atol=1e-9)  # fmt: skip
    assert RacketHit(impact.GetOutputPort("hit").Eval(sc)).count == 0  # the step has not run
    # The drag k from the optional input port: the force also cancels the step's drag.
    impact.GetInputPort("drag_k_per_m").FixValue(sc, [K_DRAG])
    _update(impact, sc)  # publishes the first hit, arms a second (the inputs did not move)
    f_drag = _shuttle_force(plant, handles, impact, sc)
    np.testing.assert_allclose(f_drag - f_expected, -drag_force_N(v_in, K_DRAG, m), atol=1e-9)
    hit = RacketHit(impact.GetOutputPort("hit").Eval(sc))
    assert hit.count == 1 and hit.active == 1 and hit.side == 1
    np.testing.assert_allclose([hit.v_out_W_x, hit.v_out_W_y, hit.v_out_W_z], v_out, atol=1e-12)
    slab = 0.0075 + 0.014
    assert hit.t_s == pytest.approx(1e-3 + (0.025 - slab) / 10.0, rel=1e-9)
    # A receding shuttle: no force; the second hit is published, then "active" clears.
    plant.SetFreeBodySpatialVelocity(pc, handles.shuttle, SpatialVelocity(np.zeros(3), -v_in))
    port.FixValue(sc, plant.GetPositionsAndVelocities(pc, handles.model_instance))
    _update(impact, sc)
    assert np.all(_shuttle_force(plant, handles, impact, sc) == 0.0)
    hit = RacketHit(impact.GetOutputPort("hit").Eval(sc))
    assert hit.count == 2 and hit.active == 1
    _update(impact, sc)
    hit = RacketHit(impact.GetOutputPort("hit").Eval(sc))
    assert hit.count == 2 and hit.active == 0


def test_diagram_shuttle_leaves_static_racket_with_predicted_velocity(rig):
    _static_racket_hit(rig, compensate_drag=True)


def test_uncompensated_step_keeps_the_drag_of_the_hit_step(rig):
    """With the impact's k left at 0 the hit step also gets the drag k |v| v dt (one-step
    checks only: a window also flies the shuttle with the impact's k, so there it must be the
    drag's)."""
    if rig[2]._window == 1:
        _static_racket_hit(rig, compensate_drag=False)
    else:
        with pytest.raises(AssertionError):  # a window with the wrong k mis-predicts the hit
            _static_racket_hit(rig, compensate_drag=False)


def _static_racket_hit(rig, compensate_drag: bool):
    plant, handles, impact, diagram = rig
    ctx, pc = _start(rig)
    # 60 mm in front of the forehand face, 3 cm off centre, 14 m/s in at 35 deg incidence.
    v_R = 14.0 * np.array([np.sin(np.radians(35)), 0.0, -np.cos(np.radians(35))])
    R = _place_shuttle(plant, pc, handles, [0.03, -0.02, 0.06], v_R)
    if compensate_drag:
        impact.set_drag_k(impact.GetMyMutableContextFromRoot(ctx), K_DRAG)
    sim = Simulator(diagram, ctx)
    v_prev = None
    velocities = [plant.EvalBodySpatialVelocityInWorld(pc, handles.shuttle).translational()]
    for step in range(1, 16):
        sim.AdvanceTo(step * 1e-3)
        velocities.append(plant.EvalBodySpatialVelocityInWorld(pc, handles.shuttle).translational())
        hit = RacketHit(impact.GetOutputPort("hit").Eval(impact.GetMyContextFromRoot(ctx)))
        if hit.count == 1 and v_prev is None:
            # The hit's step [t_m-1, t_m] has run, and it is published within one window.
            m = int(np.ceil(hit.t_s / 1e-3 - 1e-9))
            assert m <= step < m + impact._window
            v_before, v_after = velocities[m - 1], velocities[m]
            v_prev = v_before
            v_out = np.array([hit.v_out_W_x, hit.v_out_W_y, hit.v_out_W_z])
            # The model's answer from the pre-step state: the face is nearly static (the robot
            # settles on its soles), its normal within 1 deg of the initial one.
            n = np.array([hit.n_W_x, hit.n_W_y, hit.n_W_z])
            v_C = np.array([hit.v_C_W_x, hit.v_C_W_y, hit.v_C_W_z])
            assert np.linalg.norm(v_C) < 0.1 and n @ R[:, 2] > np.cos(np.radians(1.0))
            np.testing.assert_allclose(v_out, impact_velocity(v_before, v_C, n, impact.params),
                                       atol=1e-9)  # fmt: skip
            err = np.linalg.norm(v_after - v_out)
            if compensate_drag:
                assert err < 1e-9  # the SAP/lagged step with the applied force is exact
            else:
                # Uncompensated: the drag of the step, k |v| v dt, is what remains.
                assert err == pytest.approx(K_DRAG * np.linalg.norm(v_before) ** 2 * 1e-3,
                                            rel=1e-6)  # fmt: skip
    assert v_prev is not None, "the shuttle was never hit"
    hit = RacketHit(impact.GetOutputPort("hit").Eval(impact.GetMyContextFromRoot(ctx)))
    assert hit.count == 1  # no second hit: the shuttle separates, no riding on the face
    X_WR = plant.EvalBodyPoseInWorld(pc, handles.racket)
    p_S = plant.EvalBodyPoseInWorld(pc, handles.shuttle).translation()
    assert (X_WR.rotation().matrix().T @ (p_S - X_WR.translation()))[2] > 0.03


def test_fast_shuttle_from_afar_is_not_rejected_early(rig):
    """The distance early-outs must not drop a hit: 250 m/s, 0.2 m in front of the face, is
    hit within the 1 ms step (the swept test cannot tunnel)."""
    plant, handles, impact, _ = rig
    ctx, pc = _start(rig)
    sc = impact.CreateDefaultContext()
    port = impact.GetInputPort("instance_state")
    _place_shuttle(plant, pc, handles, [0.0, 0.03, 0.2], [0.0, 0.0, -250.0])
    port.FixValue(sc, plant.GetPositionsAndVelocities(pc, handles.model_instance))
    assert impact.next_step_hit(sc)[1].hit
    _place_shuttle(plant, pc, handles, [0.0, 0.03, 0.3], [0.0, 0.0, -250.0])  # 2 steps away
    port.FixValue(sc, plant.GetPositionsAndVelocities(pc, handles.model_instance))
    hit = impact.next_step_hit(sc)[1]
    # 0.3 m is two steps away: beyond a one-step check, inside a 5-step window.
    assert hit.hit == (impact._window >= 2)


def test_window_extrapolates_the_racket_with_its_acceleration():
    """A 5-step window on fixed inputs: a static racket accelerating at 1000 m/s^2 along its
    forehand normal toward a shuttle at rest 6 mm past the slab reaches it in sub-step 3
    (the face travels a tau^2 / 2: 4.5 mm at 3 ms, 8 mm at 4 ms) with the string bed moving at
    a * 3 ms = 3 m/s; without the acceleration input the racket stays put and nothing is hit."""
    from pydrake.common.value import AbstractValue
    from pydrake.multibody.math import SpatialAcceleration

    plant, handles = _plant(DiagramBuilder())
    impact = RacketImpact(plant, handles, check_period_s=5e-3)
    pc = plant.CreateDefaultContext()
    slab = impact.params.net_half_thickness_m + impact.params.shuttle_radius_m
    R = _place_shuttle(plant, pc, handles, [0.01, 0.0, slab + 0.006], [0.0, 0.0, 0.0])
    sc = impact.CreateDefaultContext()
    impact.GetInputPort("instance_state").FixValue(
        sc, plant.GetPositionsAndVelocities(pc, handles.model_instance))
    assert impact.next_step_hit(sc)[0] is None
    acc = [SpatialAcceleration() for _ in range(plant.num_bodies())]
    acc[int(handles.racket.index())] = SpatialAcceleration(np.zeros(3), 1000.0 * R[:, 2])
    impact.GetInputPort("body_spatial_accelerations").FixValue(sc, AbstractValue.Make(acc))
    j, hit = impact.next_step_hit(sc)
    assert j == 3 and hit.side == 1
    np.testing.assert_allclose(hit.v_C_W_mps, 3.0 * R[:, 2], atol=1e-9)
