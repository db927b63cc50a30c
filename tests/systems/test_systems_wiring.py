"""All four systems wired to the G1 plant (with RacketImpact) the way the rally diagram does,
following ServeMachine's launch pattern: ports connect (types match the plant's), a serve flies
with its own k, the estimator tracks the plant's shuttle and predicts its crossing."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.config import load_config


def test_wired_diagram_serves_flies_and_tracks():
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.diagrams.shuttle_physics import add_shuttle_physics
    from hb_drake.models.drake_plant import add_g1_racket, set_home_state
    from hb_drake.systems.mocap_estimator import MocapEstimator
    from hb_drake.systems.rally_referee import RallyReferee
    from hb_drake.systems.serve_machine import ServeMachine, launch_shuttle

    cfg = load_config(overrides={"serve": {"interval_range_s": [0.2, 0.2]}})
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    handles = add_g1_racket(plant, sg)
    plant.Finalize()
    machine = builder.AddSystem(ServeMachine(cfg))
    # Drag (with the serve's k) and impact -> the plant's generalized force.
    impact = add_shuttle_physics(builder, plant, handles, machine.GetOutputPort("drag_k_per_m"),
                                 config=cfg).impact  # fmt: skip
    # Default plant_time_step_s: the config's physics step, which is this plant's.
    est = builder.AddSystem(MocapEstimator(cfg, handles.shuttle.index(), handles.pelvis.index()))
    ref = builder.AddSystem(RallyReferee(
        plant, handles, cfg.court, cfg.shuttle.contact_radius_m,
        pelvis_min_height_m=cfg.robot.fall_pelvis_height_m))  # fmt: skip
    poses = plant.get_body_poses_output_port()
    builder.Connect(poses, ref.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    ref.GetInputPort("body_spatial_velocities"))  # fmt: skip
    builder.Connect(poses, est.GetInputPort("body_poses"))
    builder.Connect(plant.get_contact_results_output_port(), ref.GetInputPort("contact_results"))
    builder.Connect(machine.GetOutputPort("serve_record"), ref.GetInputPort("serve_record"))
    builder.Connect(impact.GetOutputPort("hit"), ref.GetInputPort("racket_hit"))
    diagram = builder.Build()

    sim = Simulator(diagram)
    root = sim.get_mutable_context()
    pc = plant.GetMyMutableContextFromRoot(root)
    mc = machine.GetMyContextFromRoot(root)
    set_home_state(plant, pc, handles, cfg.robot.base_xy_m, cfg.robot.base_yaw_rad)
    plant.get_actuation_input_port(handles.model_instance).FixValue(pc, np.zeros(29))

    # The launch pattern of ServeMachine's docstring.
    t_serve = machine.next_serve_time_s(mc)
    assert t_serve == pytest.approx(0.2)
    sim.AdvanceTo(t_serve)
    record = machine.serve(mc)
    launch_shuttle(plant, pc, handles.shuttle, record)
    sim.AdvanceTo(t_serve + 0.35)

    ec = est.GetMyContextFromRoot(root)
    e = est.GetOutputPort("shuttle_estimate").Eval(ec)
    p_true = plant.EvalBodyPoseInWorld(pc, handles.shuttle).translation()
    assert e[6] == 1.0 and np.linalg.norm(e[:3] - p_true) < 0.005
    status = est.GetOutputPort("estimator_status").Eval(ec)
    assert status[4] == pytest.approx(record.k_per_m, abs=0.03)  # the serve's own k was flown
    crossing = est.GetOutputPort("predicted_crossing").Eval(ec)
    assert crossing[4] == 1.0 and crossing[0] > t_serve + 0.35
    obs = est.GetOutputPort("planner_observation").Eval(ec)
    assert obs.shape == (35,) and np.all(np.isfinite(obs))
    metrics = ref.GetOutputPort("metrics").Eval(ref.GetMyContextFromRoot(root))
    assert metrics.shape == (9,) and np.all(np.isfinite(metrics))
