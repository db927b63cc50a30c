"""The two engines set up identically for the parity suite: one model file, one parameter set.

Drake: the discrete MultibodyPlant (``add_g1_racket``, contact from the table), the shuttle's drag
and string-bed impact wired as the rally wires them (``add_shuttle_physics``), an optional list of
extra applied spatial forces (the foot push); the joint targets from a trajectory (or fixed) into
the PD controllers' desired-state port with zero desired velocity (MuJoCo's <position> actuator
has no velocity target).

MuJoCo: the same MJCF, stepped in Python with ``mj_step1`` / ``mj_step2`` so that forces computed
from the step-start state (drag, the impact force, the push) are applied on that step, exactly
as Drake's discrete plant samples its applied-force input at the start of the step.

Both get the same PD gains (the table's, or the striker's stance gains, from one config) and the
same initial state, mapped through ``StateMap``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import (
    AddMultibodyPlant, ExternallyAppliedSpatialForce, MultibodyPlantConfig,
)  # fmt: skip
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource

from hb_drake.diagrams.shuttle_physics import add_shuttle_physics
from hb_drake.models import FOOT_BODY_NAMES, JOINT_NAMES, g1_racket_mjcf, robot_table
from hb_drake.models.drake_plant import add_g1_racket, foot_contact_points_F, set_home_state
from hb_drake.models.mjcf_writer import SHUTTLE_BODY_NAME, SHUTTLE_JOINT_NAME
from hb_drake.models.robot_table import RACKET_BODY_NAME
from hb_drake.models.state_mapping import StateMap
from hb_drake.models.string_bed import StringBedParams, default_string_bed_params
from hb_drake.physics.drag import drag_force_N
from hb_drake.physics.impact import impact_force_N, predict_step_hit
from hb_drake.systems.racket_impact import RacketHit, RacketImpact

DRAKE_CONTACT_APPROXIMATION = "sap"

# A push on bodies as a function of time: t_s -> list of (body name, point in body frame (m),
# force in world (N)).
PushFn = Callable[[float], list]


def sole_centre_F(body_name: str) -> np.ndarray:
    """Centre of a foot's four sole spheres, in the foot body frame (m)."""
    return foot_contact_points_F()[body_name].mean(axis=0)


class _PushForces(LeafSystem):
    """Outputs ``push(t)`` as applied spatial forces (the parity suite's scripted pushes)."""

    def __init__(self, plant, instance, push: PushFn):
        super().__init__()
        self._push = push
        self._index = {n: plant.GetBodyByName(n, instance).index() for n in FOOT_BODY_NAMES}
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc)  # fmt: skip

    def _calc(self, context, output):
        out = []
        for name, p_B, f_W in self._push(context.get_time()):
            f = ExternallyAppliedSpatialForce()
            f.body_index = self._index[name]
            f.p_BoBq_B = np.asarray(p_B, dtype=float)
            f.F_Bq_W = SpatialForce(np.zeros(3), np.asarray(f_W, dtype=float))
            out.append(f)
        output.set_value(out)


class _JointTorques(LeafSystem):
    """Feedforward joint torques tau(t) (29, N·m) for the plant's actuation input."""

    def __init__(self, torques: Callable[[float], np.ndarray]):
        super().__init__()
        self._torques = torques
        self.DeclareVectorOutputPort("actuation", 29, self._calc)

    def _calc(self, context, output):
        output.SetFromVector(self._torques(context.get_time()))


class _JointTargets(LeafSystem):
    """Desired state [q_d(t) (29), 0 (29)] for the PD controllers, from a function of time."""

    def __init__(self, targets: Callable[[float], np.ndarray]):
        super().__init__()
        self._targets = targets
        self.DeclareVectorOutputPort("desired_state", 58, self._calc)

    def _calc(self, context, output):
        output.SetFromVector(np.concatenate([self._targets(context.get_time()), np.zeros(29)]))


@dataclass
class DrakeRig:
    """The Drake side: diagram, plant, handles, the impact and aerodynamics systems, a context."""

    diagram: object
    plant: object
    handles: object
    impact: RacketImpact
    aero: object  # the ShuttleAerodynamics diagram
    context: object
    plant_context: object
    time_step_s: float

    def hit(self) -> RacketHit:
        return RacketHit(self.impact.GetOutputPort("hit").Eval(
            self.impact.GetMyContextFromRoot(self.context)))  # fmt: skip


