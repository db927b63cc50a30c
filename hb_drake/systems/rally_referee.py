"""RallyReferee: judges every serve (first racket contact, net clearance, landing, stroke class,
falls) and keeps the running success metrics.

Definitions (each serve is judged once; ``serves`` counts judged serves):
  - first racket contact: the first new hit on RacketImpact's latched "hit" output after the
    serve's launch (later hits of the same serve are ignored).
  - stroke at first contact: J (jump) if neither foot touches the floor at that instant; else F
    (forehand) if the shuttle met the +z_R face, B (backhand) if the -z_R face. The record
    also keeps that hit's speeds: the racket's string-bed point and the shuttle's exit.
  - net clearance: the return's first crossing of x = 0 (toward +x) with the shuttle centre at
    or above ``court.net_height_m`` and |y| <= ``court.net_half_width_m``.
  - landing: the shuttle centre within ``landing_tolerance_m`` of its contact radius above the
    floor; in the region when ``CourtGeometry.in_landing_region(x, y)`` (singles, 6.7 x 5.18 m).
  - outcome codes (``Outcome``) and strokes: ``hb_drake.systems.rally_outcomes``.
  - fall: the pelvis below ``pelvis_min_height_m`` or a floor contact of any robot body other
    than the feet (and the racket); counted once per onset. A fall after contact does not change
    the serve's outcome (the record's ``fell`` flag says so).
  - a return still in flight when the next serve is launched (serves come every 1.5-2.0 s, one
    shuttle body) is finished by the step law's fast model from the state one referee period
    before the launch (``hb_drake.physics.flight``); its record has ``predicted = 1``.
Metrics (``metrics`` port): ``hb_drake.systems.rally_outcomes`` (``compute_metrics``; sr,
  hits, falls, ac and their definitions).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.containers import namedview
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem

from hb_drake.physics.flight import fast_step_xyz
from hb_drake.physics.serves import SERVE_RECORD_SIZE, ServeRecordView
from hb_drake.systems.floor_contacts import floor_contacts
from hb_drake.systems.plain_scalars import plain_scalars
from hb_drake.systems.racket_impact import RACKET_HIT_FIELDS
from hb_drake.systems.rally_outcomes import (
    METRICS_SIZE, STREAK_CAP, MetricsView, Outcome, ServeOutcome, Stroke,
    average_consecutive_hits, classify_return, compute_metrics,
)  # fmt: skip
from hb_drake.systems.robot_state_layout import RobotStateLayout

# The judging vocabulary lives in rally_outcomes (and floor_contacts); its names stay importable
# from here, where the rally's callers have always found them.
__all__ = ["METRICS_SIZE", "STREAK_CAP", "MetricsView", "Outcome", "RallyReferee", "ServeOutcome",
           "Stroke", "average_consecutive_hits", "classify_return", "compute_metrics",
           "floor_contacts"]  # fmt: skip

_TrackView = namedview("RefereeTrack", [
    "serve_index", "serve_t_s", "phase", "hit_count_seen", "contact_t_s", "stroke",
    "net_cleared", "net_checked", "fell", "fallen", "falls",
    "prev_valid", "prev_t_s", "prev_px", "prev_py", "prev_pz", "prev_vx", "prev_vy", "prev_vz",
    "k_per_m", "n_outcomes", "racket_speed_mps", "exit_speed_mps",
])  # fmt: skip
_Track = plain_scalars(_TrackView)  # the update's working copy (~50 field reads/writes)
# Phases of the current serve.
_IDLE, _INCOMING, _RETURNED = 0.0, 1.0, 2.0
_OUTCOME_FIELDS = ("serve_index", "serve_t_s", "contact_t_s", "outcome", "stroke", "land_x",
                   "land_y", "fell", "predicted", "racket_speed_mps", "exit_speed_mps")  # fmt: skip
_NO = len(_OUTCOME_FIELDS)


class RallyReferee(LeafSystem):
    """Per-serve judging and running metrics (see the module docstring for the definitions).

    Input ports:
        body_poses (abstract list[RigidTransform]): ``plant.get_body_poses_output_port()``.
        body_spatial_velocities (abstract list[SpatialVelocity]):
            ``plant.get_body_spatial_velocities_output_port()``.
        contact_results (abstract ContactResults): ``plant.get_contact_results_output_port()``.
        serve_record (14): ServeMachine's ``serve_record`` (a new serve_index starts a serve).
        racket_hit (19): RacketImpact's ``hit`` (latched; a new ``count`` is a new hit;
            ``side`` +1 forehand face).
        instance_state (optional, [q_i, v_i] of the robot's model instance):
            ``plant.get_state_output_port(handles.model_instance)``. When connected, the shuttle
            position / velocity and the pelvis height are read from it (the same numbers as the
            body ports give, see ``RobotStateLayout``) and ``body_poses`` /
            ``body_spatial_velocities`` may stay unconnected: reading the all-body lists from
            Python costs ~30-46 us per Eval, this vector ~5 us.

    Output ports:
        outcomes (abstract list[ServeOutcome]): every judged serve, in order.
        metrics (9): ``MetricsView``: serves, hits, successes, sr, sr_f, sr_b, sr_j, ac, falls.

    State (discrete, in the Context): the current serve's tracking and a table of up to
    ``max_serves`` outcomes. A periodic discrete update at ``period_s`` (the physics step by
    default, so contacts and crossings are seen at the step they happen). A coarser period
    (the rally uses 5 ms: a 1 kHz discrete update costs more than the judging) keeps the contact
    time (latched with the hit) and the net crossing (interpolated); the stroke's foot check, a
    fall onset and the landing point are then taken at the first tick at or after the event
    (landing xy within |v| * period of the 1 ms one; two hits within one period: the later).
    """

    def __init__(self, plant, handles, court, shuttle_radius_m: float, *,
                 pelvis_min_height_m: float, period_s: float = 1e-3,
                 floor_contact_height_m: float = 0.05, landing_tolerance_m: float = 0.005,
                 max_serves: int = 2000):  # fmt: skip
        """Args:
            plant: the finalized MultibodyPlant; handles: ``G1PlantHandles``.
            court: ``CourtGeometry``; shuttle_radius_m: the shuttle's contact radius (m).
            pelvis_min_height_m: pelvis origin below this is a fall (standing: ~0.78 m);
                ``config.robot.fall_pelvis_height_m``.
            period_s: judging period (s).
            floor_contact_height_m: contacts with the world below this height are the floor's.
            landing_tolerance_m: landed when z <= shuttle radius + this.
            max_serves: capacity of the outcome table (more raises a clear error).
        """
        super().__init__()
        self._court = court
        self._r = float(shuttle_radius_m)
        self._period_s = float(period_s)
        self._pelvis_min = float(pelvis_min_height_m)
        self._floor_h = float(floor_contact_height_m)
        self._land_z = self._r + float(landing_tolerance_m)
        self._cap = int(max_serves)
        self._shuttle = int(handles.shuttle.index())
        self._pelvis = int(handles.pelvis.index())
        self._feet = tuple(int(f.index()) for f in handles.feet)
        self._world = int(plant.world_body().index())
        excluded = {self._shuttle, int(handles.racket.index())}
        self._robot = frozenset(int(i) for i in plant.GetBodyIndices(handles.model_instance)
                                if int(i) not in excluded)  # fmt: skip
        self._geometry_body = {}
        for i in range(plant.num_bodies()):
            body = plant.get_body(type(handles.shuttle.index())(i))
            for gid in plant.GetCollisionGeometriesForBody(body):
                self._geometry_body[gid] = i

        self._poses = self.DeclareAbstractInputPort("body_poses",
                                                    AbstractValue.Make([RigidTransform()]))
        self._velocities = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([SpatialVelocity()]))
        self._contacts = self.DeclareAbstractInputPort("contact_results",
                                                       AbstractValue.Make(ContactResults()))
        self._serve = self.DeclareVectorInputPort("serve_record", SERVE_RECORD_SIZE)
        self._hit = self.DeclareVectorInputPort("racket_hit", len(RACKET_HIT_FIELDS))
        # Offsets into the serve_record and racket_hit vectors: the update reads 3 + 3 fields,
        # a namedview wrapper per port and tick cost more than the reads.
        serve_fields = list(ServeRecordView.get_fields())
        self._i_serve = tuple(serve_fields.index(f) for f in ("serve_index", "t_s", "k_per_m"))
        self._i_hit = tuple(RACKET_HIT_FIELDS.index(f) for f in ("count", "t_s", "side"))
        self._i_hit_v = tuple(RACKET_HIT_FIELDS.index(f) for f in (
            "v_C_W_x", "v_C_W_y", "v_C_W_z", "v_out_W_x", "v_out_W_y", "v_out_W_z"))
        layout = RobotStateLayout.from_plant(plant, handles)
        self._x_shuttle_p = [int(i) for i in layout.shuttle_p_W]
        self._x_shuttle_v = [int(i) for i in layout.shuttle_v_W]
        self._x_pelvis_z = int(layout.p_WB[2])
        self._instance_state = self.DeclareVectorInputPort("instance_state", layout.state_size)
        x0 = _TrackView(np.zeros(len(_TrackView.get_fields())))
        x0.serve_index = -1
        x0.racket_speed_mps = x0.exit_speed_mps = -1.0
        self._track = self.DeclareDiscreteState(x0[:])
        self._table = self.DeclareDiscreteState(self._cap * _NO)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period_s, 0.0, self._update)
        xd = {self.xd_ticket()}
        self.DeclareAbstractOutputPort("outcomes", lambda: AbstractValue.Make([]),
                                       self._calc_outcomes, prerequisites_of_calc=xd)  # fmt: skip
        self.DeclareVectorOutputPort("metrics", BasicVector(METRICS_SIZE), self._calc_metrics,
                                     prerequisites_of_calc=xd)  # fmt: skip

    # ---- judging ----------------------------------------------------------------------------

    def _record(self, s, table, outcome: Outcome, land_xy=(0.0, 0.0), predicted=False) -> None:
        n = int(s.n_outcomes)
        if n >= self._cap:
            raise RuntimeError(f"RallyReferee: more than max_serves={self._cap} serves; "
                               "construct it with a larger max_serves")  # fmt: skip
        table[n] = [s.serve_index, s.serve_t_s, s.contact_t_s, int(outcome), s.stroke,
                    land_xy[0], land_xy[1], s.fell, float(predicted), s.racket_speed_mps,
                    s.exit_speed_mps]  # fmt: skip
        s.n_outcomes = n + 1
        s.phase = _IDLE

    def _judge_landing(self, s, table, x, y, predicted=False) -> None:
        if s.phase == _INCOMING:
            self._record(s, table, Outcome.MISS, (x, y), predicted)
        else:
            self._record(s, table, classify_return(s.net_cleared > 0.5, (x, y), self._court),
                         (x, y), predicted)  # fmt: skip

    def _check_net(self, s, p_prev, p) -> None:
        """First crossing of x = 0 toward +x after contact, interpolated between samples."""
        if s.net_checked > 0.5 or not (p_prev[0] < 0.0 <= p[0]):
            return
        a = -p_prev[0] / (p[0] - p_prev[0])
        y, z = p_prev[1] + a * (p[1] - p_prev[1]), p_prev[2] + a * (p[2] - p_prev[2])
        s.net_checked = 1.0
        court = self._court
        s.net_cleared = float(z >= court.net_height_m and abs(y) <= court.net_half_width_m)

    def _finish_by_model(self, s, table) -> None:
        """A return still flying at the next launch: fly the last seen state to the floor."""
        p = (s.prev_px, s.prev_py, s.prev_pz)
        v = (s.prev_vx, s.prev_vy, s.prev_vz)
        k = max(float(s.k_per_m), 0.0)
        # Plain-float steps (~5x faster than NumPy on one 3-vector).
        for _ in range(int(5.0 / 0.005)):  # at most 5 s of flight, 5 ms fast-model steps
            p1, v1 = fast_step_xyz(p, v, k, 0.005)
            self._check_net(s, p, p1)
            if p1[2] <= self._land_z:
                a = (p[2] - self._land_z) / max(p[2] - p1[2], 1e-12)
                self._judge_landing(s, table, p[0] + a * (p1[0] - p[0]), p[1] + a * (p1[1] - p[1]),
                                    predicted=True)  # fmt: skip
                return
            p, v = p1, v1
        self._record(s, table, Outcome.NET if s.net_cleared < 0.5 else Outcome.OUT,
                     predicted=True)  # fmt: skip

    def _update(self, context, discrete_state) -> None:
        s = _Track(context.get_discrete_state(self._track).get_value())
        # ``discrete_state`` arrives holding the current values: write outcome rows in place
        # (no copy of the whole table per update).
        table = discrete_state.get_mutable_value(self._table).reshape(self._cap, _NO)
        t = context.get_time()
        if self._instance_state.HasValue(context):
            x = self._instance_state.Eval(context)
            p, v = x[self._x_shuttle_p].tolist(), x[self._x_shuttle_v].tolist()
            pelvis_z = float(x[self._x_pelvis_z])
        else:
            poses = self._poses.Eval(context)
            p = poses[self._shuttle].translation().tolist()
            v = self._velocities.Eval(context)[self._shuttle].translational().tolist()
            pelvis_z = float(poses[self._pelvis].translation()[2])
        # Plain floats from here: the judging is scalar arithmetic.
        if not all(map(math.isfinite, p + v)):
            raise ValueError(f"RallyReferee: non-finite shuttle state at t={t:.4f} s: p={p}, v={v}")
        serve_vec = self._serve.Eval(context)
        serve_index, serve_t_s, serve_k = (float(serve_vec[i]) for i in self._i_serve)
        hit_vec = self._hit.Eval(context)
        hit_count, hit_t_s, hit_side = (float(hit_vec[i]) for i in self._i_hit)

        # A new serve: finish the previous one, then track this one.
        if serve_index > s.serve_index + 0.5:
            if s.phase == _RETURNED and s.prev_valid > 0.5:
                self._finish_by_model(s, table)
            elif s.phase == _INCOMING:
                self._record(s, table, Outcome.MISS)
            s.serve_index, s.serve_t_s = serve_index, serve_t_s
            s.phase, s.contact_t_s, s.stroke = _INCOMING, -1.0, float(Stroke.NONE)
            s.racket_speed_mps = s.exit_speed_mps = -1.0
            s.net_cleared = s.net_checked = s.fell = 0.0
            s.k_per_m = serve_k
            s.prev_valid = 0.0  # the shuttle was just teleported to the launch point

        feet, other = floor_contacts(self._contacts.Eval(context), self._geometry_body,
                                     self._world, self._feet, self._robot, self._floor_h)
        fallen = pelvis_z < self._pelvis_min or other
        if fallen and s.fallen < 0.5:
            s.falls += 1
            s.fell = 1.0 if s.phase != _IDLE else s.fell
            if s.phase == _INCOMING:
                self._record(s, table, Outcome.FALL)
        s.fallen = float(fallen)

        first_contact = False
        if hit_count > s.hit_count_seen + 0.5:
            s.hit_count_seen = hit_count
            if s.phase == _INCOMING:
                first_contact = True
                s.phase, s.contact_t_s = _RETURNED, hit_t_s
                vc_x, vc_y, vc_z, vo_x, vo_y, vo_z = (float(hit_vec[i]) for i in self._i_hit_v)
                s.racket_speed_mps = math.sqrt(vc_x * vc_x + vc_y * vc_y + vc_z * vc_z)
                s.exit_speed_mps = math.sqrt(vo_x * vo_x + vo_y * vo_y + vo_z * vo_z)
                if not feet.any():
                    s.stroke = float(Stroke.J)
                else:
                    s.stroke = float(Stroke.F if hit_side > 0.0 else Stroke.B)
        if s.phase == _RETURNED and s.prev_valid > 0.5 and not first_contact:
            self._check_net(s, (s.prev_px, s.prev_py, s.prev_pz), p)

        if s.phase != _IDLE and p[2] <= self._land_z:
            self._judge_landing(s, table, p[0], p[1])

        s.prev_valid, s.prev_t_s = 1.0, t
        s.prev_px, s.prev_py, s.prev_pz = p
        s.prev_vx, s.prev_vy, s.prev_vz = v
        discrete_state.set_value(self._track, s.array())

    # ---- outputs ----------------------------------------------------------------------------

    def fallen(self, context) -> bool:
        """Whether the robot was down at the last judging tick (a runner resets it)."""
        return bool(_TrackView(context.get_discrete_state(self._track).get_value()).fallen > 0.5)

    def outcomes(self, context) -> list[ServeOutcome]:
        """The judged serves so far (same as the ``outcomes`` port)."""
        s = _TrackView(context.get_discrete_state(self._track).get_value())
        table = context.get_discrete_state(self._table).get_value().reshape(self._cap, _NO)
        return [ServeOutcome(serve_index=int(r[0]), serve_t_s=float(r[1]), contact_t_s=float(r[2]),
                             outcome=Outcome(int(r[3])), stroke=Stroke(int(r[4])),
                             landing_xy_m=(float(r[5]), float(r[6])), fell=bool(r[7] > 0.5),
                             predicted=bool(r[8] > 0.5), racket_speed_mps=float(r[9]),
                             exit_speed_mps=float(r[10]))
                for r in table[: int(s.n_outcomes)]]  # fmt: skip

    def _calc_outcomes(self, context, output) -> None:
        output.set_value(self.outcomes(context))

    def _calc_metrics(self, context, output) -> None:
        falls = int(_TrackView(context.get_discrete_state(self._track).get_value()).falls)
        output.SetFromVector(compute_metrics(self.outcomes(context), falls))
