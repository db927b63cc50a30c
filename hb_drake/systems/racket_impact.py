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

    def _calc_step_hit(self, context, value) -> None:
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
