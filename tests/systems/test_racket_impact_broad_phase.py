"""RacketImpact's instance-state broad phase: the chain-length bound really bounds the racket's
distance from the pelvis, and the early-out never rejects a step the narrow check would pass."""

import numpy as np

from hb_drake.kinematics.chain_length import chain_length_bound_m


def test_chain_bound_covers_random_postures(drake_plant):
    plant, _, handles, _ = drake_plant
    ctx = plant.CreateDefaultContext()
    L = chain_length_bound_m(plant, handles.pelvis, handles.racket)
    rng = np.random.default_rng(0)
    q0 = plant.GetPositions(ctx)
    joints = handles.joint_position_indices(plant)
    worst = 0.0
    for _ in range(200):
        q = q0.copy()
        # Beyond the joint limits on purpose: the bound holds for any angle.
        q[joints] = rng.uniform(-np.pi, np.pi, len(joints))
        plant.SetPositions(ctx, q)
        d = np.linalg.norm(plant.EvalBodyPoseInWorld(ctx, handles.racket).translation()
                           - plant.EvalBodyPoseInWorld(ctx, handles.pelvis).translation())
        worst = max(worst, d)
        assert d <= L + 1e-12
    # Not vacuous: some posture gets to 60 % of the bound (arm stretched out).
    assert worst > 0.6 * L


def test_broad_phase_rejects_far_keeps_near():
    from hb_drake.config import load_config
    from hb_drake.diagrams.rally_build import build_rally_diagram

    diagram, h = build_rally_diagram(load_config())
    plant, impact = h.plant, diagram.GetSubsystemByName("racket_impact")
    root = diagram.CreateDefaultContext()
    pc, ic = plant.GetMyContextFromRoot(root), impact.GetMyContextFromRoot(root)
    shuttle = plant.GetBodyByName("shuttle")
    p_WR = plant.EvalBodyPoseInWorld(pc, plant.GetBodyByName("racket")).translation()
    state = impact.GetInputPort("instance_state")
    for offset, far in (([0.0, 0.0, 0.0], False), ([5.0, 0.0, 0.0], True)):
        X = plant.EvalBodyPoseInWorld(pc, shuttle)
        X.set_translation(p_WR + offset)
        plant.SetFreeBodyPose(pc, shuttle, X)
        assert impact._far_from_robot(state.Eval(ic)) is far
