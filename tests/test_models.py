"""Drake and MuJoCo load the same MJCF and agree on kinematics, inertia and actuators."""

from __future__ import annotations

import logging

import mujoco
import numpy as np
import pytest

from hb_drake.models import (
    JOINT_NAMES, RACKET_BODY_NAME, g1_racket_mjcf, g1_racket_mjcf_text, robot_table,
)  # fmt: skip
from hb_drake.models.state_mapping import StateMap


def _random_qpos(mj_model, rng):
    table = robot_table()
    qpos = mj_model.qpos0.copy()
    smap_q = [mj_model.joint(n).qposadr[0] for n in JOINT_NAMES]
    qpos[smap_q] = rng.uniform(table.joint_lower_rad(), table.joint_upper_rad())
    for name in ("floating_base_joint", "shuttle_joint"):
        a = mj_model.joint(name).qposadr[0]
        qpos[a:a + 3] = rng.uniform(-2, 2, 3)
        quat = rng.normal(size=4)
        qpos[a + 3:a + 7] = quat / np.linalg.norm(quat)
    return qpos


def test_same_file_and_deterministic_generation():
    assert g1_racket_mjcf() == g1_racket_mjcf()
    assert g1_racket_mjcf().read_text() == g1_racket_mjcf_text()
    assert "ctrlrange" not in g1_racket_mjcf_text()  # Drake would read it as the effort limit


def test_kinematic_fingerprint_ignores_contact_and_actuation_only():
    """Contact, actuation and solver settings leave the kinematic fingerprint (the reachability
    maps' key) unchanged; a joint range, a mass or a body offset changes it, as it changes the
    whole-model fingerprint."""
    import re

    from hb_drake.models.mjcf_writer import kinematic_fingerprint, model_fingerprint

    text = g1_racket_mjcf_text()

    def first(pattern, repl, s):
        out, n = re.subn(pattern, repl, s, count=1)
        assert n == 1, pattern
        return out

    same = [first(r'impratio="[^"]*"', 'impratio="1.0"', text),
            first(r'friction="[^"]*"', 'friction="0.3"', text),
            first(r'solref="[^"]*"', 'solref="0.01 1.0"', text),
            first(r'armature="[^"]*"', 'armature="0.5"', text),
            first(r' kp="[^"]*"', ' kp="999"', text),
            re.sub(r"<actuator>.*</actuator>", "", text, flags=re.S)]
    other = [first(r'range="[^"]*"', 'range="-1.0 1.0"', text),
             first(r'mass="[^"]*"', 'mass="9.0"', text),
             first(r'<body name="left_hip_pitch_link" pos="[^"]*"',
                   '<body name="left_hip_pitch_link" pos="0.0 0.07 -0.1027"', text)]
    k0 = kinematic_fingerprint(text)
    for t in same:
        assert model_fingerprint(t) != model_fingerprint(text)
        assert kinematic_fingerprint(t) == k0
    for t in other:
        assert kinematic_fingerprint(t) != k0


def test_joint_names_and_order_identical(mj_model, drake_plant):
    plant, _, handles, _ = drake_plant
    mj_hinges = [mj_model.joint(i).name for i in range(mj_model.njnt)
                 if mj_model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]  # fmt: skip
    assert tuple(mj_hinges) == JOINT_NAMES
    assert tuple(mj_model.actuator(i).name for i in range(mj_model.nu)) == JOINT_NAMES
    assert tuple(a.joint().name() for a in handles.actuators) == JOINT_NAMES
    dk_order = sorted(JOINT_NAMES, key=lambda n: plant.GetJointByName(n).position_start())
    assert tuple(dk_order) == JOINT_NAMES


def test_joint_limits_agree_with_table(mj_model, drake_plant):
    plant, _, _, _ = drake_plant
    table = robot_table()
    lo, hi = table.joint_lower_rad(), table.joint_upper_rad()
    for i, n in enumerate(JOINT_NAMES):
        j = plant.GetJointByName(n)
        np.testing.assert_allclose([j.position_lower_limits()[0], j.position_upper_limits()[0]],
                                   [lo[i], hi[i]], atol=1e-9)  # fmt: skip
        np.testing.assert_allclose(mj_model.joint(n).range, [lo[i], hi[i]], atol=1e-9)
        assert mj_model.jnt_limited[mj_model.joint(n).id]


def test_total_mass(mj_model, drake_plant):
    plant, _, handles, diagram = drake_plant
    ctx = plant.CreateDefaultContext()
    shuttle = plant.GetBodyByName("shuttle").default_mass()
    m_drake = plant.CalcTotalMass(ctx) - shuttle
    m_mj = float(mj_model.body_mass.sum()) - float(mj_model.body("shuttle").mass[0])
    assert 32.5 <= m_drake <= 37.5
    assert m_drake == pytest.approx(m_mj, abs=1e-9)
    assert robot_table().robot_mass_kg() == pytest.approx(33.34, abs=0.05)
    assert plant.GetBodyByName(RACKET_BODY_NAME).default_mass() == pytest.approx(0.09)


