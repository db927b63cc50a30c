"""RacketImpact: the racket-shuttle impact in the Drake diagram, as an applied force.

The engines' contact does not resolve racket-shuttle pairs (the MJCF's collision bits exclude
them); this system applies the shared string-bed model of ``hb_drake.physics.impact`` instead.
After every physics step it reads the racket's and the shuttle's pose and spatial velocity from
the plant, predicts the swept hit over the NEXT step (``predict_step_hit``) and, when there is
one, arms a force on the shuttle for that step,

    F = m ((v_out - v)/dt - g + k |v| v)              (``impact_force_N``)

so that the discrete plant's step v1 = v + dt (F/m + g + a_drag(v)) ends at exactly v_out when
``drag_k_per_m`` equals the k that the aerodynamics system applies on the same step: a numeric
parameter (default 0, ``set_drag_k``), overridden while the optional input port
``drag_k_per_m`` is connected (wire ServeMachine's ``drag_k_per_m`` output to both this and
ShuttleAerodynamics). With k left at 0 the step ends at v_out + dt a_drag(v): at most
0.2 1/m * (30 m/s)^2 * 1 ms = 0.18 m/s, i.e. < 1 % of the exit speed; ``tests`` measure both.
A window of W > 1 steps (below) also flies the shuttle with this k, so there it must be the
drag's k.

Timing: the plant must have sampled output ports (``MultibodyPlantConfig.
use_sampled_output_ports``, the default). It then steps in an unrestricted update, and the
Simulator handles unrestricted updates before discrete ones at the same event time, so this
system's periodic discrete update at t sees the plant's state x(t + dt) just computed. Every
``check_period_s`` = W dt it predicts the W coming steps [t + dt, t + (W + 1) dt]: the shuttle
by the plant's own step law (v' = v + dt (g - k|v|v), p' = p + dt v': exact), the racket from
its current spatial velocity and, when ``body_spatial_accelerations`` is connected, its
acceleration over the last step (without it a swing's ~100 m/s^2 would make the racket up to
0.4 m/s slow at the end of a 4 ms extrapolation, ~10 % of a stroke's speed; with it what is left
is the jerk term, ~0.02 m/s); the first hit's force and step start time go to the
``armed_force`` output, which ``hb_drake.systems.impact_gate.make_impact_gate`` (C++) applies on
exactly that step. The next update (which sees the result) publishes the hit on the "hit"
output. W = 1 (the default) is the exact per-step test.

Why not a Python update at every 1 kHz step: a Python call inside the simulation costs 20-60 us
(cold caches after the plant's C++ step, measured by ``benchmarks.rally_rtf``), and the impact
was the only 1 kHz Python system left; the rally runs it at W = 5 (``rally.impact_check_period_s``).
Whoever changes the plant's state between ``AdvanceTo`` calls (a serve launch) calls
``disarm(context)``: a force armed from the old state must not act on the new one.

Wiring (plant discrete at time step dt; ``hb_drake.diagrams.shuttle_physics`` does all of it):

    plant.get_state_output_port(robot instance)        -> "instance_state"
    ServeMachine "drag_k_per_m"                        -> "drag_k_per_m" (optional)
    "armed_force" -> make_impact_gate -> (+ ShuttleAerodynamics') -> Adder
        -> plant.get_applied_generalized_force_input_port()

The "hit" output (``RACKET_HIT_FIELDS``, a namedview ``RacketHit``) latches the most recent hit
whose step the plant has taken:
    count            hits applied so far (consumers detect a new hit by a change of count)
    active           1 if the plant's latest step applied a hit, else 0
    t_s              contact time (s) within that step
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
from pydrake.multibody.math import SpatialAcceleration
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from hb_drake.kinematics.chain_length import chain_length_bound_m
from hb_drake.models.string_bed import StringBedParams, default_string_bed_params
from hb_drake.physics.impact import impact_force_N, predict_step_hit, rotation_step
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

# Bound (m/s^2) on the racket origin's acceleration used by the window's broad phase: ten times
# a hard swing's (~100 m/s^2 measured at the racket in the rally); costs 12 mm of margin at 5 ms.
_RACKET_ACCEL_BOUND_MPS2 = 1000.0


class RacketImpact(LeafSystem):
    """Applies the string-bed impact on the shuttle (see the module docstring).

    Args:
        plant: the finalized, discrete MultibodyPlant holding the racket and the shuttle.
        handles: ``G1PlantHandles`` from ``add_g1_racket`` (``.racket``, ``.shuttle``).
        params: the string-bed parameters; ``default_string_bed_params(config)`` when None.
        config: ``HbConfig`` used for the default parameters (default config when None).
        check_period_s: prediction period W dt (a whole number of plant steps); one step
            (the exact per-step check) when None.
    """

    def __init__(self, plant: MultibodyPlant, handles, params: StringBedParams | None = None,
                 config=None, check_period_s: float | None = None) -> None:  # fmt: skip
        super().__init__()
        if not plant.is_finalized():
            raise RuntimeError("RacketImpact: finalize the plant first")
        if plant.time_step() <= 0.0:
            raise ValueError("RacketImpact: the plant must be discrete (the impulse is sized "
                             "for one time step)")  # fmt: skip
        if not plant.has_sampled_output_ports():
            raise ValueError("RacketImpact: the plant must have sampled output ports "
                             "(MultibodyPlantConfig.use_sampled_output_ports = True, the "
                             "default): the update reads the state each step produced")  # fmt: skip
        self._params = params if params is not None else default_string_bed_params(config)
        self._dt_s = float(plant.time_step())
        # How close (m) the shuttle centre must come to the racket origin to touch the bed.
        p = self._params
        self._reach_m = p.net_radius_m + p.net_half_thickness_m + p.shuttle_radius_m
        period = self._dt_s if check_period_s is None else float(check_period_s)
        steps = period / self._dt_s
        if not (steps >= 1.0 - 1e-9 and abs(steps - round(steps)) < 1e-9):
            raise ValueError(f"RacketImpact: check_period_s ({period}) must be a whole number "
                             f"(>= 1) of plant steps ({self._dt_s} s)")  # fmt: skip
        self._window = int(round(steps))
        self._substeps = np.arange(self._window, dtype=float)
        self._shuttle_mass_kg = float(handles.shuttle.default_mass())
        self._gravity_W = np.array(plant.gravity_field().gravity_vector(), dtype=float)

        # Everything is read from the instance state vector (the robot and the shuttle share
        # the instance): the broad phase below needs only the pelvis, the shuttle and the joint
        # speeds, and the near steps get the racket's pose and velocity by forward kinematics
        # on a scratch plant context (the pattern of Drake's MultibodyPositionToGeometryPose;
        # it holds no state between updates). Reading the all-body pose/velocity list ports
        # instead costs ~100 us a step from Python, 5x the kinematics.
        self._plant = plant
        self._instance = handles.model_instance
        self._racket = handles.racket
        self._scratch = plant.CreateDefaultContext()
        layout = RobotStateLayout.from_plant(plant, handles)
        self._x_p_WS = [int(i) for i in layout.shuttle_p_W]
        self._x_v_WS = [int(i) for i in layout.shuttle_v_W]
        # The broad phase's reads, one gather: shuttle p, v, then pelvis p, v, w (3 each).
        self._x_far = np.concatenate([layout.shuttle_p_W, layout.shuttle_v_W, layout.p_WB,
                                      layout.v_WB_W, layout.w_WB_W]).astype(int)
        self._x_qdot = layout.joint_v
        # The racket origin is within this of the pelvis origin for any joint angles.
        self._reach_from_pelvis_m = chain_length_bound_m(plant, handles.pelvis, handles.racket)
        self._instance_state = self.DeclareVectorInputPort("instance_state", layout.state_size)
        self._racket_index = int(handles.racket.index())
        self._accelerations = self.DeclareAbstractInputPort(
            "body_spatial_accelerations", AbstractValue.Make([SpatialAcceleration()]))
        self._drag_k_index = self.DeclareNumericParameter(BasicVector([0.0]))
        self._drag_k_input = self.DeclareVectorInputPort("drag_k_per_m", 1)
        # The hit armed for the coming step, and the one published once that step has run.
        self._armed_state = self.DeclareDiscreteState(len(RACKET_HIT_FIELDS))
        self._hit_state = self.DeclareDiscreteState(len(RACKET_HIT_FIELDS))
        # [t_on_s, F_W (3)]: the step start time the force acts on (-1: none), the force (N, W).
        self._force_state = self.DeclareDiscreteState(np.array([-1.0, 0.0, 0.0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(self._window * self._dt_s, 0.0, self._update)
        # The same update on demand (unit tests: CalcForcedDiscreteVariableUpdate).
        self.DeclareForcedDiscreteUpdateEvent(self._update)
        self._hit = self.DeclareStateOutputPort("hit", self._hit_state)
        self._force = self.DeclareStateOutputPort("armed_force", self._force_state)

    @property
    def params(self) -> StringBedParams:
        return self._params

    def disarm(self, context) -> None:
        """Drop a force armed from the plant's previous state (call it after changing the
        plant's state between ``AdvanceTo`` calls, e.g. a serve launch); the published hit
        record is kept."""
        context.get_mutable_discrete_state(self._force_state).SetFromVector([-1.0, 0.0, 0.0, 0.0])
        # The armed record back to the published one: the dropped hit is not counted.
        published = context.get_discrete_state(self._hit_state).get_value().copy()
        published[RACKET_HIT_FIELDS.index("active")] = 0.0
        context.get_mutable_discrete_state(self._armed_state).SetFromVector(published)

    def set_drag_k(self, context, k_per_m: float) -> None:
        """Set the drag k (1/m) the aerodynamics applies, so the impulse cancels its step."""
        context.get_mutable_numeric_parameter(self._drag_k_index).SetAtIndex(0, float(k_per_m))

    def _far_from_robot(self, x, k_per_m: float = 0.0) -> bool:
        """True when the shuttle provably cannot reach the string bed in the coming window,
        from the instance state ``x`` alone. It is implied by the narrow check below being
        false: |p_WS - p_WR| >= |p_WS - p_WB| - L and the bound on the racket's travel is at
        least the one used there, so results are unchanged."""
        (sx, sy, sz, svx, svy, svz, bx, by, bz, bvx, bvy, bvz, wx, wy,
         wz) = x[self._x_far].tolist()  # fmt: skip
        d_SB = math.sqrt((sx - bx) ** 2 + (sy - by) ** 2 + (sz - bz) ** 2)
        L = self._reach_from_pelvis_m
        reach = self._reach_m
        # |w_WR| <= |w_WB| + sum |qdot|; |v_WR| <= |v_WB| + (|w_WB| + sum |qdot|) L.
        w_bound = math.sqrt(wx ** 2 + wy ** 2 + wz ** 2) + float(np.abs(x[self._x_qdot]).sum())
        v_bound = math.sqrt(bvx ** 2 + bvy ** 2 + bvz ** 2) + w_bound * L
        T = self._window * self._dt_s
        speed = math.sqrt(svx ** 2 + svy ** 2 + svz ** 2)
        # The shuttle's own speed change over the window (gravity + drag) and the racket's
        # (an acceleration bound far above a swing's ~100 m/s^2) on top.
        travel = T * (speed + v_bound + w_bound * reach) + T * T * (
            9.81 + k_per_m * speed ** 2 + _RACKET_ACCEL_BOUND_MPS2)
        # 1e-6 m over the narrow check's 1e-3 m margin absorbs rounding differences.
        return d_SB - L > reach + travel + 1e-3 + 1e-6

    def next_step_hit(self, context):
        """The first swept hit over the coming window of W steps from the input state, as
        (step index j in 0..W-1, ``StepHit`` of that step), or (None, an object with
        ``hit = False``). The shuttle follows the plant's step law, the racket its current
        spatial velocity and acceleration (the module docstring)."""
        x = self._instance_state.Eval(context)
        k = self._drag_k(context)
        if self._far_from_robot(x, k):
            return None, _NO_HIT
        plant, scratch, h = self._plant, self._scratch, self._dt_s
        plant.SetPositionsAndVelocities(scratch, self._instance, x)
        X_WR = plant.EvalBodyPoseInWorld(scratch, self._racket)
        V_WR = plant.EvalBodySpatialVelocityInWorld(scratch, self._racket)
        p_WS, v_WS = np.array(x[self._x_p_WS]), np.array(x[self._x_v_WS])
        p_WR, R_WR = X_WR.translation(), X_WR.rotation().matrix()
        w, v_R = V_WR.rotational(), V_WR.translational()
        W = self._window
        if W == 1:
            p_S, v_S = p_WS[None], v_WS[None]
        else:
            p_S, v_S = np.empty((W, 3)), np.empty((W, 3))
            p_S[0], v_S[0] = p_WS, v_WS
            for j in range(1, W):  # the plant's step law for a free body under drag
                v = v_S[j - 1]
                v_S[j] = v + h * (self._gravity_W - k * math.sqrt(v @ v) * v)
                p_S[j] = p_S[j - 1] + h * v_S[j]
        tau = h * self._substeps
        if W > 1 and self._accelerations.HasValue(context):
            A_WR = self._accelerations.Eval(context)[self._racket_index]
            alpha, a_R = A_WR.rotational(), A_WR.translational()
        else:
            alpha, a_R = np.zeros(3), np.zeros(3)
        t_col = tau[:, None]
        p_R = p_WR + t_col * v_R + 0.5 * t_col**2 * a_R
        v_R = v_R + t_col * a_R  # (W, 3): each sub-step's racket velocity
        w = w + t_col * alpha
        # Cheap rejection first: no sub-step's shuttle centre can reach the string-bed slab.
        reach = self._reach_m
        travel = h * (_row_norms(v_S) + _row_norms(v_R) + _row_norms(w) * reach)
        near = _row_norms(p_S - p_R) <= reach + travel + 1e-3
        if not near.any():
            return None, _NO_HIT
        # Orientation after tau at constant angular acceleration: the rotation vector
        # w0 tau + alpha tau^2 / 2 (its non-commuting part is third order in tau).
        R = rotation_step(w - 0.5 * t_col * alpha, tau) @ R_WR if W > 1 else R_WR[None]
        hits = predict_step_hit(R, p_R, w, v_R, p_S, v_S, h, self._params)
        first = np.flatnonzero(np.asarray(hits.hit) & near)
        if len(first) == 0:
            return None, _NO_HIT
        j = int(first[0])
        return j, _Hit(hits, j)

    def _drag_k(self, context) -> float:
        if self._drag_k_input.HasValue(context):
            return float(self._drag_k_input.Eval(context)[0])
        return float(context.get_numeric_parameter(self._drag_k_index).GetAtIndex(0))

    def _update(self, context, discrete_state) -> None:
        armed_vec = discrete_state.get_mutable_vector(self._armed_state)
        armed = RacketHit(armed_vec.get_mutable_value())
        published = discrete_state.get_mutable_vector(self._hit_state)
        # The step the last update armed has run by now: publish its record. (Both latch the
        # same last hit, so only the active flags can differ.)
        if armed.active != 0.0 or published.GetAtIndex(1) != 0.0:
            published.SetFromVector(armed_vec.get_value())
        j, hit = self.next_step_hit(context)
        force = discrete_state.get_mutable_vector(self._force_state)
        if not bool(hit.hit):
            if armed.active != 0.0:
                armed.active = 0.0
                force.SetFromVector([-1.0, 0.0, 0.0, 0.0])
            return
        f_W = impact_force_N(hit.v_in_W_mps, hit.v_out_W_mps, self._shuttle_mass_kg,
                             self._dt_s, self._drag_k(context), self._gravity_W)  # fmt: skip
        # The inputs hold x(t + dt) (module docstring): sub-step j starts at t + (1 + j) dt.
        t_on = context.get_time() + (1 + j) * self._dt_s
        force.SetFromVector([t_on, *f_W])
        armed.count = armed.count + 1.0
        armed.active = 1.0
        armed.t_s = t_on + float(hit.s) * self._dt_s
        armed.side = float(hit.side)
        armed.p_WS_x, armed.p_WS_y, armed.p_WS_z = hit.p_WS_m
        armed.n_W_x, armed.n_W_y, armed.n_W_z = hit.n_W
        armed.v_C_W_x, armed.v_C_W_y, armed.v_C_W_z = hit.v_C_W_mps
        armed.v_in_W_x, armed.v_in_W_y, armed.v_in_W_z = hit.v_in_W_mps
        armed.v_out_W_x, armed.v_out_W_y, armed.v_out_W_z = hit.v_out_W_mps


def _row_norms(a: np.ndarray) -> np.ndarray:
    """|a_i| per row of a (W, 3): np.linalg.norm(a, axis=1)'s own formula, without its
    wrapper (which costs more than the arithmetic on a few rows)."""
    return np.sqrt(np.add.reduce(a * a, axis=1))


class _Hit:
    """Sub-step ``j`` of a batched ``StepHit`` (the fields the update reads)."""

    hit = True

    def __init__(self, hits, j: int):
        self.s, self.side = hits.s[j], hits.side[j]
        self.p_WS_m, self.n_W, self.v_C_W_mps = hits.p_WS_m[j], hits.n_W[j], hits.v_C_W_mps[j]
        self.v_in_W_mps, self.v_out_W_mps = hits.v_in_W_mps[j], hits.v_out_W_mps[j]


class _NoHit:
    """The prediction when the string bed is not hit this step."""

    hit = False


_NO_HIT = _NoHit()
