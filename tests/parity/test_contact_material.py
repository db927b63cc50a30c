"""One contact compliance: MuJoCo reads solref/solimp from the table, Drake gets the point
contact derived from them on every geometry."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.geometry import Role

from hb_drake.models import robot_table
from hb_drake.models.contact_params import (
    drake_point_contact, mujoco_static_penetration_m, solimp_impedance,
)  # fmt: skip


def test_mujoco_geoms_carry_the_table_solref_solimp(mj_model):
    t = robot_table()
    np.testing.assert_allclose(mj_model.geom_solref, np.tile(t.solref, (mj_model.ngeom, 1)))
    np.testing.assert_allclose(mj_model.geom_solimp, np.tile(t.solimp, (mj_model.ngeom, 1)))


def test_static_penetration_is_the_fixed_point():
    t = robot_table()
    r = mujoco_static_penetration_m(t.solref, t.solimp)
    d = solimp_impedance(r, t.solimp)
    tau, zeta = t.solref
    k = d / (t.solimp[1] ** 2 * tau**2 * zeta**2)
    assert d * k * r == pytest.approx((1 - d) * 9.81, rel=1e-6)
    assert 0.0 < r < t.solimp[2]  # inside the solimp transition width (1 mm)
    # Impedance sigmoid end points.
    assert solimp_impedance(0.0, t.solimp) == pytest.approx(t.solimp[0])
    assert solimp_impedance(1.0, t.solimp) == pytest.approx(t.solimp[1])


def test_drake_geometries_carry_the_derived_point_contact(drake_plant):
    plant, sg, _, diagram = drake_plant
    mat = drake_point_contact(robot_table())
    # Standing load on one sole sphere at r* with the pair stiffness (2k in series with 2k).
    assert mat.pair_stiffness_N_per_m * mat.static_penetration_m == pytest.approx(
        mat.reference_mass_kg * 9.81)
    inspector = sg.model_inspector()
    ids = inspector.GetAllGeometryIds(Role.kProximity)
    assert len(ids) > 20
    for gid in ids:
        props = inspector.GetProximityProperties(gid)
        assert props.GetProperty("material", "point_contact_stiffness") == pytest.approx(
            mat.stiffness_N_per_m)
        assert props.GetProperty("material", "hunt_crossley_dissipation") == pytest.approx(
            mat.hunt_crossley_dissipation_s_per_m)
        assert props.GetProperty("material", "relaxation_time") == pytest.approx(
            mat.relaxation_time_s)


def test_one_parameter_set_reaches_both_engines(mj_model, drake_plant):
    """Time step, friction cone and friction: the config / table values in both engines."""
    import mujoco

    from hb_drake.config import load_config

    plant, _, _, _ = drake_plant
    t, cfg = robot_table(), load_config()
    assert mj_model.opt.timestep == cfg.sim.time_step_s == plant.time_step()
    assert mj_model.opt.cone == {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL,
                                 "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}[t.friction_cone]
    assert mj_model.opt.impratio == t.impratio
    np.testing.assert_allclose(mj_model.geom_friction[:, 0], t.friction)
