"""Which robot bodies touch the floor, from the plant's contact results (the referee's stroke
class and fall check)."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import ContactResults


def floor_contacts(contact_results: ContactResults, geometry_body: dict, world_index: int,
                   foot_indices, robot_indices, max_height_m: float):  # fmt: skip
    """Which robot bodies touch the floor (contacts with the world body below ``max_height_m``,
    which excludes the net, whose mesh starts 0.76 m up).

    Returns:
        (feet_on_floor (2,) bool in ``foot_indices`` order, other_body_on_floor bool).
    """
    touching = set()
    info_at = contact_results.point_pair_contact_info
    for i in range(contact_results.num_point_pair_contacts()):
        info = info_at(i)
        a, b = int(info.bodyA_index()), int(info.bodyB_index())
        if a == world_index:
            other = b
        elif b == world_index:
            other = a
        else:
            continue
        # A body already found touching needs no second height check (a standing robot has
        # several point contacts per foot; each contact_point() is a pybind call and an array).
        if other not in touching and info.contact_point()[2] <= max_height_m:
            touching.add(other)
    for i in range(contact_results.num_hydroelastic_contacts()):
        surface = contact_results.hydroelastic_contact_info(i).contact_surface()
        a, b = geometry_body.get(surface.id_M()), geometry_body.get(surface.id_N())
        if world_index in (a, b) and surface.centroid()[2] <= max_height_m:
            touching.add(b if a == world_index else a)
    feet = np.array([f in touching for f in foot_indices])
    other = any(t in robot_indices and t not in foot_indices for t in touching)
    return feet, other
