"""A self-contained test bench for the model-based striker (tests and ``benchmarks/striker.py``).

Diagram: MultibodyPlant (G1 + racket + court, 1 kHz, SAP) with the stance gains, the
ModelBasedStriker, and an :class:`OracleCrossing` source that knows the true serves (the
predicted crossing = the serve's target crossing, the shuttle estimate = the true flight state,
both from the step law ``hb_drake.physics.flight``), available ``oracle_delay_s`` after each launch.

The shuttle is flown analytically, not by the plant (the plant's shuttle is parked far away):
a 5 g shuttle does not move the robot, so the robot's motion is the same either way, and the
hit is evaluated afterwards from the logged robot state at 1 kHz with the shared string-bed model
(``hb_drake.physics.impact.swept_hit`` / ``impact_velocity``, once per physics step exactly as the
RacketImpact system does in the rally diagram), then the return is flown to the floor.

Outcomes per serve are the rally referee's (``hb_drake.systems.rally_referee``: ``Outcome``,
``Stroke``, ``ServeOutcome``, ``classify_return``, ``compute_metrics``), so the bench's SR, AC
and the rally's are one definition: SUCCESS (hit, over the net, lands in the singles region),
OUT, NET, MISS (no hit), FALL (the robot fell; the bench stands it up again and restarts the
striker). Stroke at the hit: J if both feet are off the floor (each foot more than
``_AIRBORNE_M`` above its home height), else F / B by the face that met the shuttle. Each
serve's ``BenchServe`` adds what the bench sees beyond the referee: the racket speed at the
contact and the plan's, the chosen hit point, the return target and the landing error.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from hb_drake.control import strike_planning as sp
from hb_drake.control.hit_point import hit_search_enabled
from hb_drake.control.stance_gains import apply_stance_gains
from hb_drake.control.strike_plan import StrikePlan
from hb_drake.models.drake_plant import add_runtime_plant, set_home_state
from hb_drake.physics.flight import law_flight
from hb_drake.physics.impact import impact_velocity, swept_hit
from hb_drake.physics.serves import ServeRecord, sample_serve, serve_rng, serve_wait_s
from hb_drake.systems.model_based_striker import ModelBasedStriker
from hb_drake.systems.rally_referee import (MetricsView, Outcome, ServeOutcome, Stroke,
                                            classify_return, compute_metrics)  # fmt: skip

_PARK_SHUTTLE_C_M = (0.0, 6.0, 0.014)  # off court, beside the net post, resting on the floor
_FALL_PELVIS_Z_M = 0.45  # pelvis below this (standing: 0.78 m) = a fall
_AFTER_CROSSING_S = 0.35  # simulate this long after each crossing before scoring
_AIRBORNE_M = 0.01  # a foot this far above its home height is off the floor


def _flight_table(rec: ServeRecord, dt_s: float, extra_s: float):
    n = round((rec.flight_time_s + extra_s) / dt_s)
    p, v = law_flight(rec.p0_C_m, rec.v0_C_mps, rec.k_per_m, n, dt_s)
    return rec.t_s + np.arange(n + 1) * dt_s, p, v


class OracleCrossing(LeafSystem):
    """Predicted crossing and shuttle estimate from the true serves (a perfect estimator).

    Output ports: "predicted_crossing" (5: t_s, p_C_m (3), valid), "shuttle_estimate"
    (7: p_C_m, v_C_mps, valid), "estimator_status" (``MocapEstimator``'s layout: the serve's
    true drag k as the fit's). The serves are construction data (constant), not state.
    """

    def __init__(self, serves: list[ServeRecord], delay_s: float = 0.1, dt_s: float = 1e-3):
        super().__init__()
        self._serves = list(serves)
        self._delay_s = float(delay_s)
        self._tables = [_flight_table(r, dt_s, _AFTER_CROSSING_S) for r in self._serves]
        self._t_launch = np.array([r.t_s for r in self._serves])
        self.DeclareVectorOutputPort("predicted_crossing", BasicVector(5), self._calc_crossing,
                                     prerequisites_of_calc={self.time_ticket()})  # fmt: skip
        self.DeclareVectorOutputPort("shuttle_estimate", BasicVector(7), self._calc_estimate,
                                     prerequisites_of_calc={self.time_ticket()})  # fmt: skip
        self.DeclareVectorOutputPort("estimator_status", BasicVector(7), self._calc_status,
                                     prerequisites_of_calc={self.time_ticket()})  # fmt: skip

    def _current(self, t: float) -> int | None:
        j = int(np.searchsorted(self._t_launch, t - self._delay_s, side="right")) - 1
        if j < 0:
            return None
        r = self._serves[j]
        return j if t <= r.t_s + r.flight_time_s + 0.05 else None

    def _calc_crossing(self, context, output) -> None:
        j = self._current(context.get_time())
        if j is None:
            output.SetFromVector([np.nan, np.nan, np.nan, np.nan, 0.0])
            return
        r = self._serves[j]
        output.SetFromVector([r.t_s + r.flight_time_s, *r.target_p_C_m, 1.0])

    def _calc_status(self, context, output) -> None:
        j = self._current(context.get_time())
        k, n = (self._serves[j].k_per_m, 60.0) if j is not None else (0.0, 0.0)
        # EstimatorStatusView: coasting, missing, segment_samples, fit_rms_m, k_per_m, t, breaks
        output.SetFromVector([0.0, 0.0, n, 0.0, k, context.get_time(), 0.0])

    def _calc_estimate(self, context, output) -> None:
        t = context.get_time()
        j = self._current(t)
        if j is None:
            output.SetFromVector(np.r_[np.full(6, np.nan), 0.0])
            return
        tt, p, v = self._tables[j]
        i = int(np.clip(np.searchsorted(tt, t), 0, len(tt) - 1))
        output.SetFromVector(np.r_[p[i], v[i], 1.0])


def make_serves(config, n: int, seed: int, t0_s: float = 0.0) -> list[ServeRecord]:
    """``n`` serves of the configured distribution (A's sampler and schedule), launch times
    rounded to the 1 ms physics grid."""
    out, t = [], t0_s
    for j in range(n):
        t = round(t + serve_wait_s(seed, j, config.serve), 3)
        out.append(sample_serve(serve_rng(seed, j), config.serve, config.shuttle,
                                config.robot.base_xy_m, t, serve_index=j))  # fmt: skip
    return out


@dataclass
class StrikerBench:
    diagram: object
    plant: object
    handles: object
    striker: ModelBasedStriker
    oracle: OracleCrossing
    logger: object
    simulator: Simulator
    serves: list
    foot_home_z_m: tuple = ()


def build_bench(config, serves: list[ServeRecord], oracle_delay_s: float = 0.1) -> StrikerBench:
    """Build the bench diagram and put the robot in its home stance (see the module docstring)."""
    builder = DiagramBuilder()
    plant, sg, handles = add_runtime_plant(builder, config)
    apply_stance_gains(plant, handles, config.striker)
    plant.Finalize()
    reach = None
    if hit_search_enabled(config.striker):
        from hb_drake.diagrams.rally_build import standing_reach_indicator

        reach = standing_reach_indicator(config)
    striker = builder.AddNamedSystem("striker", ModelBasedStriker(plant, handles, config,
                                                                  reach_indicator=reach))
    oracle = builder.AddNamedSystem("oracle", OracleCrossing(serves, oracle_delay_s))
    mi = handles.model_instance
    builder.Connect(plant.get_state_output_port(mi), striker.GetInputPort("robot_state"))
    builder.Connect(oracle.GetOutputPort("predicted_crossing"),
                    striker.GetInputPort("predicted_crossing"))  # fmt: skip
    builder.Connect(oracle.GetOutputPort("shuttle_estimate"),
                    striker.GetInputPort("shuttle_estimate"))  # fmt: skip
    builder.Connect(oracle.GetOutputPort("estimator_status"),
                    striker.GetInputPort("estimator_status"))  # fmt: skip
    builder.Connect(striker.GetOutputPort("desired_state"), plant.get_desired_state_input_port(mi))
    if config.striker.feedforward:  # added to the PD actuators' output by the plant
        builder.Connect(striker.GetOutputPort("feedforward_torque"),
                        plant.get_actuation_input_port(mi))  # fmt: skip
    logger = LogVectorOutput(plant.get_state_output_port(mi), builder, config.sim.time_step_s)
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    set_home_state(plant, pc, handles, config.robot.base_xy_m, config.robot.base_yaw_rad)
    plant.SetFreeBodyPose(pc, handles.shuttle, RigidTransform(list(_PARK_SHUTTLE_C_M)))
    sim.Initialize()
    foot_z = tuple(float(plant.EvalBodyPoseInWorld(pc, f).translation()[2]) for f in handles.feet)
    return StrikerBench(diagram, plant, handles, striker, oracle, logger, sim, list(serves),
                        foot_z)  # fmt: skip


@dataclass(frozen=True)
class BenchServe:
    """One serve on the bench: the referee's record plus what the bench measures.

    Attributes:
        result: the referee's ``ServeOutcome`` (outcome, stroke, contact time, landing xy).
        racket_speed_mps: |racket velocity| at the contact point at the hit (nan: no hit).
        planned_speed_mps: the plan's racket speed at the hit (nan: no swing planned).
        planned_exit_v_C_mps: the plan's shuttle exit velocity (the aim's, nan: no swing).
        miss_distance_m: closest shuttle-to-string-bed-centre distance (racket frame).
        p_hit_C_m: the plan's chosen hit point (nan: no swing planned).
        p_target_C_m: the plan's return target on the floor (nan: no swing planned).
        exit_v_C_mps, landing_C_m: the return's exit velocity and landing point (nan: no hit).
        landing_error_m: |landing - target| in the floor plane for a SUCCESS, else nan.
        tracking_error_rad: |q - q_d| (2-norm over the waist and right-arm swing joints) at
            the planned hit time (nan: no swing planned).
        racket_error_m: |racket centre - planned hit point| at the planned hit time.
        n_contact_W, v_contact_W_mps, v_in_W_mps: face normal, racket and shuttle velocity at
            the contact (nan: no hit).
    """

    result: ServeOutcome
    racket_speed_mps: float = float("nan")
    planned_speed_mps: float = float("nan")
    planned_exit_v_C_mps: tuple = (np.nan,) * 3
    miss_distance_m: float = float("nan")
    p_hit_C_m: tuple = (np.nan,) * 3
    p_target_C_m: tuple = (np.nan,) * 3
    exit_v_C_mps: tuple = (np.nan,) * 3
    landing_C_m: tuple = (np.nan,) * 3
    landing_error_m: float = float("nan")
    n_contact_W: tuple = (np.nan,) * 3
    v_contact_W_mps: tuple = (np.nan,) * 3
    v_in_W_mps: tuple = (np.nan,) * 3
    tracking_error_rad: float = float("nan")
    racket_error_m: float = float("nan")
    no_swing_reason: str = ""  # a plan was made for the serve but does not swing: why

    @property
    def outcome(self) -> Outcome:
        return self.result.outcome

    @property
    def stroke(self) -> Stroke:
        return self.result.stroke


def _result(rec: ServeRecord, outcome: Outcome, stroke=Stroke.NONE, contact_t_s=-1.0,
            landing_xy=(0.0, 0.0), fell=False) -> ServeOutcome:  # fmt: skip
    return ServeOutcome(serve_index=rec.serve_index, serve_t_s=rec.t_s, contact_t_s=contact_t_s,
                        outcome=outcome, stroke=stroke, landing_xy_m=tuple(landing_xy),
                        fell=fell, predicted=False)  # fmt: skip


def _plan_fields(rec: ServeRecord, plan: StrikePlan | None) -> dict:
    """The plan's hit point, target and racket speed if it was made for this serve's crossing
    (for a resting plan made for it: why it does not swing)."""
    if plan is None or abs(plan.t_cross_s - (rec.t_s + rec.flight_time_s)) > 0.3:
        return {}
    if not plan.swing:
        return dict(no_swing_reason=plan.ik_info.get("no_swing_reason", ""))
    return dict(planned_speed_mps=float(np.linalg.norm(plan.v_racket_W_mps)),
                planned_exit_v_C_mps=tuple(map(float, plan.v_out_C_mps)),
                p_hit_C_m=tuple(map(float, plan.p_hit_C_m)),
                p_target_C_m=tuple(map(float, plan.p_target_C_m)))


def _tracking_at_hit(bench: StrikerBench, plan: StrikePlan, t_log, x_log, ctx) -> dict:
    """Joint tracking error of the swing joints and racket-centre error at the planned hit."""
    from hb_drake.kinematics.racket_arm_ik import SWING_JOINT_NAMES
    from hb_drake.models.robot_table import JOINT_NAMES

    if t_log.size == 0 or not (t_log[0] <= plan.t_hit_s <= t_log[-1]):
        return {}
    plant, h = bench.plant, bench.handles
    i = int(np.argmin(np.abs(t_log - plan.t_hit_s)))
    plant.SetPositionsAndVelocities(ctx, h.model_instance, x_log[:, i])
    cols = [JOINT_NAMES.index(n) for n in SWING_JOINT_NAMES]
    q = plant.GetPositions(ctx)[h.joint_position_indices(plant)]
    err = q[cols] - plan.traj.value(float(t_log[i]))[cols]
    p_R = plant.EvalBodyPoseInWorld(ctx, h.racket).translation()
    return dict(tracking_error_rad=float(np.linalg.norm(err)),
                racket_error_m=float(np.linalg.norm(p_R - np.asarray(plan.p_hit_C_m))))


def score_serve(bench: StrikerBench, rec: ServeRecord, t_log: np.ndarray, x_log: np.ndarray,
                court, params, plan: StrikePlan | None = None) -> BenchServe:  # fmt: skip
    """Hit detection and return flight for one serve from the logged robot states (1 kHz)."""
    plant, h = bench.plant, bench.handles
    mi = h.model_instance
    ctx = plant.CreateDefaultContext()
    planned = _plan_fields(rec, plan)
    if "planned_speed_mps" in planned:
        planned.update(_tracking_at_hit(bench, plan, t_log, x_log, ctx))
    tt, p_S, v_S = _flight_table(rec, 1e-3, _AFTER_CROSSING_S)
    t_cross = rec.t_s + rec.flight_time_s
    sel = np.nonzero((t_log >= t_cross - 0.3) & (t_log <= t_cross + _AFTER_CROSSING_S - 0.01))[0]
    prev = None
    best_d = np.inf
    for i in sel:
        k = int(round((t_log[i] - rec.t_s) * 1000.0))
        if k < 0 or k >= len(tt):
            continue
        plant.SetPositionsAndVelocities(ctx, mi, x_log[:, i])
        X_WR = plant.EvalBodyPoseInWorld(ctx, h.racket)
        p_R = X_WR.inverse().multiply(p_S[k])
        best_d = min(best_d, float(np.linalg.norm(p_R)))
        if prev is not None:
            p_R0, X0, V0, k0, airborne0 = prev
            # Relative path over the step: shuttle in the racket frame at both ends.
            hit, s, side = swept_hit(p_R0, p_R, params)
            if bool(hit):
                n_W = X0.rotation().matrix()[:, 2] * float(side)
                p_c = p_S[k0] + float(s) * (p_S[k] - p_S[k0])
                v_c = V0.translational() + np.cross(V0.rotational(), p_c - X0.translation())
                v_out = impact_velocity(v_S[k0], v_c, n_W, params)
                net_z = sp.net_crossing_height(p_c, v_out, rec.k_per_m)
                land = sp.landing_point(p_c, v_out, rec.k_per_m)
                outcome = classify_return(net_z >= court.net_height_m, land[:2], court)
                stroke = Stroke.J if airborne0 else (Stroke.F if side > 0 else Stroke.B)
                err = np.nan
                if outcome == Outcome.SUCCESS and "p_target_C_m" in planned:
                    err = float(np.linalg.norm(land[:2] - np.asarray(planned["p_target_C_m"])[:2]))
                return BenchServe(
                    _result(rec, outcome, stroke, float(t_log[prev_i]), land[:2]),
                    racket_speed_mps=float(np.linalg.norm(v_c)), miss_distance_m=best_d,
                    exit_v_C_mps=tuple(v_out), landing_C_m=tuple(land), landing_error_m=err,
                    n_contact_W=tuple(n_W), v_contact_W_mps=tuple(v_c),
                    v_in_W_mps=tuple(v_S[k0]), **planned)  # fmt: skip
        V = plant.EvalBodySpatialVelocityInWorld(ctx, h.racket)
        airborne = all(plant.EvalBodyPoseInWorld(ctx, f).translation()[2] > z0 + _AIRBORNE_M
                       for f, z0 in zip(h.feet, bench.foot_home_z_m))  # fmt: skip
        prev, prev_i = (p_R, X_WR, V, k, airborne), i
    return BenchServe(_result(rec, Outcome.MISS), miss_distance_m=best_d, **planned)


def run_bench(bench: StrikerBench, config, progress: bool = False) -> dict:
    """Play every serve of the bench; returns per-serve ``BenchServe`` records, the referee's
    metrics (sr, sr_f, sr_b, sr_j, ac, hits, falls, ...), the landing error of the successful
    returns and timing."""
    from tqdm import tqdm

    striker = bench.striker
    params = striker.string_bed_params
    plant, h, sim = bench.plant, bench.handles, bench.simulator
    pc = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    log = bench.logger.FindMutableLog(sim.get_mutable_context())
    records, falls = [], 0
    profile0 = (striker.controller.profile.plans, striker.controller.profile.wall_s)
    wall0 = time.perf_counter()
    bar = tqdm(bench.serves, disable=not progress, desc="serves")
    for rec in bar:
        sim.AdvanceTo(rec.t_s + rec.flight_time_s + _AFTER_CROSSING_S)
        t_log, x_log = log.sample_times().copy(), log.data().copy()
        log.Clear()
        sctx = striker.GetMyMutableContextFromRoot(sim.get_mutable_context())
        z = plant.EvalBodyPoseInWorld(pc, h.pelvis).translation()[2]
        # The instance's q is the plant's q (the world holds no other dofs): pelvis z index.
        pelvis_z = x_log[h.pelvis.floating_positions_start() + 6] if x_log.size else [z]
        if min(np.min(pelvis_z), z) < _FALL_PELVIS_Z_M:
            falls += 1
            records.append(BenchServe(_result(rec, Outcome.FALL, fell=True),
                                      **_plan_fields(rec, striker.plan(sctx))))  # fmt: skip
            # Stand the robot up again and restart the striker (plan and balance state) so the
            # remaining serves are measured from a fresh stance.
            set_home_state(plant, pc, h, config.robot.base_xy_m, config.robot.base_yaw_rad)
            striker.restart(sctx)
            continue
        records.append(score_serve(bench, rec, t_log, x_log, config.court, params,
                                   striker.plan(sctx)))  # fmt: skip
        if progress:
            n_ok = sum(r.outcome == Outcome.SUCCESS for r in records)
            bar.set_postfix(sr=f"{n_ok / len(records):.2f}")
    wall = time.perf_counter() - wall0
    sim_t = sim.get_context().get_time()
    m = dict(zip(MetricsView.get_fields(),
                 compute_metrics([r.result for r in records], falls).tolist()))
    for key in ("serves", "hits", "successes", "falls"):
        m[key] = int(m[key])
    errs = np.array([r.landing_error_m for r in records if np.isfinite(r.landing_error_m)])
    return dict(
        outcomes=records, **m,
        landing_error_mean_m=float(errs.mean()) if errs.size else float("nan"),
        landing_error_p90_m=float(np.percentile(errs, 90)) if errs.size else float("nan"),
        sim_time_s=sim_t, wall_time_s=wall, real_time_factor=sim_t / wall,
        plans=striker.controller.profile.plans - profile0[0],
        plan_wall_s=striker.controller.profile.wall_s - profile0[1],
    )
