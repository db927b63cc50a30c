"""Shared fixtures: one Drake plant and one MuJoCo model of the default configuration; a
standing-still policy checkpoint (the home posture held with the table's PD gains, which topples
the robot within ~2 s: a fall every block) and one the runtime refuses."""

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


def _save_low_level(path, physics_rate_hz=1000.0):
    import numpy as np
    import torch

    from hb_drake.models import JOINT_NAMES
    from hb_drake.models.robot_table import robot_table
    from hb_drake.policies.checkpoint import build_torch_mlp, save_policy_checkpoint
    from hb_drake.policies.observation_terms import obs_names

    names = obs_names(("z", "joint_pos_rel", "joint_vel", "last_action"), 8)
    arch = {"input_dim": len(names), "output_dim": 29, "hidden_dims": [8],
            "activation": "elu", "output_activation": "identity"}  # fmt: skip
    net = build_torch_mlp(arch)
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
    save_policy_checkpoint(path, kind="low_level", network=net, arch=arch, obs_names=names,
                           obs_mean=np.zeros(len(names)), obs_std=np.ones(len(names)),
                           action_scale=0.25, action_offset=robot_table().home_q_rad(),
                           joint_names=JOINT_NAMES, policy_rate_hz=50.0,
                           physics_rate_hz=physics_rate_hz, latent_dim=8)  # fmt: skip


@pytest.fixture(scope="session")
def standing_policy(tmp_path_factory):
    d = tmp_path_factory.mktemp("standing_policy")
    _save_low_level(d / "low_level.npz")
    return str(d)


@pytest.fixture(scope="session")
def refused_policy(tmp_path_factory):
    d = tmp_path_factory.mktemp("refused_policy")
    _save_low_level(d / "low_level.npz", physics_rate_hz=500.0)  # the runtime steps at 1 kHz
    return str(d)