def test_actuators_match_table_in_both_engines(mj_model, drake_plant):
    plant, _, handles, _ = drake_plant
    table = robot_table()
    kp, kd = table.kp_Nm_per_rad(), table.kd_Nms_per_rad()
    effort, arm = table.effort_limits_Nm(), table.armature_kgm2()
    for i, act in enumerate(handles.actuators):
        g = act.get_controller_gains()
        assert act.has_controller()
        assert g.p == pytest.approx(kp[i], rel=1e-12)
        assert g.d == pytest.approx(kd[i], rel=1e-12)
        assert act.effort_limit() == pytest.approx(effort[i], rel=1e-12)
        assert act.default_reflected_inertia() == pytest.approx(arm[i], rel=1e-12)
        a = mj_model.actuator(JOINT_NAMES[i])
        assert a.gainprm[0] == pytest.approx(kp[i], rel=1e-8)
        assert -a.biasprm[2] == pytest.approx(kd[i], rel=1e-8)
        np.testing.assert_allclose(a.forcerange, [-effort[i], effort[i]])
        assert mj_model.dof_armature[mj_model.joint(JOINT_NAMES[i]).dofadr[0]] == pytest.approx(
            arm[i], rel=1e-8)
    # Gains follow kp = J w^2 with w = 2 pi 10 Hz (spot check: knee, 7520-22).
    knee = JOINT_NAMES.index("left_knee_joint")
    assert kp[knee] == pytest.approx(0.025101925 * (2 * np.pi * 10) ** 2)


def test_racket_forward_kinematics_agree(mj_model, drake_plant):
    plant, _, handles, _ = drake_plant
    ctx = plant.CreateDefaultContext()
    smap = StateMap.build(mj_model, plant, handles.model_instance)
    data = mujoco.MjData(mj_model)
    rng = np.random.default_rng(1)
    rid = mj_model.body(RACKET_BODY_NAME).id
    for _ in range(100):
        qpos = _random_qpos(mj_model, rng)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(mj_model, data)
        plant.SetPositions(ctx, smap.q_from_mujoco(qpos))
        X = plant.EvalBodyPoseInWorld(ctx, handles.racket)
        np.testing.assert_allclose(X.translation(), data.xpos[rid], atol=1e-6)
        np.testing.assert_allclose(X.rotation().matrix(), data.xmat[rid].reshape(3, 3),
                                   atol=1e-6)  # fmt: skip


def test_mass_matrix_agrees(mj_model, drake_plant):
    plant, _, handles, _ = drake_plant
    ctx = plant.CreateDefaultContext()
    smap = StateMap.build(mj_model, plant, handles.model_instance)
    data = mujoco.MjData(mj_model)
    rng = np.random.default_rng(2)
    for _ in range(10):
        qpos = _random_qpos(mj_model, rng)
        data.qpos[:] = qpos
        mujoco.mj_forward(mj_model, data)
        M_mj = np.zeros((mj_model.nv, mj_model.nv))
        mujoco.mj_fullM(mj_model, data, M_mj)
        plant.SetPositions(ctx, smap.q_from_mujoco(qpos))
        M_dk = plant.CalcMassMatrix(ctx)
        T = smap.velocity_map(qpos, mj_model.nv)
        M_dk_in_mj = T.T @ M_dk @ T
        scale = np.abs(M_mj).max()
        assert np.abs(M_dk_in_mj - M_mj).max() <= 1e-6 * scale


def test_collision_filters_match_mujoco_rule(mj_model, drake_plant):
    """Drake's declared filters and MuJoCo's bitmasks allow exactly the same geometry pairs."""
    from pydrake.geometry import Role

    from hb_drake.models.drake_plant import geometry_bits

    plant, sg, _, diagram = drake_plant
    inspector = sg.model_inspector()
    ids = {inspector.GetName(g).split("::")[-1]: g
           for g in inspector.GetAllGeometryIds(Role.kProximity)}  # fmt: skip
    bits = geometry_bits()
    assert set(ids) == {mj_model.geom(i).name for i in range(mj_model.ngeom)}
    for i in range(mj_model.ngeom):
        gi = mj_model.geom(i)
        assert (int(gi.contype[0]), int(gi.conaffinity[0])) == bits[gi.name]
    names = sorted(ids)
    checked = 0
    for a_i, a in enumerate(names):
        for b in names[a_i + 1:]:
            mj_a, mj_b = mj_model.geom(a), mj_model.geom(b)
            if mj_a.bodyid[0] == mj_b.bodyid[0]:
                continue  # same body never collides in either engine
            mj_ok = bool((mj_a.contype[0] & mj_b.conaffinity[0]) |
                         (mj_b.contype[0] & mj_a.conaffinity[0]))  # fmt: skip
            if mj_model.body_weldid[mj_a.bodyid[0]] == mj_model.body_weldid[mj_b.bodyid[0]]:
                continue  # welded together (racket + hand, static world)
            assert inspector.CollisionFiltered(ids[a], ids[b]) == (not mj_ok), (a, b)
            checked += 1
    assert checked > 500
    # The pairs the task needs.
    assert inspector.CollisionFiltered(ids["shuttle_collision"], ids["racket_net"])
    for a, b in [("shuttle_collision", "floor"),
                 ("shuttle_collision", "net"), ("left_foot_heel_inner_collision", "floor")]:
        assert not inspector.CollisionFiltered(ids[a], ids[b])


def test_drake_parses_without_unhandled_warnings(caplog):
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.models.drake_plant import add_g1_racket

    with caplog.at_level(logging.WARNING, logger="drake"):
        builder = DiagramBuilder()
        plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
        add_g1_racket(plant, sg)
        plant.Finalize()
        builder.Build()
    assert [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING] == []


def test_home_state_puts_soles_on_floor(drake_plant):
    from hb_drake.models.drake_plant import foot_contact_points_F, set_home_state

    plant, _, handles, _ = drake_plant
    ctx = plant.CreateDefaultContext()
    z = set_home_state(plant, ctx, handles, base_xy_m=(-2.5, 0.3), base_yaw_rad=0.2)
    assert 0.70 < z < 0.80  # Unitree's home posture stands the pelvis at about 0.78 m
    lows = []
    for body in handles.feet:
        X = plant.EvalBodyPoseInWorld(ctx, body)
        lows.append(min((X @ p)[2] for p in foot_contact_points_F()[body.name()]))
    assert min(lows) == pytest.approx(0.01, abs=1e-9)  # sphere radius above z = 0
