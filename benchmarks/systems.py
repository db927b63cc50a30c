"""The runtime LeafSystems: what the drag-aware estimator buys over a drag-free fit, and what
each system's calc costs.

1. Crossing prediction: over seeded serves (``sample_serve``, true flights by the engines' step
   law ``hb_drake.physics.flight``, straight within a 1 ms step, 1 mm
   mocap noise at 120 Hz), the MocapEstimator's predicted crossing of the plane x = x_base,
   made ``lead`` seconds before the true crossing, against a drag-free ballistic fit (p0, v0
   with gravity only, linear least squares) of the *same* frames the estimator is fitting at
   that instant (and, as the drag-free fit's best case, of only the last 0.1 s of them),
   predicting the same plane. Figures: mean error of each and the ratios.
2. Cost: microseconds per call of each system's calc (the periodic update handlers of the
   estimator and the referee, the output calcs), called directly on a prepared context (Drake's
   Eval would return cached values), and the CPU each system would take per simulated second
   at its rate in the rally diagram (an output read at most once per estimator frame). Times
   are this process's CPU time (time.process_time), so load from other processes on a shared
   machine inflates them less than wall-clock would.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from tqdm import tqdm

from benchmarks.registry import Figure, benchmark
from hb_drake.config import load_config
from hb_drake.physics.drag import GRAVITY_C_MPS2
from hb_drake.physics.flight import LAW_STEP_S, law_flight
from hb_drake.systems.mocap_estimator import MocapEstimator
from hb_drake.physics.serves import sample_serve, serve_rng
from hb_drake.systems.serve_machine import ServeMachine
from hb_drake.systems.shuttle_aerodynamics import make_shuttle_aerodynamics

BASE_C_M = np.array([-2.5, 0.0, 0.78])


class _LawFlight:
    """The serve's true flight: the step law from the launch (what both engines fly), its path
    straight within each 1 ms step; ``flight(t)`` is the position (m) t s after the launch."""

    def __init__(self, record, duration_s: float = 2.5):
        n = round(duration_s / LAW_STEP_S)
        self.p, _ = law_flight(record.p0_C_m, record.v0_C_mps, record.k_per_m, n)

    def __call__(self, t_s: float) -> np.ndarray:
        tau = t_s / LAW_STEP_S
        n = min(int(np.floor(tau)), len(self.p) - 2)
        return self.p[n] + (tau - n) * (self.p[n + 1] - self.p[n])

    def crossing(self, x_plane: float):
        """(t_s, p) of the first pass through x = x_plane toward -x."""
        n = int(np.flatnonzero(self.p[:, 0] <= x_plane)[0])
        f = (self.p[n - 1, 0] - x_plane) / (self.p[n - 1, 0] - self.p[n, 0])
        return (n - 1 + f) * LAW_STEP_S, self.p[n - 1] + f * (self.p[n] - self.p[n - 1])


def _true_flight(record):
    return _LawFlight(record)


def _ballistic_crossing(t_s, p_C_m, x_plane, t_now):
    """Drag-free fit p = p0 + v0 (t - t0) + g (t - t0)^2 / 2 (linear least squares) and its
    crossing of x = x_plane."""
    tau = t_s - t_s[0]
    A = np.column_stack([np.ones_like(tau), tau])
    rhs = p_C_m - 0.5 * GRAVITY_C_MPS2 * tau[:, None] ** 2
    coef, *_ = np.linalg.lstsq(A, rhs, rcond=None)
    p0, v0 = coef
    tc = (x_plane - p0[0]) / v0[0]
    return t_s[0] + tc, p0 + v0 * tc + 0.5 * GRAVITY_C_MPS2 * tc**2


def _prediction_errors(cfg, n_serves: int, leads_s):
    x_plane = BASE_C_M[0] + cfg.serve.target_plane_offset_m
    base = RigidTransform(BASE_C_M)
    errors = {lead: ([], [], []) for lead in leads_s}
    short = int(round(0.1 * cfg.mocap.rate_hz))  # a drag-free fit's best case: its last 0.1 s
    for j in tqdm(range(n_serves), desc="serves", leave=False):
        record = sample_serve(serve_rng(2024, j), cfg.serve, cfg.shuttle, BASE_C_M[:2], 0.0)
        sol = _true_flight(record)
        t_cross, p_cross = sol.crossing(x_plane)
        est = MocapEstimator(cfg, 0, 1, plant_time_step_s=0.0, seed=j)
        ctx = est.CreateDefaultContext()
        port = est.GetInputPort("body_poses")
        pending = sorted(leads_s, reverse=True)
        for n in range(int(t_cross / est.period_s) + 1):
            t = n * est.period_s
            ctx.SetTime(t)
            port.FixValue(ctx, AbstractValue.Make([RigidTransform(sol(t)[:3]), base]))
            ctx.SetDiscreteState(est.EvalUniquePeriodicDiscreteUpdate(ctx))
            next_t = t + est.period_s
            while pending and next_t > t_cross - pending[0]:
                lead = pending.pop(0)
                c = est.GetOutputPort("predicted_crossing").Eval(ctx)
                err_drag = np.linalg.norm(c[1:4] - p_cross) if c[4] > 0.5 else np.inf
                tf, pf = est.segment_frames(ctx)
                _, p_ball = _ballistic_crossing(tf, pf, x_plane, t)
                _, p_short = _ballistic_crossing(tf[-short:], pf[-short:], x_plane, t)
                errors[lead][0].append(err_drag)
                errors[lead][1].append(np.linalg.norm(p_ball - p_cross))
                errors[lead][2].append(np.linalg.norm(p_short - p_cross))
    return errors


def _us_per_call(fn, n: int) -> float:
    fn()  # warm-up
    t0 = time.process_time()
    for _ in range(n):
        fn()
    return (time.process_time() - t0) / n * 1e6


def _costs(cfg):
    """(name, us per call, calls per simulated second) for each system's calc."""
    out = []
    # ShuttleAerodynamics (C++ leaves): the generalized force, once per plant step; a new
    # input value each call so that the Eval is computed, not read from the cache.
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import SpatialInertia

    plant = MultibodyPlant(cfg.sim.time_step_s)
    body = plant.AddRigidBody("shuttle", SpatialInertia.SolidSphereWithMass(0.005, 0.014))
    plant.Finalize()
    aero = make_shuttle_aerodynamics(plant, body)
    ac = aero.CreateDefaultContext()
    aero.GetInputPort("drag_k_per_m").FixValue(ac, [0.2])
    x_port, force_port = aero.GetInputPort("instance_state"), aero.GetOutputPort(
        "generalized_force")  # fmt: skip
    xs = [np.r_[1.0, 0, 0, 0, 0, 0, 1.0, 0, 0, 0, -12.0, 0, 5.0 + 1e-3 * i] for i in range(2)]
    flip = [0]

    def aero_call():
        flip[0] ^= 1
        x_port.FixValue(ac, xs[flip[0]])
        force_port.Eval(ac)

    out.append(("ShuttleAerodynamics generalized_force (C++)", _us_per_call(aero_call, 2000),
                cfg.sim.physics_rate_hz))  # fmt: skip

    # ServeMachine: one serve (draw + drag launch solve), once per 1.5-2.0 s.
    machine = ServeMachine(cfg)
    mc = machine.CreateDefaultContext()
    lo, hi = cfg.serve.interval_range_s
    out.append(("ServeMachine serve() (draw + launch solve)",
                _us_per_call(lambda: machine.serve(mc), 10), 2.0 / (lo + hi)))  # fmt: skip

    # MocapEstimator over a whole serve, frame by frame (each Eval below is a fresh computation:
    # the time and the input change every frame): the update, then the outputs read once each.
    record = sample_serve(serve_rng(5, 0), cfg.serve, cfg.shuttle, BASE_C_M[:2], 0.0)
    sol = _true_flight(record)
    est = MocapEstimator(cfg, 0, 1, plant_time_step_s=0.0)
    ec = est.CreateDefaultContext()
    port = est.GetInputPort("body_poses")
    names = ("predicted_crossing", "planner_observation", "shuttle_estimate")
    spent = {n: 0.0 for n in ("update",) + names}
    n_frames = int(record.flight_time_s / est.period_s)
    for n in range(n_frames):
        t = n * est.period_s
        ec.SetTime(t)
        poses = [RigidTransform(sol(t)[:3]), RigidTransform(BASE_C_M)]
        port.FixValue(ec, AbstractValue.Make(poses))
        t0 = time.process_time()
        ec.SetDiscreteState(est.EvalUniquePeriodicDiscreteUpdate(ec))
        spent["update"] += time.process_time() - t0
        for name in names:
            t0 = time.process_time()
            est.GetOutputPort(name).Eval(ec)
            spent[name] += time.process_time() - t0
    out.append(("MocapEstimator update (frame + fit)", 1e6 * spent["update"] / n_frames,
                cfg.mocap.rate_hz))  # fmt: skip
    for name in names:
        out.append((f"MocapEstimator {name}", 1e6 * spent[name] / n_frames, cfg.mocap.rate_hz))
    return out


