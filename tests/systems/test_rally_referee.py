"""RallyReferee: hand-computed serves for each stroke class, net fault, out of bounds, miss,
fall, a return finished by the drag model, and the metric definitions."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialVelocity

from hb_drake.config import load_config
from hb_drake.systems.racket_impact import RACKET_HIT_FIELDS, RacketHit
from hb_drake.systems.rally_outcomes import (
    MetricsView, Outcome, Stroke, average_consecutive_hits, compute_metrics,
)  # fmt: skip
from hb_drake.systems.rally_referee import RallyReferee
from hb_drake.physics.serves import ServeRecord

G = np.array([0.0, 0.0, -9.81])
PERIOD_S = 0.005
P_HIT = np.array([-2.2, 0.0, 1.2])


@pytest.fixture(scope="module")
def world():
    """A plant whose contact-results port reports the current state (not sampled), and the
    ContactResults of three robot states: standing, airborne, lying on the floor."""
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.models.drake_plant import add_g1_racket, set_home_state

    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=1e-3, use_sampled_output_ports=False), builder)
    handles = add_g1_racket(plant, sg)
    plant.Finalize()
    diagram = builder.Build()
    pc = plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    set_home_state(plant, pc, handles, (-2.5, 0.0), 0.0)
    X = plant.GetFreeBodyPose(pc, handles.pelvis)
    port = plant.get_contact_results_output_port()
    contacts = {}
    for name, X_new in (("stand", RigidTransform(X.rotation(), X.translation() - [0, 0, 0.002])),
                        ("air", RigidTransform(X.rotation(), X.translation() + [0, 0, 0.3])),
                        ("lying", RigidTransform(RollPitchYaw(np.pi / 2, 0, 0), [-2.5, 0, 0.12]))):
        plant.SetFreeBodyPose(pc, handles.pelvis, X_new)
        contacts[name] = AbstractValue.Make(port.Eval(pc))
    assert contacts["stand"].get_value().num_point_pair_contacts() > 0
    assert contacts["air"].get_value().num_point_pair_contacts() == 0
    return plant, handles, contacts, float(X.translation()[2])


def _referee(world):
    plant, handles, _, _ = world
    cfg = load_config()
    return RallyReferee(plant, handles, cfg.court, cfg.shuttle.contact_radius_m, period_s=PERIOD_S,
                        pelvis_min_height_m=cfg.robot.fall_pelvis_height_m)  # fmt: skip


class Game:
    """Drives the referee tick by tick with scripted inputs."""

    def __init__(self, world):
        self.plant, self.handles, self.contacts, self.pelvis_z = world
        self.ref = _referee(world)
        self.ctx = self.ref.CreateDefaultContext()
        self.hit = RacketHit(np.zeros(len(RACKET_HIT_FIELDS)))
        self.serve = ServeRecord(0.0, np.zeros(3), np.zeros(3), 0.0, np.zeros(3), 1.0, False, -1)
        self.t = 0.0

    def tick(self, p, v, contact="stand", pelvis_z=None):
        n = self.plant.num_bodies()
        poses = [RigidTransform() for _ in range(n)]
        vels = [SpatialVelocity() for _ in range(n)]
        poses[int(self.handles.shuttle.index())] = RigidTransform(p)
        vels[int(self.handles.shuttle.index())] = SpatialVelocity(np.zeros(3), v)
        z = self.pelvis_z if pelvis_z is None else pelvis_z
        poses[int(self.handles.pelvis.index())] = RigidTransform([-2.5, 0.0, z])
        r, c = self.ref, self.ctx
        c.SetTime(self.t)
        r.GetInputPort("body_poses").FixValue(c, AbstractValue.Make(poses))
        r.GetInputPort("body_spatial_velocities").FixValue(c, AbstractValue.Make(vels))
        r.GetInputPort("contact_results").FixValue(c, self.contacts[contact])
        r.GetInputPort("serve_record").FixValue(c, self.serve.to_vector())
        r.GetInputPort("racket_hit").FixValue(c, self.hit[:].copy())
        c.SetDiscreteState(r.EvalUniquePeriodicDiscreteUpdate(c))
        self.t += PERIOD_S

    def new_serve(self, k_per_m=0.0):
        self.serve = ServeRecord(self.t, np.array([4.0, 0.0, 2.0]), np.array([-6.0, 0.0, 0.0]),
                                 k_per_m, P_HIT, 1.0, False, self.serve.serve_index + 1)

    def incoming(self, duration_s=0.3, **kw):
        """The serve flies straight toward the hit point (the referee only needs positions)."""
        n = int(round(duration_s / PERIOD_S))
        for i in range(n):
            self.tick(P_HIT + np.array([6.0 * (n - i) * PERIOD_S, 0.0, 0.0]), [-6.0, 0, 0], **kw)

    def contact(self, side, contact="stand"):
        self.hit.count += 1
        self.hit.t_s = self.t
        self.hit.side = side
        self.hit.v_C_W_x, self.hit.v_C_W_y, self.hit.v_C_W_z = 3.0, 0.0, 4.0
        self.hit.v_out_W_x, self.hit.v_out_W_y, self.hit.v_out_W_z = 20.0, 0.0, 0.0
        self.tick(P_HIT, [-6.0, 0, 0], contact=contact)

    def ballistic_return(self, v0, until_s=2.0, stop_at_floor=True):
        """Drag-free return from the hit point (hand-computable crossing and landing)."""
        t0 = self.t
        while self.t - t0 < until_s:
            s = self.t - t0 + PERIOD_S
            p = P_HIT + np.asarray(v0) * s + 0.5 * G * s * s
            if stop_at_floor and p[2] < 0.014:
                p[2] = 0.014
                self.tick(p, [0, 0, 0])
                return
            self.tick(p, np.asarray(v0) + G * s)


def _landing_x(vx, vz, z0=1.2, r=0.014):
    t = (vz + np.sqrt(vz**2 + 2 * 9.81 * (z0 - r))) / 9.81
    return P_HIT[0] + vx * t


def _outcomes(game):
    return game.ref.GetOutputPort("outcomes").Eval(game.ctx)


@pytest.mark.parametrize("side,contact,stroke", [(1.0, "stand", Stroke.F),
                                                 (-1.0, "stand", Stroke.B),
                                                 (1.0, "air", Stroke.J),
                                                 (-1.0, "air", Stroke.J)])  # fmt: skip
def test_successful_return_and_stroke_class(world, side, contact, stroke):
    g = Game(world)
    g.new_serve()
    g.incoming()
    g.contact(side, contact)
    # x reaches 0 after 0.5 s at z = 1.2 + 2.5 - 4.905/4 = 2.47 m > 1.524; lands at x = 3.16 m.
    g.ballistic_return([4.4, 0.0, 5.0])
    (o,) = _outcomes(g)
    assert o.outcome == Outcome.SUCCESS and o.stroke == stroke and not o.predicted
    assert o.contact_t_s == pytest.approx(0.3, abs=1e-9)
    assert (o.racket_speed_mps, o.exit_speed_mps) == pytest.approx((5.0, 20.0))
    assert o.landing_xy_m[0] == pytest.approx(_landing_x(4.4, 5.0), abs=0.03)
    m = MetricsView(g.ref.GetOutputPort("metrics").Eval(g.ctx))
    assert (m.serves, m.hits, m.successes, m.sr) == (1, 1, 1, 1.0)
    expected = tuple(float(stroke == s) for s in (Stroke.F, Stroke.B, Stroke.J))
    assert (m.sr_f, m.sr_b, m.sr_j) == expected


def test_net_fault_under_the_net_and_short(world):
    g = Game(world)
    g.new_serve()
    g.incoming()
    g.contact(1.0)
    # at x = 0 (t = 0.5 s): z = 1.2 + 0.5 - 1.23 = 0.47 m < net height: fault (under the net)
    g.ballistic_return([4.4, 0.0, 1.0])
    g.new_serve()
    g.incoming()
    g.contact(1.0)
    g.ballistic_return([1.0, 0.0, 3.0])  # lands at x = -1.3 m: never reaches the net
    a, b = _outcomes(g)
    assert a.outcome == Outcome.NET and b.outcome == Outcome.NET
    assert b.landing_xy_m[0] == pytest.approx(_landing_x(1.0, 3.0), abs=0.01)
    assert b.landing_xy_m[0] < 0


def test_out_of_bounds(world):
    g = Game(world)
    g.new_serve()
    g.incoming()
    g.contact(-1.0)
    g.ballistic_return([9.0, 0.0, 5.0])  # clears the net (z = 1.68 m at x = 0), lands x = 8.8 m
    g.new_serve()
    g.incoming()
    g.contact(1.0)
    g.ballistic_return([4.4, 2.5, 5.0])  # lands at y = 3.05 m > 5.18 / 2: out
    a, b = _outcomes(g)
    assert a.outcome == Outcome.OUT
    assert a.landing_xy_m[0] == pytest.approx(_landing_x(9.0, 5.0), abs=0.05)
    assert b.outcome == Outcome.OUT and abs(b.landing_xy_m[1]) > 2.59


def test_miss_and_fall(world):
    g = Game(world)
    g.new_serve()
    g.incoming()
    for i in range(40):  # no contact: the serve falls past the robot to the floor
        g.tick(P_HIT + [-0.05 * i, 0.0, -0.04 * i], [-6.0, 0, -5.0])
    g.new_serve()
    g.incoming(0.1)
    g.incoming(0.1, pelvis_z=0.3)  # pelvis too low: a fall before contact
    g.new_serve()
    g.incoming(0.1)
    g.incoming(0.1, contact="lying")  # a non-foot body on the floor, pelvis height normal
    miss, fall1, fall2 = _outcomes(g)
    assert miss.outcome == Outcome.MISS and miss.contact_t_s == -1.0
    assert miss.racket_speed_mps == -1.0 and miss.exit_speed_mps == -1.0
    assert fall1.outcome == Outcome.FALL and fall2.outcome == Outcome.FALL and fall1.fell
    m = MetricsView(g.ref.GetOutputPort("metrics").Eval(g.ctx))
    assert m.falls == 2 and m.serves == 3 and m.sr == 0.0 and m.hits == 0


def test_return_cut_by_the_next_serve_is_finished_by_the_model(world):
    g = Game(world)
    g.new_serve(k_per_m=0.0)  # no drag: the model's landing is the hand-computed one
    g.incoming()
    g.contact(1.0)
    g.ballistic_return([4.4, 0.0, 5.0], until_s=0.3)  # still climbing, before the net
    g.new_serve()
    g.tick(np.array([4.0, 0.0, 2.0]), [-6.0, 0, 0])  # the new launch
    (o,) = _outcomes(g)
    assert o.outcome == Outcome.SUCCESS and o.predicted
    assert o.landing_xy_m[0] == pytest.approx(_landing_x(4.4, 5.0), abs=0.03)


def test_non_finite_shuttle_state_raises(world):
    g = Game(world)
    with pytest.raises(ValueError, match="non-finite shuttle state"):
        g.tick(np.array([np.nan, 0, 1]), [0, 0, 0])


def test_metric_definitions_hand_computed():
    from hb_drake.systems.rally_outcomes import ServeOutcome

    def o(outcome, stroke):
        return ServeOutcome(0, 0.0, 0.5 if stroke != Stroke.NONE else -1.0, outcome, stroke,
                            (0.0, 0.0), False, False)  # fmt: skip

    seq = [o(Outcome.SUCCESS, Stroke.F), o(Outcome.SUCCESS, Stroke.B), o(Outcome.SUCCESS, Stroke.J),
           o(Outcome.NET, Stroke.F), o(Outcome.OUT, Stroke.B), o(Outcome.MISS, Stroke.NONE),
           o(Outcome.PENDING, Stroke.NONE)]  # fmt: skip
    m = MetricsView(compute_metrics(seq, falls=1))
    assert (m.serves, m.hits, m.successes, m.falls) == (6, 5, 3, 1)
    assert m.sr == pytest.approx(0.5) and m.sr_f == m.sr_b == m.sr_j == pytest.approx(1 / 6)
    # one streak of 3 (ended by the NET); the OUT and the MISS open none -> 3.0
    assert m.ac == pytest.approx(3.0)
    # capped at 10: 12 successes, a failure, 2 successes -> streaks 10, 2, 2 -> 14 / 3
    assert average_consecutive_hits([True] * 12 + [False] + [True] * 2) == pytest.approx(14 / 3)
    assert average_consecutive_hits([]) == 0.0
    assert average_consecutive_hits([False, False]) == 0.0
    assert average_consecutive_hits([False, True, False, False, True, True]) == pytest.approx(1.5)


def test_the_judging_names_stay_importable_from_the_referee():
    """Callers import the outcome vocabulary from rally_referee: the same objects as in
    rally_outcomes / floor_contacts."""
    from hb_drake.systems import floor_contacts as fc
    from hb_drake.systems import rally_outcomes as ro
    from hb_drake.systems import rally_referee as rr

    for name in rr.__all__:
        if name != "RallyReferee":
            assert getattr(rr, name) is getattr(ro, name, getattr(fc, name, None)), name
