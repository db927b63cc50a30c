"""The env's in-memory MuJoCo model: shuttle removed, sensors added, sample timing, home height."""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import rollout

from hb_drake.config import load_config
from hb_drake.models import JOINT_NAMES
from training.env.config import load_env_config
from training.env.mj_model import FULL_PHYSICS, EnvModel


def _env_model() -> EnvModel:
    cfg = load_env_config()
    return EnvModel(load_config(), cfg.tracked_bodies, cfg.foot_bodies)


def test_model_layout_matches_the_shared_mjcf(mj_model):
    em = _env_model()
    m = em.model
    assert m.nq == 7 + len(JOINT_NAMES) and m.nv == 6 + len(JOINT_NAMES)
    # The robot part of the shared model's qpos is unchanged (shuttle was last).
    for j in JOINT_NAMES:
        assert m.joint(j).qposadr[0] == mj_model.joint(j).qposadr[0]
    assert np.allclose(m.body_mass[1:], mj_model.body_mass[1:m.nbody])
    assert em.layout.body_pos.shape == (len(em.tracked_bodies), 3)


def test_home_height_matches_drake(drake_plant):
    """MuJoCo FK of the home posture puts the soles on the floor at the pelvis height Drake's
    set_home_state computes independently."""
    from hb_drake.models.drake_plant import set_home_state

    plant, _, handles, diagram = drake_plant
    ctx = plant.GetMyContextFromRoot(diagram.CreateDefaultContext())
    z_drake = set_home_state(plant, ctx, handles)
    em = _env_model()
    assert abs(em.home_pelvis_height_m - z_drake) < 1e-9
    d = mujoco.MjData(em.model)
    d.qpos[:] = em.home_qpos(-2.5, 0.3, 0.4)
    mujoco.mj_forward(em.model, d)
    feet = {em.model.body(b).id for b in em.foot_bodies}
    g = [i for i in range(em.model.ngeom) if em.model.geom_bodyid[i] in feet]
    lowest = min(d.geom_xpos[i, 2] - em.model.geom_size[i, 0] for i in g)
    assert abs(lowest) < 1e-9


def test_rollout_sample_i_is_the_state_before_step_i():
    """Sensor sample i of a rollout equals mj_forward at the state before physics step i."""
    em = _env_model()
    m = em.model
    d = mujoco.MjData(m)
    d.qpos[:] = em.home_qpos(-2.5, 0.0, 0.0)
    d.qvel[:] = np.random.default_rng(0).normal(0.0, 0.3, m.nv)
    s0 = np.empty(em.nstate)
    mujoco.mj_getState(m, d, s0, FULL_PHYSICS)
    ctrl = np.tile(d.qpos[7:], (1, 1, 1))
    with rollout.Rollout(nthread=1) as r:
        states, sens = r.rollout(m, [mujoco.MjData(m)], s0[None], ctrl, nstep=4)
    for i, s in enumerate([s0, *states[0, :3]]):
        mujoco.mj_setState(m, d, s, FULL_PHYSICS)
        d.ctrl[:] = ctrl[0, 0]
        mujoco.mj_forward(m, d)
        assert np.allclose(sens[0, i], d.sensordata, atol=1e-10), i
    # The racket sensor reads the body frame (string-bed centre), not its inertial frame.
    rid = em.tracked_bodies.index("racket")
    assert np.allclose(sens[0, 3, em.layout.body_pos[rid]], d.xpos[m.body("racket").id])