def build_drake(config, *, kp=None, kd=None, drag_k_per_m: float = 0.0,
                targets: Callable[[float], np.ndarray] | None = None,
                push: PushFn | None = None,
                params: StringBedParams | None = None,
                feedforward: Callable[[float], np.ndarray] | None = None) -> DrakeRig:  # fmt: skip
    """The Drake diagram for one parity run (gains ``kp``/``kd`` in JOINT_NAMES order; the
    table's when None; joint targets ``targets(t)``, home when None; feedforward torques
    ``feedforward(t)`` on the actuation input, which the plant adds to the PD output before
    the effort-limit clip; zero when None)."""
    table = robot_table()
    builder = DiagramBuilder()
    # SAP, as the rally runtime (hb_drake/diagrams/rally_build.py) runs the plant.
    plant_config = MultibodyPlantConfig(time_step=config.sim.time_step_s,
                                        discrete_contact_approximation=DRAKE_CONTACT_APPROXIMATION)
    plant, sg = AddMultibodyPlant(plant_config, builder)
    handles = add_g1_racket(plant, sg, config)
    if kp is not None:
        for i, act in enumerate(handles.actuators):
            act.set_controller_gains(PdControllerGains(p=float(kp[i]), d=float(kd[i])))
    plant.Finalize()
    k_src = builder.AddNamedSystem("drag_k", ConstantVectorSource([float(drag_k_per_m)]))
    # The rally's prediction window, so the parity suite checks what the runtime runs.
    shuttle = add_shuttle_physics(builder, plant, handles, k_src.get_output_port(),
                                  params=params, config=config,
                                  check_period_s=config.rally.impact_check_period_s)
    impact, aero = shuttle.impact, shuttle.aerodynamics
    if push is not None:
        pusher = builder.AddSystem(_PushForces(plant, handles.model_instance, push))
        builder.Connect(pusher.get_output_port(), plant.get_applied_spatial_force_input_port())
    q_home = table.home_q_rad()
    tgt = builder.AddSystem(_JointTargets(targets if targets is not None else (lambda t: q_home)))
    builder.Connect(tgt.get_output_port(),
                    plant.get_desired_state_input_port(handles.model_instance))
    if feedforward is not None:
        ff = builder.AddSystem(_JointTorques(feedforward))
        builder.Connect(ff.get_output_port(), plant.get_actuation_input_port(handles.model_instance))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(context)
    if feedforward is None:
        plant.get_actuation_input_port(handles.model_instance).FixValue(pc, np.zeros(29))
    return DrakeRig(diagram, plant, handles, impact, aero, context, pc, config.sim.time_step_s)


def drake_home_state(rig: DrakeRig, base_xy_m=(-2.5, 0.0)) -> np.ndarray:
    """Robot at home on the floor (soles at z = 0), shuttle parked; returns the plant's [q, v]."""
    set_home_state(rig.plant, rig.plant_context, rig.handles, base_xy_m=base_xy_m)
    return rig.plant.GetPositionsAndVelocities(rig.plant_context).copy()


def set_drake_shuttle(rig: DrakeRig, p_W, v_W) -> None:
    """Shuttle at p_W (m) with velocity v_W (m/s), no spin, in the rig's plant context."""
    plant, ctx, body = rig.plant, rig.plant_context, rig.handles.shuttle
    plant.SetFreeBodyPose(ctx, body, RigidTransform(np.asarray(p_W, float)))
    plant.SetFreeBodySpatialVelocity(ctx, body,
                                     SpatialVelocity(np.zeros(3), np.asarray(v_W, float)))


def drake_simulator(rig: DrakeRig) -> Simulator:
    sim = Simulator(rig.diagram, rig.context)
    sim.Initialize()
    return sim


