"""RacketImpact: the racket-shuttle impact in the Drake diagram, as an applied force.

The engines' contact does not resolve racket-shuttle pairs (the MJCF's collision bits exclude
them); this system applies the shared string-bed model of ``hb_drake.physics.impact`` instead.
At every physics step it reads the racket's and the shuttle's pose and spatial velocity from the
plant, predicts the swept hit over the NEXT step (``predict_step_hit``) and, when there is one,
outputs a force on the shuttle for that step,

    F = m ((v_out - v)/dt - g + k |v| v)              (``impact_force_N``)

so that the discrete plant's step v1 = v + dt (F/m + g + a_drag(v)) ends at exactly v_out when
``drag_k_per_m`` equals the k that the aerodynamics system applies on the same step: a numeric
parameter (default 0, ``set_drag_k``), overridden while the optional input port
``drag_k_per_m`` is connected (wire ServeMachine's ``drag_k_per_m`` output to both this and
ShuttleAerodynamics). With k left at 0 the step ends at v_out + dt a_drag(v): at most
0.2 1/m * (30 m/s)^2 * 1 ms = 0.18 m/s, i.e. < 1 % of the exit speed; ``tests`` measure both.

Wiring (plant discrete at time step dt):

    plant.get_body_poses_output_port()                 -> "body_poses"
    plant.get_body_spatial_velocities_output_port()    -> "body_spatial_velocities"
    "spatial_forces" + ShuttleAerodynamics' forces -> ExternallyAppliedSpatialForceMultiplexer(2)
        -> plant.get_applied_spatial_force_input_port()

"spatial_forces" is direct feedthrough from the plant's pose/velocity outputs (which depend on
the plant's state only), so there is no algebraic loop. The plant samples it at the start of
each step, which is when the prediction is made.

The "hit" output (``RACKET_HIT_FIELDS``, a namedview ``RacketHit``) latches the most recent hit:
    count            hits applied so far (consumers detect a new hit by a change of count)
    active           1 if the latest periodic update (at time t_update) found a hit for the step
                     [t_update, t_update + dt] (the step the force acts on), else 0
    t_s              contact time (s): t_update + s dt
    side             +1 forehand face (+z_R), -1 backhand face
    p_WS_{x,y,z}     shuttle centre at contact (m, world)
    n_W_{x,y,z}      face normal toward the shuttle's side (world)
    v_C_W_{x,y,z}    racket string-bed point velocity at contact (m/s, world)
    v_in_W_{x,y,z}   shuttle velocity before the impact (m/s, world)
    v_out_W_{x,y,z}  shuttle velocity after the impact (m/s, world)
All zero before the first hit.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.containers import namedview
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import ExternallyAppliedSpatialForce, MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from hb_drake.physics.impact import (
    StringBedParams, default_string_bed_params, impact_force_N, predict_step_hit,
)  # fmt: skip
from hb_drake.systems.robot_state_layout import RobotStateLayout

RACKET_HIT_FIELDS = (
    "count", "active", "t_s", "side",
    "p_WS_x", "p_WS_y", "p_WS_z",
    "n_W_x", "n_W_y", "n_W_z",
    "v_C_W_x", "v_C_W_y", "v_C_W_z",
    "v_in_W_x", "v_in_W_y", "v_in_W_z",
    "v_out_W_x", "v_out_W_y", "v_out_W_z",
)  # fmt: skip
RacketHit = namedview("RacketHit", RACKET_HIT_FIELDS)


class RacketImpact(LeafSystem):
    """Applies the string-bed impact on the shuttle (see the module docstring).

    Args:
        plant: the finalized, discrete MultibodyPlant holding the racket and the shuttle.
        handles: ``G1PlantHandles`` from ``add_g1_racket`` (``.racket``, ``.shuttle``).
        params: the string-bed parameters; ``default_string_bed_params(config)`` when None.
        config: ``HbConfig`` used for the default parameters (default config when None).
    """

    def __init__(self, plant: MultibodyPlant, handles, params: StringBedParams | None = None,
                 config=None) -> None:  # fmt: skip
        super().__init__()
        if not plant.is_finalized():
            raise RuntimeError("RacketImpact: finalize the plant first")
        if plant.time_step() <= 0.0:
            raise ValueError("RacketImpact: the plant must be discrete (the impulse is sized "
                             "for one time step)")  # fmt: skip
        self._params = params if params is not None else default_string_bed_params(config)
        self._dt_s = float(plant.time_step())
        self._racket_index = handles.racket.index()
        self._shuttle_index = handles.shuttle.index()
        self._shuttle_mass_kg = float(handles.shuttle.default_mass())
        self._gravity_W = np.array(plant.gravity_field().gravity_vector(), dtype=float)

        self._body_poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self._body_velocities = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([SpatialVelocity()]))
        # Optional broad phase on the instance state vector (cheap to read from Python, unlike
        # the all-body lists): the racket origin is within ``_reach_from_pelvis_m`` of the
        # pelvis origin for any joint angles, so a shuttle farther than that plus one step of
        # the bounded relative motion cannot be hit, and the body lists are not read at all.
        layout = RobotStateLayout.from_plant(plant, handles)
        self._x_p_WS = [int(i) for i in layout.shuttle_p_W]
        self._x_v_WS = [int(i) for i in layout.shuttle_v_W]
        self._x_p_WB = [int(i) for i in layout.p_WB]
        self._x_v_WB = [int(i) for i in layout.v_WB_W]
        self._x_w_WB = [int(i) for i in layout.w_WB_W]
        self._x_qdot = layout.joint_v
        self._reach_from_pelvis_m = chain_length_bound_m(plant, handles.pelvis, handles.racket)
        self._instance_state = self.DeclareVectorInputPort("instance_state", layout.state_size)
        self._drag_k_index = self.DeclareNumericParameter(BasicVector([0.0]))
        self._drag_k_input = self.DeclareVectorInputPort("drag_k_per_m", 1)
        # The prediction is computed once per step (cached on the inputs) and shared by the
        # force output and the hit record.
        self._step_hit = self.DeclareCacheEntry(
            "predicted step hit", ValueProducer(allocate=lambda: AbstractValue.Make(_NoHit()),
                                                calc=self._calc_step_hit),
            {self.all_input_ports_ticket()})  # fmt: skip
        self._hit_state = self.DeclareDiscreteState(len(RACKET_HIT_FIELDS))
        # An unrestricted (not discrete) update on purpose: with use_sampled_output_ports (the
        # MultibodyPlantConfig default) the plant steps in an unrestricted update, and Drake runs
        # unrestricted updates before discrete ones; as an unrestricted update this record reads
        # the same pre-step state as the plant's step in both plant modes (tests check both).
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._dt_s, 0.0, self._update_hit)
        # The same update on demand (unit tests: CalcForcedUnrestrictedUpdate).
        self.DeclareForcedUnrestrictedUpdateEvent(self._update_hit)
        self._forces = self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_forces)  # fmt: skip
        self._hit = self.DeclareStateOutputPort("hit", self._hit_state)

    @property
    def params(self) -> StringBedParams:
        return self._params

    def set_drag_k(self, context, k_per_m: float) -> None:
        """Set the drag k (1/m) the aerodynamics applies, so the impulse cancels its step."""
        context.get_mutable_numeric_parameter(self._drag_k_index).SetAtIndex(0, float(k_per_m))

    def _far_from_robot(self, context) -> bool:
        """True when the shuttle provably cannot reach the string bed this step (the instance
        state broad phase; False when ``instance_state`` is unconnected). It is implied by the
        narrow check below being false: |p_WS - p_WR| >= |p_WS - p_WB| - L and the bound on the
        racket's travel is at least the one used there, so results are unchanged."""
        if not self._instance_state.HasValue(context):
            return False
        x = self._instance_state.Eval(context)
        p_S, v_S = x[self._x_p_WS], x[self._x_v_WS]
        p_B, v_B, w_B = x[self._x_p_WB], x[self._x_v_WB], x[self._x_w_WB]
        d_SB = math.sqrt((p_S[0] - p_B[0]) ** 2 + (p_S[1] - p_B[1]) ** 2
                         + (p_S[2] - p_B[2]) ** 2)  # fmt: skip
        L = self._reach_from_pelvis_m
        reach = self._params.net_radius_m + self._params.net_half_thickness_m + \
            self._params.shuttle_radius_m
        # |w_WR| <= |w_WB| + sum |qdot|; |v_WR| <= |v_WB| + (|w_WB| + sum |qdot|) L.
        w_bound = math.sqrt(w_B[0] ** 2 + w_B[1] ** 2 + w_B[2] ** 2) + \
            float(np.abs(x[self._x_qdot]).sum())
        v_bound = math.sqrt(v_B[0] ** 2 + v_B[1] ** 2 + v_B[2] ** 2) + w_bound * L
        travel = self._dt_s * (math.sqrt(v_S[0] ** 2 + v_S[1] ** 2 + v_S[2] ** 2) + v_bound
                               + w_bound * reach)  # fmt: skip
        # 1e-6 m over the narrow check's 1e-3 m margin absorbs rounding differences.
        return d_SB - L > reach + travel + 1e-3 + 1e-6

    def _calc_step_hit(self, context, value) -> None:
        if self._far_from_robot(context):
            value.set_value(_NoHit())
            return
        poses = self._body_poses.Eval(context)
        vels = self._body_velocities.Eval(context)
        X_WR = poses[int(self._racket_index)]
        V_WR = vels[int(self._racket_index)]
        p_WS = poses[int(self._shuttle_index)].translation()
        v_WS = vels[int(self._shuttle_index)].translational()
        p_WR = X_WR.translation()
        w, v_R = V_WR.rotational(), V_WR.translational()
        # Cheap rejection first (nearly every step): the shuttle centre cannot reach the
        # string-bed slab within one step from this far away.
        reach = self._params.net_radius_m + self._params.net_half_thickness_m + \
            self._params.shuttle_radius_m
        travel = self._dt_s * (np.linalg.norm(v_WS) + np.linalg.norm(v_R)
                               + np.linalg.norm(w) * reach)  # fmt: skip
        if np.linalg.norm(p_WS - p_WR) > reach + travel + 1e-3:
            value.set_value(_NoHit())
            return
        hit = predict_step_hit(X_WR.rotation().matrix(), p_WR, w, v_R, p_WS, v_WS,
                               self._dt_s, self._params)  # fmt: skip
        value.set_value(hit if bool(hit.hit) else _NoHit())

    def _predict(self, context):
        return self._step_hit.Eval(context)

    def _calc_forces(self, context, output) -> None:
        hit = self._predict(context)
        if not bool(hit.hit):
            output.set_value([])
            return
        if self._drag_k_input.HasValue(context):
            k = float(self._drag_k_input.Eval(context)[0])
        else:
            k = context.get_numeric_parameter(self._drag_k_index).GetAtIndex(0)
        f_W = impact_force_N(hit.v_in_W_mps, hit.v_out_W_mps, self._shuttle_mass_kg,
                             self._dt_s, k, self._gravity_W)  # fmt: skip
        force = ExternallyAppliedSpatialForce()
        force.body_index = self._shuttle_index
        force.p_BoBq_B = np.zeros(3)
        force.F_Bq_W = SpatialForce(tau=np.zeros(3), f=f_W)
        output.set_value([force])

    def _update_hit(self, context, state) -> None:
        hit = self._predict(context)
        record = RacketHit(
            state.get_mutable_discrete_state(self._hit_state).get_mutable_value())
        if not bool(hit.hit):
            record.active = 0.0
            return
        record.count = record.count + 1.0
        record.active = 1.0
        record.t_s = context.get_time() + float(hit.s) * self._dt_s
        record.side = float(hit.side)
        record.p_WS_x, record.p_WS_y, record.p_WS_z = hit.p_WS_m
        record.n_W_x, record.n_W_y, record.n_W_z = hit.n_W
        record.v_C_W_x, record.v_C_W_y, record.v_C_W_z = hit.v_C_W_mps
        record.v_in_W_x, record.v_in_W_y, record.v_in_W_z = hit.v_in_W_mps
        record.v_out_W_x, record.v_out_W_y, record.v_out_W_z = hit.v_out_W_mps


class _NoHit:
    """The cached prediction when the string bed is not hit this step."""

    hit = False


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
