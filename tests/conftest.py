"""Shared fixtures: one Drake plant and one MuJoCo model of the default configuration."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def mj_model():
    import mujoco

    from hb_drake.models import g1_racket_mjcf

    return mujoco.MjModel.from_xml_path(str(g1_racket_mjcf()))


@pytest.fixture(scope="session")
def drake_plant():
    """(plant, scene_graph, handles, diagram) of the default model, discrete at 1 kHz."""
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.models.drake_plant import add_g1_racket

    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    handles = add_g1_racket(plant, sg)
    plant.Finalize()
    diagram = builder.Build()
    return plant, sg, handles, diagram
