"""The robot at home on a finalized plant with the stance gains, and a predicted crossing in
front of it, for the striker controller's tests."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from hb_drake.control.stance_gains import apply_stance_gains
from hb_drake.models.drake_plant import add_g1_racket, set_home_state

CROSSING_ONLY = {"striker": {"hit_search_step_s": 0.0}}  # no reachable set needed


def home_plant(cfg):
    """(plant, handles, x): the robot of ``cfg`` on a 1 kHz plant with the striker's stance
    gains, and its state [q, v] at home."""
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    handles = add_g1_racket(plant, sg, cfg)
    apply_stance_gains(plant, handles, cfg.striker)
    plant.Finalize()
    pc = plant.CreateDefaultContext()
    set_home_state(plant, pc, handles, cfg.robot.base_xy_m)
    return plant, handles, plant.GetPositionsAndVelocities(pc, handles.model_instance)


def crossing_ahead(cfg, t_s=2.2, dy=-0.25, z=1.35) -> np.ndarray:
    """A valid predicted crossing (5,) at ``t_s``, 0.35 m in front of the home base, ``dy`` m
    to its side (-: right) and ``z`` m high."""
    base = np.asarray(cfg.robot.base_xy_m)
    return np.array([t_s, base[0] + 0.35, base[1] + dy, z, 1.0])