def _referee_cost(cfg):
    """The referee's update on the G1 plant's real inputs (standing robot, shuttle in flight)."""
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.models.drake_plant import add_g1_racket, set_home_state
    from hb_drake.systems.racket_impact import RACKET_HIT_FIELDS
    from hb_drake.systems.rally_referee import RallyReferee

    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=cfg.sim.time_step_s, use_sampled_output_ports=False),
        builder)  # fmt: skip
    handles = add_g1_racket(plant, sg, cfg)
    plant.Finalize()
    diagram = builder.Build()
    pc = plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    set_home_state(plant, pc, handles, cfg.robot.base_xy_m)
    ref = RallyReferee(plant, handles, cfg.court, cfg.shuttle.contact_radius_m,
                       period_s=cfg.sim.time_step_s,
                       pelvis_min_height_m=cfg.robot.fall_pelvis_height_m)  # fmt: skip
    rc = ref.CreateDefaultContext()
    ref.GetInputPort("body_poses").FixValue(
        rc, AbstractValue.Make(list(plant.get_body_poses_output_port().Eval(pc))))
    ref.GetInputPort("body_spatial_velocities").FixValue(
        rc, AbstractValue.Make(list(plant.get_body_spatial_velocities_output_port().Eval(pc))))
    ref.GetInputPort("contact_results").FixValue(
        rc, AbstractValue.Make(plant.get_contact_results_output_port().Eval(pc)))
    machine = ServeMachine(cfg)
    mc = machine.CreateDefaultContext()
    machine.serve(mc)
    ref.GetInputPort("serve_record").FixValue(rc, machine.GetOutputPort("serve_record").Eval(mc))
    ref.GetInputPort("racket_hit").FixValue(rc, np.zeros(len(RACKET_HIT_FIELDS)))
    xd = rc.get_discrete_state().Clone()
    return ("RallyReferee update", _us_per_call(lambda: ref._update(rc, xd), 500),
            1.0 / cfg.rally.referee_period_s)


