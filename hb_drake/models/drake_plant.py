"""Load the one MJCF into a Drake MultibodyPlant, completing what Drake's MJCF parser leaves out.

Drake 1.51's MJCF parser (measured on this model):
  - reads a <position> actuator's kp but not its kv, so the PD damping comes out 0;
  - does not implement contype/conaffinity collision filtering (it warns once per geom);
  - names free joints after their bodies ("pelvis", "shuttle") rather than the MJCF name.
So after parsing we set every actuator's PD gains and effort limit from the robot table (the same
figures the MJCF carries for MuJoCo), and declare the collision filters that MuJoCo's bitmask
rule implies. ``tests/test_models.py`` checks both against the table and against MuJoCo.
The parser also ignores solref/solimp; ``apply_contact_material`` gives every geometry the point
contact derived from them (``hb_drake.models.contact_params``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    CollisionFilterDeclaration, GeometrySet, ProximityProperties, Role, RoleAssign, SceneGraph,
)  # fmt: skip
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointActuator, ModelInstanceIndex, PdControllerGains, RigidBody

from hb_drake.models import mjcf_writer as mw
from hb_drake.models.robot_table import (
    BASE_BODY_NAME, FOOT_BODY_NAMES, JOINT_NAMES, RACKET_BODY_NAME, robot_table,
)  # fmt: skip

# Parser/SceneGraph warnings that are known and handled, each with the reason:
_HANDLED_WARNINGS = (
    # contype/conaffinity: apply_mujoco_collision_filters() declares the same filters.
    "collision filter groups are not yet implemented",
    # <option timestep>: Drake takes the step from MultibodyPlantConfig, built from the same
    # config value (sim.physics_rate_hz) that wrote the MJCF's timestep.
    "'timestep' found in a 'option' tag",
    # <option cone/impratio>: MuJoCo's friction-cone settings; Drake's friction cone is always
    # the isotropic Coulomb cone that cone="elliptic" gives MuJoCo (hb_drake.models.contact_params).
    "'cone' found in a 'option' tag",
    "'impratio' found in a 'option' tag",
    # The floor half-space and deformable contact: this model has no deformable bodies.
    "half spaces are not currently supported for deformable contact",
)


class _DropHandledWarnings(logging.Filter):
    """Drop only the warnings in ``_HANDLED_WARNINGS``; any other still reaches the log."""

    def filter(self, record: logging.LogRecord) -> bool:
        msg = record.getMessage()
        return not any(w in msg for w in _HANDLED_WARNINGS)


def _install_warning_filter() -> None:
    # Installed for the process (idempotent): the half-space warning fires at Finalize/Build,
    # after parsing returns.
    drake_logger = logging.getLogger("drake")
    if not any(isinstance(f, _DropHandledWarnings) for f in drake_logger.filters):
        drake_logger.addFilter(_DropHandledWarnings())


@dataclass(frozen=True)
class G1PlantHandles:
    """What callers need from the parsed model (all indices into ``plant``)."""

    model_instance: ModelInstanceIndex
    pelvis: RigidBody
    racket: RigidBody
    shuttle: RigidBody
    feet: tuple[RigidBody, RigidBody]
    actuators: tuple[JointActuator, ...]  # JOINT_NAMES order

    def joint_position_indices(self, plant: MultibodyPlant) -> np.ndarray:
        """Indices of the 29 hinge joints (JOINT_NAMES order) in the plant's q vector."""
        return np.array([a.joint().position_start() for a in self.actuators])

    def joint_velocity_indices(self, plant: MultibodyPlant) -> np.ndarray:
        """Indices of the 29 hinge joints (JOINT_NAMES order) in the plant's v vector."""
        return np.array([a.joint().velocity_start() for a in self.actuators])


def geometry_bits() -> dict[str, tuple[int, int]]:
    """(contype, conaffinity) of every collision geom of the generated MJCF, by geom name."""
    table = robot_table()
    bits = {mw.FLOOR_GEOM_NAME: mw.BITS_STATIC, mw.NET_GEOM_NAME: mw.BITS_STATIC,
            mw.SHUTTLE_GEOM_NAME: mw.BITS_SHUTTLE}  # fmt: skip
    for b in table.bodies:
        for g in b.geoms:
            bits[g.name] = mw.BITS_ROBOT
    for p in table.racket.parts:
        bits[p.name] = mw.BITS_RACKET
    return bits


def _collides(a: tuple[int, int], b: tuple[int, int]) -> bool:
    return bool((a[0] & b[1]) or (b[0] & a[1]))


def apply_mujoco_collision_filters(plant: MultibodyPlant, scene_graph: SceneGraph) -> None:
    """Exclude every geometry pair that MuJoCo's contype/conaffinity rule would not collide."""
    inspector = scene_graph.model_inspector()
    bits = geometry_bits()
    groups: dict[tuple[int, int], list] = {}
    for gid in inspector.GetAllGeometryIds(Role.kProximity):
        name = inspector.GetName(gid).split("::")[-1]
        if name not in bits:
            raise KeyError(f"geometry {name!r} has no collision bits in the model writer")
        groups.setdefault(bits[name], []).append(gid)
    keys = sorted(groups)
    decl = CollisionFilterDeclaration()
    for i, ka in enumerate(keys):
        for kb in keys[i:]:
            if _collides(ka, kb):
                continue
            if ka == kb:
                decl.ExcludeWithin(GeometrySet(groups[ka]))
            else:
                decl.ExcludeBetween(GeometrySet(groups[ka]), GeometrySet(groups[kb]))
    scene_graph.collision_filter_manager().Apply(decl)


