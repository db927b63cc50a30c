"""A bound on how far a kinematic chain's tip can be from its base, over all joint angles (the
racket's reach from the pelvis, for the impact's broad phase)."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant


def chain_length_bound_m(plant: MultibodyPlant, base_body, tip_body) -> float:
    """An upper bound (m) on |p_BT| (tip body origin from the base body origin) over all joint
    angles: the sum of the fixed offsets along the kinematic chain (joint frames on the parent
    and child bodies, weld offsets). Only revolute and weld joints may lie on the chain (their
    mobilizers do not move the joint origin)."""
    inboard = {int(plant.get_joint(j).child_body().index()): plant.get_joint(j)
               for j in plant.GetJointIndices()}  # fmt: skip
    total, body = 0.0, tip_body
    while int(body.index()) != int(base_body.index()):
        joint = inboard.get(int(body.index()))
        if joint is None:
            raise ValueError(f"{tip_body.name()} is not outboard of {base_body.name()}")
        kind = joint.type_name()
        if kind not in ("revolute", "weld"):
            raise ValueError(f"chain_length_bound_m: joint {joint.name()} is {kind}; only "
                             "revolute and weld joints keep the bound valid")  # fmt: skip
        total += np.linalg.norm(joint.frame_on_parent().GetFixedPoseInBodyFrame().translation())
        total += np.linalg.norm(joint.frame_on_child().GetFixedPoseInBodyFrame().translation())
        if kind == "weld":
            total += np.linalg.norm(joint.X_FM().translation())
        body = joint.parent_body()
    return float(total)