class MujocoRig:
    """The MuJoCo side: model, data and the per-step force application (see module docstring).

    Args:
        config: ``HbConfig``.
        kp, kd: PD gains (JOINT_NAMES order); the MJCF's (the table's) when None.
        drag_k_per_m: shuttle drag k (1/m), applied every step from the step-start velocity.
        targets: joint targets q_d(t) (29,); home when None.
        push: extra forces ``push(t)`` at body points (applied with ``mj_applyFT``).
        params: string-bed parameters; ``default_string_bed_params(config)`` when None.
    """

    def __init__(self, config, *, kp=None, kd=None, drag_k_per_m: float = 0.0,
                 targets: Callable[[float], np.ndarray] | None = None,
                 push: PushFn | None = None,
                 params: StringBedParams | None = None) -> None:  # fmt: skip
        self.model = mujoco.MjModel.from_xml_path(str(g1_racket_mjcf(config)))
        m = self.model
        if abs(m.opt.timestep - config.sim.time_step_s) > 1e-15:
            raise ValueError("MJCF timestep differs from config.sim.time_step_s")
        if kp is not None:
            ids = [m.actuator(n).id for n in JOINT_NAMES]
            m.actuator_gainprm[ids, 0] = kp
            m.actuator_biasprm[ids, 1] = -np.asarray(kp)
            m.actuator_biasprm[ids, 2] = -np.asarray(kd)
        self.data = mujoco.MjData(m)
        self.dt = float(m.opt.timestep)
        self.k = float(drag_k_per_m)
        self.params = params if params is not None else default_string_bed_params(config)
        self._targets = targets
        self._push = push
        self._q_home = robot_table().home_q_rad()
        self._act = np.array([m.actuator(n).id for n in JOINT_NAMES])
        self.shuttle_body = m.body(SHUTTLE_BODY_NAME).id
        self.racket_body = m.body(RACKET_BODY_NAME).id
        j = m.joint(SHUTTLE_JOINT_NAME)
        self.shuttle_qadr, self.shuttle_dadr = int(j.qposadr[0]), int(j.dofadr[0])
        self.shuttle_mass = float(m.body_mass[self.shuttle_body])
        self.hits: list = []  # (t_s, StepHit) per applied impact
        self._vel = np.zeros(6)

    def set_state_from_drake(self, smap: StateMap, x_drake: np.ndarray, nq_drake: int) -> None:
        """Same initial state as a Drake plant's [q, v] (mapped by ``smap``)."""
        q, v = x_drake[:nq_drake], x_drake[nq_drake:]
        qpos = smap.qpos_from_drake(q, self.model.nq)
        T = smap.velocity_map(qpos, self.model.nv)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = np.linalg.lstsq(T, v, rcond=None)[0]
        self.data.time = 0.0
        mujoco.mj_forward(self.model, self.data)

    def shuttle_p_v(self) -> tuple[np.ndarray, np.ndarray]:
        a, d = self.shuttle_qadr, self.shuttle_dadr
        return self.data.qpos[a:a + 3].copy(), self.data.qvel[d:d + 3].copy()

    def racket_pose_vel(self):
        """(R_WR, p_WR, w_WR_W, v_WR_W) of the racket frame (string-bed centre)."""
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_XBODY,
                                 self.racket_body, self._vel, 0)  # fmt: skip
        b = self.racket_body
        return (self.data.xmat[b].reshape(3, 3).copy(), self.data.xpos[b].copy(),
                self._vel[:3].copy(), self._vel[3:].copy())  # fmt: skip

    def step(self) -> None:
        """One physics step: targets, drag, impact and push from the step-start state."""
        m, d = self.model, self.data
        mujoco.mj_step1(m, d)  # positions/velocities-dependent quantities of the current state
        t = float(d.time)
        d.ctrl[self._act] = self._targets(t) if self._targets is not None else self._q_home
        p_S, v_S = self.shuttle_p_v()
        f = drag_force_N(v_S, self.k, self.shuttle_mass)
        hit = predict_step_hit(*self.racket_pose_vel(), p_S, v_S, self.dt, self.params)
        if bool(hit.hit):
            f = f + impact_force_N(v_S, hit.v_out_W_mps, self.shuttle_mass, self.dt, self.k,
                                   m.opt.gravity)  # fmt: skip
            self.hits.append((t + float(hit.s) * self.dt, hit))
        d.xfrc_applied[:] = 0.0
        d.xfrc_applied[self.shuttle_body, :3] = f
        d.qfrc_applied[:] = 0.0
        if self._push is not None:
            for name, p_B, f_W in self._push(t):
                b = m.body(name).id
                point = d.xpos[b] + d.xmat[b].reshape(3, 3) @ np.asarray(p_B, dtype=float)
                mujoco.mj_applyFT(m, d, np.asarray(f_W, dtype=float), np.zeros(3), point, b,
                                  d.qfrc_applied)  # fmt: skip
        mujoco.mj_step2(m, d)