def apply_contact_material(plant: MultibodyPlant, scene_graph: SceneGraph) -> None:
    """Give every proximity geometry the point-contact stiffness and dissipation derived from
    the table's solref/solimp (see ``hb_drake.models.contact_params``); friction stays as parsed.
    """
    from hb_drake.models.contact_params import drake_point_contact

    mat = drake_point_contact(robot_table())
    values = {"point_contact_stiffness": mat.stiffness_N_per_m,
              "hunt_crossley_dissipation": mat.hunt_crossley_dissipation_s_per_m,
              "relaxation_time": mat.relaxation_time_s}  # fmt: skip
    inspector = scene_graph.model_inspector()
    for gid in inspector.GetAllGeometryIds(Role.kProximity):
        props = ProximityProperties(inspector.GetProximityProperties(gid))
        for name, value in values.items():
            if props.HasProperty("material", name):
                props.UpdateProperty("material", name, float(value))
            else:
                props.AddProperty("material", name, float(value))
        scene_graph.AssignRole(plant.get_source_id(), gid, props, RoleAssign.kReplace)


def add_g1_racket(plant: MultibodyPlant, scene_graph: SceneGraph | None = None,
                  config=None) -> G1PlantHandles:  # fmt: skip
    """Parse the G1 + racket + shuttle + court MJCF into ``plant`` (before Finalize).

    Sets PD gains and effort limits from the robot table and, when ``scene_graph`` is given,
    MuJoCo-equivalent collision filters and the point-contact material derived from solref/solimp.
    """
    from hb_drake.models import g1_racket_mjcf

    _install_warning_filter()
    (instance,) = Parser(plant).AddModels(str(g1_racket_mjcf(config)))
    table = robot_table()
    kp, kd = table.kp_Nm_per_rad(), table.kd_Nms_per_rad()
    effort = table.effort_limits_Nm()
    actuators = []
    for i, name in enumerate(JOINT_NAMES):
        act = plant.GetJointActuatorByName(name, instance)
        act.set_controller_gains(PdControllerGains(p=kp[i], d=kd[i]))
        if abs(act.effort_limit() - effort[i]) > 1e-12:
            raise RuntimeError(f"{name}: Drake parsed effort limit {act.effort_limit()} N·m, "
                               f"table says {effort[i]} N·m")  # fmt: skip
        actuators.append(act)
    if scene_graph is not None:
        apply_mujoco_collision_filters(plant, scene_graph)
        apply_contact_material(plant, scene_graph)
    return G1PlantHandles(
        model_instance=instance,
        pelvis=plant.GetBodyByName(BASE_BODY_NAME, instance),
        racket=plant.GetBodyByName(RACKET_BODY_NAME, instance),
        shuttle=plant.GetBodyByName(mw.SHUTTLE_BODY_NAME, instance),
        feet=tuple(plant.GetBodyByName(n, instance) for n in FOOT_BODY_NAMES),
        actuators=tuple(actuators),
    )


def foot_contact_points_F() -> dict[str, np.ndarray]:
    """Centres (in each foot body's frame, m) of the sole spheres, per foot body name."""
    table = robot_table()
    out = {}
    for b in table.bodies:
        if b.name in FOOT_BODY_NAMES:
            out[b.name] = np.array([g.pos for g in b.geoms if g.kind == "sphere"])
    return out


def set_home_state(plant: MultibodyPlant, plant_context, handles: G1PlantHandles,
                   base_xy_m=(0.0, 0.0), base_yaw_rad: float = 0.0) -> float:  # fmt: skip
    """Put the robot in its home posture, at rest, feet soles exactly on the floor (z = 0).

    Returns:
        The pelvis height (m) that puts the lowest sole sphere on the floor.
    """
    from pydrake.math import RigidTransform, RollPitchYaw

    table = robot_table()
    q_idx = handles.joint_position_indices(plant)
    q = plant.GetPositions(plant_context).copy()
    q[q_idx] = table.home_q_rad()
    plant.SetPositions(plant_context, q)
    plant.SetVelocities(plant_context, np.zeros(plant.num_velocities()))
    X = RigidTransform(RollPitchYaw(0, 0, base_yaw_rad), [base_xy_m[0], base_xy_m[1], 0.0])
    plant.SetFreeBodyPose(plant_context, handles.pelvis, X)
    radius = min(g.size[0] for b in table.bodies if b.name in FOOT_BODY_NAMES for g in b.geoms)
    lowest = np.inf
    for body in handles.feet:
        X_WF = plant.EvalBodyPoseInWorld(plant_context, body)
        pts = foot_contact_points_F()[body.name()]
        lowest = min(lowest, float(np.min((X_WF.rotation().matrix() @ pts.T)[2] + X_WF.translation()[2])))
    z = -(lowest - radius)
    plant.SetFreeBodyPose(plant_context, handles.pelvis,
                          RigidTransform(X.rotation(), [base_xy_m[0], base_xy_m[1], z]))
    return z


def add_runtime_plant(builder, config):
    """The runtime's plant: discrete at ``config.sim.time_step_s`` with SAP contact, named
    "plant"/"scene_graph", the G1 + racket + shuttle + court parsed into it (not finalized, so
    callers can still change actuator gains).

    Returns:
        (plant, scene_graph, G1PlantHandles).
    """
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig

    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=config.sim.time_step_s, contact_model="point",
                             discrete_contact_approximation="sap"), builder)  # fmt: skip
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    return plant, scene_graph, add_g1_racket(plant, scene_graph, config)
