"""MocapEstimator: error statistics against the known noise over seeded serves, dropouts and
coasting, bad input, determinism, the observation layout, and a run inside a Drake diagram."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw

from hb_drake.config import load_config
from hb_drake.physics.flight import LAW_STEP_S, law_flight
from hb_drake.systems.mocap_estimator import (
    PLANNER_OBSERVATION_SIZE, MocapEstimator, PlannerObservationView,
)  # fmt: skip
from hb_drake.physics.serves import sample_serve, serve_rng

BASE_C_M = np.array([-2.5, 0.0, 0.78])
REST_C_M = np.array([-1.0, 0.8, 0.014])  # the previous shuttle, at rest on the floor
T_LAUNCH_S = 0.3071  # not on a mocap tick


class Truth:
    """The shuttle at rest, then launched at T_LAUNCH_S on a serve: the step law
    (``law_flight``, 1 ms steps from the launch; straight within a step), which the estimator
    models with its fast model."""

    def __init__(self, record):
        self.p, self.v = law_flight(record.p0_C_m, record.v0_C_mps, record.k_per_m, 2500)

    def state(self, t):
        if t < T_LAUNCH_S:
            return REST_C_M, np.zeros(3)
        tau = (t - T_LAUNCH_S) / LAW_STEP_S
        n = int(np.floor(tau))
        return self.p[n] + (tau - n) * (self.p[n + 1] - self.p[n]), self.v[n + 1]

    def crossing(self, x_plane):
        n = int(np.flatnonzero(self.p[:, 0] <= x_plane)[0])
        f = (self.p[n - 1, 0] - x_plane) / (self.p[n - 1, 0] - self.p[n, 0])
        return (T_LAUNCH_S + (n - 1 + f) * LAW_STEP_S,
                self.p[n - 1] + f * (self.p[n] - self.p[n - 1]))  # fmt: skip


def _run(est, truth, t_end, occluded=lambda t: False, nan_at=()):
    ctx = est.CreateDefaultContext()
    poses = est.GetInputPort("body_poses")
    occ = est.GetInputPort("occluded")
    base = RigidTransform(BASE_C_M)
    rows = []
    for n in range(int(t_end / est.period_s) + 1):
        t = n * est.period_s
        ctx.SetTime(t)
        p, v = truth.state(t)
        if n in nan_at:
            p = np.full(3, np.nan)
        poses.FixValue(ctx, AbstractValue.Make([RigidTransform(p), base]))
        occ.FixValue(ctx, [1.0 if occluded(t) else 0.0])
        ctx.SetDiscreteState(est.EvalUniquePeriodicDiscreteUpdate(ctx))
        rows.append(dict(t=t, p=p, v=v,
                         est=est.GetOutputPort("shuttle_estimate").Eval(ctx).copy(),
                         cross=est.GetOutputPort("predicted_crossing").Eval(ctx).copy(),
                         obs=est.GetOutputPort("planner_observation").Eval(ctx).copy(),
                         status=est.GetOutputPort("estimator_status").Eval(ctx).copy()))
    return rows


@pytest.fixture(scope="module")
def cfg():
    return load_config()


@pytest.mark.parametrize("serve_index", range(4))
def test_error_statistics_against_known_noise(cfg, serve_index):
    sigma = cfg.mocap.noise_std_m
    assert sigma == pytest.approx(0.001)
    record = sample_serve(serve_rng(11, serve_index), cfg.serve, cfg.shuttle, BASE_C_M[:2], 0.0)
    truth = Truth(record)
    x_plane = BASE_C_M[0] + cfg.serve.target_plane_offset_m
    t_cross, p_cross = truth.crossing(x_plane)
    est = MocapEstimator(cfg, 0, 1, plant_time_step_s=0.0, seed=100 + serve_index)
    rows = _run(est, truth, t_cross)
    for r in rows:
        assert np.all(np.isfinite(r["est"])) and np.all(np.isfinite(r["obs"]))
    flight = [r for r in rows if r["t"] >= T_LAUNCH_S + 0.05]
    assert all(r["est"][6] == 1.0 for r in flight)
    err = np.array([r["est"][:3] - r["p"] for r in flight])
    assert np.sqrt(np.mean(err**2, axis=0)).max() < sigma  # per-axis RMS below the noise
    r100 = next(r for r in rows if r["t"] >= T_LAUNCH_S + 0.1)
    assert np.linalg.norm(r100["est"][3:6] - r100["v"]) < 0.2
    r300 = [r for r in rows if r["t"] <= t_cross - 0.3][-1]
    assert r300["cross"][4] == 1.0
    assert np.linalg.norm(r300["cross"][1:4] - p_cross) < 0.02
    assert abs(r300["cross"][0] - t_cross) < 0.01


def test_short_dropout_coasts_and_long_dropout_is_flagged_invalid(cfg):
    record = sample_serve(serve_rng(11, 0), cfg.serve, cfg.shuttle, BASE_C_M[:2], 0.0)
    truth = Truth(record)
    t1 = T_LAUNCH_S + 0.3
    t2 = T_LAUNCH_S + 0.5
    window_s = cfg.mocap.fit_window_samples / cfg.mocap.rate_hz

    def occluded(t):
        return t1 <= t < t1 + 0.1 or t2 <= t < t2 + window_s + 0.05

    est = MocapEstimator(cfg, 0, 1, plant_time_step_s=0.0)
    rows = _run(est, truth, t2 + window_s + 0.1, occluded)
    for r in rows:
        assert np.all(np.isfinite(r["est"])) and np.all(np.isfinite(r["cross"]))
        assert np.all(np.isfinite(r["obs"]))
    short = [r for r in rows if t1 <= r["t"] < t1 + 0.1]
    assert all(r["status"][0] == 1.0 and r["est"][6] == 1.0 for r in short)  # coasting, valid
    assert max(np.linalg.norm(r["est"][:3] - r["p"]) for r in short) < 0.01
    # The planner history holds the coasted model positions, not stale or zero ones.
    last = short[-1]["obs"][12:15]
    assert np.linalg.norm(last - short[-1]["p"]) < 0.01
    after = next(r for r in rows if r["t"] >= t1 + 0.12)
    assert after["status"][0] == 0.0 and after["est"][6] == 1.0
    lost = [r for r in rows if r["t"] >= t2 + window_s + 0.01 and occluded(r["t"])]
    assert lost and all(r["est"][6] == 0.0 and r["cross"][4] == 0.0 for r in lost)


def test_nan_shuttle_pose_is_a_flagged_lost_frame(cfg):
    record = sample_serve(serve_rng(11, 1), cfg.serve, cfg.shuttle, BASE_C_M[:2], 0.0)
    n_bad = int((T_LAUNCH_S + 0.3) * cfg.mocap.rate_hz)
    rows = _run(MocapEstimator(cfg, 0, 1, plant_time_step_s=0.0), Truth(record), T_LAUNCH_S + 0.35,
                nan_at=(n_bad,))  # fmt: skip
    bad = rows[n_bad]
    assert bad["status"][0] == 1.0 and bad["status"][1] == 1.0  # coasting, 1 missing frame
    for key in ("est", "cross", "obs", "status"):
        assert np.all(np.isfinite(bad[key]))


def test_non_finite_base_pose_raises(cfg):
    est = MocapEstimator(cfg, 0, 1, plant_time_step_s=0.0)
    ctx = est.CreateDefaultContext()
    est.GetInputPort("body_poses").FixValue(
        ctx, AbstractValue.Make([RigidTransform(REST_C_M), RigidTransform([np.nan, 0.0, 0.8])]))
    with pytest.raises(ValueError, match="non-finite base pose"):
        est.EvalUniquePeriodicDiscreteUpdate(ctx)


def test_same_seed_same_frames(cfg):
    record = sample_serve(serve_rng(11, 2), cfg.serve, cfg.shuttle, BASE_C_M[:2], 0.0)
    truth = Truth(record)
    a = _run(MocapEstimator(cfg, 0, 1, plant_time_step_s=0.0, seed=5), truth, 0.4)
    b = _run(MocapEstimator(cfg, 0, 1, plant_time_step_s=0.0, seed=5), truth, 0.4)
    c = _run(MocapEstimator(cfg, 0, 1, plant_time_step_s=0.0, seed=6), truth, 0.4)
    np.testing.assert_array_equal(a[-1]["obs"], b[-1]["obs"])
    assert not np.array_equal(a[-1]["obs"], c[-1]["obs"])


def test_observation_layout_hand_computed():
    cfg = load_config(overrides={"mocap": {"noise_std_m": 0.0}})
    est = MocapEstimator(cfg, shuttle_body_index=1, base_body_index=0, plant_time_step_s=0.0)
    ctx = est.CreateDefaultContext()
    X_base = RigidTransform(RollPitchYaw(0, 0, np.pi / 2), [-2.0, 1.0, 0.78])
    p_S = np.array([0.0, 1.0, 1.5])
    est.GetInputPort("body_poses").FixValue(ctx, AbstractValue.Make([X_base, RigidTransform(p_S)]))
    for n in range(6):
        ctx.SetTime(n * est.period_s)
        ctx.SetDiscreteState(est.EvalUniquePeriodicDiscreteUpdate(ctx))
    obs = PlannerObservationView(est.GetOutputPort("planner_observation").Eval(ctx))
    assert len(obs[:]) == PLANNER_OBSERVATION_SIZE == 35
    np.testing.assert_allclose(obs[:15], np.tile(p_S, 5))
    # p_S - p_base = (2, 0, 0.72); rotated by -90 deg about z: (0, -2, 0.72)
    np.testing.assert_allclose(obs[15:30], np.tile([0.0, -2.0, 0.72], 5), atol=1e-12)
    np.testing.assert_allclose([obs.base_x_m, obs.base_y_m, obs.base_z_m], [-2.0, 1.0, 0.78])
    np.testing.assert_allclose([obs.heading_cos, obs.heading_sin], [0.0, 1.0], atol=1e-12)


def test_estimator_in_a_diagram_with_the_plant(cfg):
    """Wired to a discrete MultibodyPlant's body_poses output, simulated: the estimate follows
    the plant's own shuttle (drag from ShuttleAerodynamics), frames stamped on the plant's step
    grid (a frame stamped with the event time instead would be up to 1 ms off)."""
    from pydrake.multibody.math import SpatialVelocity
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import SpatialInertia
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from hb_drake.systems.shuttle_aerodynamics import make_shuttle_aerodynamics

    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(1e-3))
    body = plant.AddRigidBody("shuttle", SpatialInertia.SolidSphereWithMass(0.005, 0.014))
    plant.Finalize()
    aero = builder.AddSystem(make_shuttle_aerodynamics(plant, body))
    k = builder.AddSystem(ConstantVectorSource([0.2]))
    est = builder.AddSystem(MocapEstimator(cfg, body.index(), plant.world_body().index(),
                                           plant_time_step_s=plant.time_step()))
    builder.Connect(plant.get_state_output_port(body.model_instance()),
                    aero.GetInputPort("instance_state"))  # fmt: skip
    builder.Connect(k.get_output_port(), aero.GetInputPort("drag_k_per_m"))
    builder.Connect(aero.GetOutputPort("generalized_force"),
                    plant.get_applied_generalized_force_input_port())  # fmt: skip
    builder.Connect(plant.get_body_poses_output_port(), est.GetInputPort("body_poses"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    root = sim.get_mutable_context()
    pc = plant.GetMyMutableContextFromRoot(root)
    plant.SetFreeBodyPose(pc, body, RigidTransform([4.0, 0.0, 1.2]))
    plant.SetFreeBodySpatialVelocity(pc, body, SpatialVelocity(np.zeros(3), [-12.0, 0.0, 7.0]))
    sim.AdvanceTo(0.4)
    ec = est.GetMyContextFromRoot(root)
    e = est.GetOutputPort("shuttle_estimate").Eval(ec)
    X = plant.EvalBodyPoseInWorld(pc, body)
    V = plant.EvalBodySpatialVelocityInWorld(pc, body)
    assert e[6] == 1.0
    assert np.linalg.norm(e[:3] - X.translation()) < 0.003
    assert np.linalg.norm(e[3:6] - V.translational()) < 0.1
    assert est.GetOutputPort("estimator_status").Eval(ec)[4] == pytest.approx(0.2, abs=0.03)


def test_random_dropouts_from_config_keep_the_estimate(cfg):
    """mocap.dropout_probability = 0.3: about 30% of frames are lost (seeded), the estimate
    coasts through them and stays within a few noise levels."""
    lossy = load_config(overrides={"mocap": {"dropout_probability": 0.3}})
    record = sample_serve(serve_rng(11, 3), lossy.serve, lossy.shuttle, BASE_C_M[:2], 0.0)
    est = MocapEstimator(lossy, 0, 1, plant_time_step_s=0.0, seed=9)
    rows = _run(est, Truth(record), T_LAUNCH_S + 0.8)
    flight = [r for r in rows if r["t"] >= T_LAUNCH_S + 0.1]
    lost = np.mean([r["status"][0] for r in flight])
    assert 0.2 < lost < 0.4
    assert all(r["est"][6] == 1.0 for r in flight)
    err = np.array([np.linalg.norm(r["est"][:3] - r["p"]) for r in flight])
    assert np.sqrt(np.mean(err**2)) < 2 * np.sqrt(3) * lossy.mocap.noise_std_m


def test_planner_observation_pure_function_batched():
    from hb_drake.policies.observation_terms import planner_observation

    hist = np.array([[[0.0, 1.0, 1.5]] * 5, [[1.0, 0.0, 2.0]] * 5])
    base = np.array([[-2.0, 1.0, 0.78], [0.0, 0.0, 0.8]])
    obs = planner_observation(hist, base, np.array([np.pi / 2, 0.0]))
    assert obs.shape == (2, 35)
    np.testing.assert_allclose(obs[0, 15:18], [0.0, -2.0, 0.72], atol=1e-12)
    np.testing.assert_allclose(obs[1, 15:18], [1.0, 0.0, 1.2], atol=1e-12)
    np.testing.assert_allclose(obs[:, 33:], [[0.0, 1.0], [1.0, 0.0]], atol=1e-12)


class _SlidingThenServe(Truth):
    """The previous shuttle sliding along the floor at 1.4 m/s (as after a landing in a rally),
    then the serve launched at T_LAUNCH_S."""

    def state(self, t):
        if t < T_LAUNCH_S:
            v = np.array([-1.4, 0.0, 0.0])
            return REST_C_M + v * t, v
        return super().state(t)


def test_shuttle_on_the_floor_is_not_fitted_and_the_serve_after_it_is(cfg, monkeypatch):
    """Frames of a shuttle on the floor (resting or sliding): after FLOOR_FRAMES of them no fit
    runs and there is no flight estimate or crossing (valid = 0, segment empty); the serve
    launched from there is estimated as usual, the launch counted as one segment break."""
    import hb_drake.systems.mocap_tracking as me

    fits = []

    def counting_fit(*args, **kwargs):
        fits.append(est_ctx_time[0])
        return real_fit(*args, **kwargs)

    real_fit = me.fit_drag_trajectory
    monkeypatch.setattr(me, "fit_drag_trajectory", counting_fit)
    est_ctx_time = [0.0]
    record = sample_serve(serve_rng(11, 0), cfg.serve, cfg.shuttle, BASE_C_M[:2], 0.0)
    for truth in (Truth(record), _SlidingThenServe(record)):
        est = MocapEstimator(cfg, 0, 1, plant_time_step_s=0.0, seed=3)
        ctx = est.CreateDefaultContext()
        base = RigidTransform(BASE_C_M)
        rows = []
        fits.clear()
        for n in range(int((T_LAUNCH_S + 0.4) / est.period_s) + 1):
            t = n * est.period_s
            ctx.SetTime(t)
            est_ctx_time[0] = t
            est.GetInputPort("body_poses").FixValue(
                ctx, AbstractValue.Make([RigidTransform(truth.state(t)[0]), base]))
            ctx.SetDiscreteState(est.EvalUniquePeriodicDiscreteUpdate(ctx))
            rows.append((t, est.GetOutputPort("shuttle_estimate").Eval(ctx).copy(),
                         est.GetOutputPort("predicted_crossing").Eval(ctx).copy(),
                         est.GetOutputPort("estimator_status").Eval(ctx).copy(),
                         est.GetOutputPort("planner_observation").Eval(ctx).copy()))
        floor = [r for r in rows[me.FLOOR_FRAMES - 1:] if r[0] < T_LAUNCH_S]
        assert floor and not [t for t in fits if t < T_LAUNCH_S and t >= floor[0][0]]
        for t, e, c, status, obs in floor:
            assert e[6] == 0.0 and c[4] == 0.0 and status[2] == 0.0
            # the planner still sees the frames (within the noise of the true position)
            assert np.linalg.norm(obs[12:15] - truth.state(t)[0]) < 0.006
        breaks_on_floor = floor[-1][3][6]
        flight = [r for r in rows if r[0] >= T_LAUNCH_S + 0.05]
        assert all(r[1][6] == 1.0 for r in flight)
        assert max(np.linalg.norm(r[1][:3] - truth.state(r[0])[0]) for r in flight) < 0.005
        assert flight[-1][3][6] == breaks_on_floor + 1  # the launch: one new segment
        assert [t for t in fits if t > T_LAUNCH_S]


def test_low_flight_above_the_floor_band_is_still_fitted(cfg):
    """A flight whose apex is 6 cm above the floor (2 cm below it would be the floor band's
    edge) is fitted as a flight, not taken for a shuttle on the floor."""
    est = MocapEstimator(cfg, 0, 1, plant_time_step_s=0.0, seed=4)
    ctx = est.CreateDefaultContext()
    for n in range(12):
        t = n * est.period_s
        ctx.SetTime(t)
        p = np.array([2.0 - 5.0 * t, 0.0, 0.06 - 0.5 * 9.81 * (t - 0.045) ** 2])
        est.GetInputPort("body_poses").FixValue(
            ctx, AbstractValue.Make([RigidTransform(p), RigidTransform(BASE_C_M)]))
        ctx.SetDiscreteState(est.EvalUniquePeriodicDiscreteUpdate(ctx))
    status = est.GetOutputPort("estimator_status").Eval(ctx)
    assert status[2] >= 6  # the frames form one fit segment
    assert est.GetOutputPort("shuttle_estimate").Eval(ctx)[6] == 1.0


def test_instance_state_input_gives_the_same_frames_as_body_poses(cfg):
    """Two estimators with one seed on the G1 plant (robot and shuttle in one instance): one
    reads ``instance_state`` (the rally's wiring), one the all-body ``body_poses``; their
    outputs agree to rounding while the shuttle flies and the (unactuated) robot moves."""
    from pydrake.math import RigidTransform as RT
    from pydrake.multibody.math import SpatialVelocity
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.models.drake_plant import add_g1_racket, set_home_state
    from hb_drake.systems.robot_state_layout import RobotStateLayout

    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    handles = add_g1_racket(plant, sg)
    plant.Finalize()
    L = RobotStateLayout.from_plant(plant, handles)
    idx = (handles.shuttle.index(), handles.pelvis.index())
    by_state = builder.AddSystem(MocapEstimator(
        cfg, *idx, instance_state_layout=(L.state_size, L.shuttle_p_W, L.quat_wxyz, L.p_WB)))
    by_poses = builder.AddSystem(MocapEstimator(cfg, *idx))
    builder.Connect(plant.get_state_output_port(handles.model_instance),
                    by_state.GetInputPort("instance_state"))  # fmt: skip
    builder.Connect(plant.get_body_poses_output_port(), by_poses.GetInputPort("body_poses"))
    sim = Simulator(builder.Build())
    root = sim.get_mutable_context()
    pc = plant.GetMyMutableContextFromRoot(root)
    set_home_state(plant, pc, handles, (-2.5, 0.2), 0.3)
    plant.get_actuation_input_port(handles.model_instance).FixValue(pc, np.zeros(29))
    plant.SetFreeBodyPose(pc, handles.shuttle, RT([3.0, 0.0, 1.5]))
    plant.SetFreeBodySpatialVelocity(pc, handles.shuttle,
                                     SpatialVelocity(np.zeros(3), [-12.0, 0.3, 5.0]))
    for t in (0.1, 0.2, 0.3):
        sim.AdvanceTo(t)
        for port in ("shuttle_estimate", "predicted_crossing", "planner_observation",
                     "estimator_status"):  # fmt: skip
            a = by_state.GetOutputPort(port).Eval(by_state.GetMyContextFromRoot(root))
            b = by_poses.GetOutputPort(port).Eval(by_poses.GetMyContextFromRoot(root))
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9, err_msg=port)
    assert by_state.GetOutputPort("shuttle_estimate").Eval(
        by_state.GetMyContextFromRoot(root))[6] == 1.0  # a real estimate was compared


def test_fit_every_n_frames_refits_on_every_nth_measured_frame_only(cfg):
    """``mocap.fit_every_frames`` = N: once a segment has a fit, the fit runs on every N-th
    measured frame and the estimate in between is the model's flight from the last fit; the
    crossing predicted 0.2 s ahead agrees with the every-frame estimator to a few mm and both
    are within 1 cm of the truth."""
    record = sample_serve(serve_rng(11, 0), cfg.serve, cfg.shuttle, BASE_C_M[:2], 0.0)
    truth = Truth(record)
    x_plane = BASE_C_M[0] + cfg.serve.target_plane_offset_m
    t_cross, p_cross = truth.crossing(x_plane)
    results = {}
    for n in (1, 3):
        c = dataclasses.replace(cfg, mocap=dataclasses.replace(cfg.mocap, fit_every_frames=n))
        est = MocapEstimator(c, 0, 1, plant_time_step_s=0.0, seed=5)
        fits = []
        refit = est._tracker._refit
        est._tracker._refit = lambda *a, _f=refit, _n=fits: (_n.append(1), _f(*a))[1]
        rows = _run(est, truth, t_cross - 0.2)
        results[n] = rows[-1]["cross"]
        flight_frames = sum(r["t"] >= T_LAUNCH_S for r in rows)
        if n == 1:
            assert len(fits) >= flight_frames - 1  # every measured flight frame
        else:  # every third, plus the first frames of the segment (no fit yet)
            assert len(fits) < 0.5 * flight_frames
    c1, c3 = results[1], results[3]
    assert c1[4] == 1.0 and c3[4] == 1.0
    assert np.linalg.norm(c3[1:4] - c1[1:4]) < 5e-3
    for c in (c1, c3):
        assert np.linalg.norm(c[1:4] - p_cross) < 1e-2