@benchmark("systems")
def run(n_serves: int = 20, leads_s=(0.3, 0.5), config_path: str | None = None) -> list[Figure]:
    cfg = load_config(config_path)
    figures = []
    errors = _prediction_errors(cfg, n_serves, leads_s)
    for lead in leads_s:
        drag, ball, ball_short = (np.array(e) for e in errors[lead])
        note = f"{n_serves} seeded serves, 1 mm noise, 120 Hz, same frames"
        figures += [
            Figure(f"crossing error {lead:.1f} s ahead: drag-aware estimator (mean)",
                   1e3 * float(np.mean(drag)), "mm", note),
            Figure(f"crossing error {lead:.1f} s ahead: drag-aware estimator (max)",
                   1e3 * float(np.max(drag)), "mm"),
            Figure(f"crossing error {lead:.1f} s ahead: drag-free ballistic fit (mean)",
                   1e3 * float(np.mean(ball)), "mm"),
            Figure(f"crossing error {lead:.1f} s ahead: ballistic / drag-aware",
                   float(np.mean(ball) / np.mean(drag)), "x"),
            Figure(f"crossing error {lead:.1f} s ahead: ballistic fit of the last 0.1 s (mean)",
                   1e3 * float(np.mean(ball_short)), "mm", "a drag-free fit's best window"),
            Figure(f"crossing error {lead:.1f} s ahead: ballistic last 0.1 s / drag-aware",
                   float(np.mean(ball_short) / np.mean(drag)), "x"),
        ]  # fmt: skip
    for name, us, rate in _costs(cfg) + [_referee_cost(cfg)]:
        figures.append(Figure(f"{name}", us, "us/call", f"{us * rate / 1e3:.1f} ms CPU per "
                              f"simulated s at {rate:g} Hz"))  # fmt: skip
    return figures
