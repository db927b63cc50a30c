"""The ankle-strategy balance's kinematics: the sole centre against a per-sphere mean."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from hb_drake.control import balance
from hb_drake.models.drake_plant import add_g1_racket, foot_contact_points_F, set_home_state


def test_sole_centre_is_the_mean_of_every_sole_sphere():
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), DiagramBuilder())
    handles = add_g1_racket(plant, sg)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    rng = np.random.default_rng(3)
    for _ in range(10):
        set_home_state(plant, ctx, handles, rng.uniform(-3.0, -1.0, 2), rng.uniform(-np.pi, np.pi))
        q = plant.GetPositions(ctx)
        q[handles.joint_position_indices(plant)] += rng.normal(0.0, 0.3, 29)  # feet move too
        plant.SetPositions(ctx, q)
        pts = []
        for body in handles.feet:
            X_WF = plant.EvalBodyPoseInWorld(ctx, body)
            p_F = foot_contact_points_F()[body.name()]
            pts.append((X_WF.rotation().matrix() @ p_F.T).T + X_WF.translation())
        np.testing.assert_allclose(balance.sole_centre_W(plant, ctx, handles),
                                   np.vstack(pts).mean(axis=0), atol=1e-12)  # fmt: skip
