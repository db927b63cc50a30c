"""A self-contained test bench for the model-based striker (tests and ``benchmarks/striker.py``).

Diagram: MultibodyPlant (G1 + racket + court, 1 kHz, SAP) with the stance gains, the
ModelBasedStriker, and an :class:`OracleCrossing` source that knows the true serves (the
predicted crossing = the serve's target crossing, the shuttle estimate = the true flight state,
both from ``hb_drake.physics.drag``), available ``oracle_delay_s`` after each launch.

The shuttle is flown analytically, not by the plant (the plant's shuttle is parked far away):
a 5 g shuttle does not move the robot, so the robot's motion is the same either way, and the
hit is evaluated afterwards from the logged robot state at 1 kHz with the shared string-bed model
(``hb_drake.physics.impact.swept_hit`` / ``impact_velocity``, once per physics step exactly as the
RacketImpact system does in the rally diagram), then the return is flown to the floor.

Outcomes per serve: "success" (hit, over the net, lands in the opponent's singles region),
"out" (hit, lands outside), "net" (hit, does not clear the net), "miss" (no hit), "fall".
Stroke: "F" forehand face, "B" backhand face, "J" a serve from the jump branch that was hit,
"none" when not hit.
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
from hb_drake.control.stance_gains import apply_stance_gains
from hb_drake.models.drake_plant import add_runtime_plant, set_home_state
from hb_drake.physics.drag import propagate
from hb_drake.physics.impact import impact_velocity, swept_hit
from hb_drake.physics.serves import ServeRecord, sample_serve, serve_rng, serve_wait_s
from hb_drake.systems.model_based_striker import ModelBasedStriker, default_string_bed_params

_PARK_SHUTTLE_C_M = (0.0, 6.0, 0.014)  # off court, beside the net post, resting on the floor
_FALL_PELVIS_Z_M = 0.45  # pelvis below this (standing: 0.78 m) = a fall
_AFTER_CROSSING_S = 0.35  # simulate this long after each crossing before scoring


def _flight_table(rec: ServeRecord, dt_s: float, extra_s: float):
    t, p, v = propagate(rec.p0_C_m, rec.v0_C_mps, rec.k_per_m, rec.flight_time_s + extra_s, dt_s)
    return rec.t_s + t, p, v


class OracleCrossing(LeafSystem):
    """Predicted crossing and shuttle estimate from the true serves (a perfect estimator).

    Output ports: "predicted_crossing" (5: t_s, p_C_m (3), valid), "shuttle_estimate"
    (7: p_C_m, v_C_mps, valid). The serves are construction data (constant), not state.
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


def build_bench(config, serves: list[ServeRecord], oracle_delay_s: float = 0.1) -> StrikerBench:
    """Build the bench diagram and put the robot in its home stance (see the module docstring)."""
    builder = DiagramBuilder()
    plant, sg, handles = add_runtime_plant(builder, config)
    apply_stance_gains(plant, handles, config.striker)
    plant.Finalize()
    striker = builder.AddNamedSystem("striker", ModelBasedStriker(plant, handles, config))
    oracle = builder.AddNamedSystem("oracle", OracleCrossing(serves, oracle_delay_s))
    mi = handles.model_instance
    builder.Connect(plant.get_state_output_port(mi), striker.GetInputPort("robot_state"))
    builder.Connect(oracle.GetOutputPort("predicted_crossing"),
                    striker.GetInputPort("predicted_crossing"))  # fmt: skip
    builder.Connect(oracle.GetOutputPort("shuttle_estimate"),
                    striker.GetInputPort("shuttle_estimate"))  # fmt: skip
    builder.Connect(striker.GetOutputPort("desired_state"), plant.get_desired_state_input_port(mi))
    logger = LogVectorOutput(plant.get_state_output_port(mi), builder, config.sim.time_step_s)
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    set_home_state(plant, pc, handles, config.robot.base_xy_m, config.robot.base_yaw_rad)
    plant.SetFreeBodyPose(pc, handles.shuttle, RigidTransform(list(_PARK_SHUTTLE_C_M)))
    sim.Initialize()
    return StrikerBench(diagram, plant, handles, striker, oracle, logger, sim, list(serves))


@dataclass(frozen=True)
class ServeOutcome:
    serve_index: int
    outcome: str
    stroke: str
    contact_t_s: float
    racket_speed_mps: float
    exit_v_C_mps: tuple
    landing_C_m: tuple
    miss_distance_m: float  # closest shuttle-to-string-bed-centre distance (racket frame)
    n_contact_W: tuple = (np.nan,) * 3  # face normal toward the shuttle at the contact
    v_contact_W_mps: tuple = (np.nan,) * 3  # racket velocity at the contact point
    v_in_W_mps: tuple = (np.nan,) * 3  # shuttle velocity before the contact


def score_serve(bench: StrikerBench, rec: ServeRecord, t_log: np.ndarray, x_log: np.ndarray,
                court, params) -> ServeOutcome:  # fmt: skip
    """Hit detection and return flight for one serve from the logged robot states (1 kHz)."""
    plant, h = bench.plant, bench.handles
    mi = h.model_instance
    ctx = plant.CreateDefaultContext()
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
            p_R0, X0, V0, k0 = prev
            # Relative path over the step: shuttle in the racket frame at both ends.
            hit, s, side = swept_hit(p_R0, p_R, params)
            if bool(hit):
                n_W = X0.rotation().matrix()[:, 2] * float(side)
                p_c = p_S[k0] + float(s) * (p_S[k] - p_S[k0])
                v_c = V0.translational() + np.cross(V0.rotational(), p_c - X0.translation())
                v_out = impact_velocity(v_S[k0], v_c, n_W, params)
                net_z = sp.net_crossing_height(p_c, v_out, rec.k_per_m)
                land = sp.landing_point(p_c, v_out, rec.k_per_m)
                if net_z < court.net_height_m:
                    outcome = "net"
                elif bool(court.in_landing_region(land[0], land[1])):
                    outcome = "success"
                else:
                    outcome = "out"
                stroke = "J" if rec.needs_jump else ("F" if side > 0 else "B")
                return ServeOutcome(rec.serve_index, outcome, stroke, float(t_log[prev_i]),
                                    float(np.linalg.norm(v_c)), tuple(v_out), tuple(land),
                                    best_d, tuple(n_W), tuple(v_c), tuple(v_S[k0]))  # fmt: skip
        V = plant.EvalBodySpatialVelocityInWorld(ctx, h.racket)
        prev, prev_i = (p_R, X_WR, V, k), i
    return ServeOutcome(rec.serve_index, "miss", "none", float("nan"), float("nan"),
                        (np.nan,) * 3, (np.nan,) * 3, best_d)  # fmt: skip


def run_bench(bench: StrikerBench, config, progress: bool = False) -> dict:
    """Play every serve of the bench; returns per-serve outcomes, metrics and timing."""
    from tqdm import tqdm

    params = default_string_bed_params()
    plant, h, sim = bench.plant, bench.handles, bench.simulator
    pc = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    log = bench.logger.FindMutableLog(sim.get_mutable_context())
    outcomes, falls = [], 0
    plans, plan_wall = 0, 0.0  # summed over striker restarts
    wall0 = time.perf_counter()
    for rec in tqdm(bench.serves, disable=not progress, desc="serves"):
        sim.AdvanceTo(rec.t_s + rec.flight_time_s + _AFTER_CROSSING_S)
        t_log, x_log = log.sample_times().copy(), log.data().copy()
        log.Clear()
        z = plant.EvalBodyPoseInWorld(pc, h.pelvis).translation()[2]
        # The instance's q is the plant's q (the world holds no other dofs): pelvis z index.
        pelvis_z = x_log[h.pelvis.floating_positions_start() + 6] if x_log.size else [z]
        if min(np.min(pelvis_z), z) < _FALL_PELVIS_Z_M:
            falls += 1
            outcomes.append(ServeOutcome(rec.serve_index, "fall", "none", float("nan"),
                                         float("nan"), (np.nan,) * 3, (np.nan,) * 3, np.nan))
            # Stand the robot up again and restart the striker (plan and balance state) so the
            # remaining serves are measured from a fresh stance (the rally diagram does not).
            set_home_state(plant, pc, h, config.robot.base_xy_m, config.robot.base_yaw_rad)
            sctx = bench.striker.GetMyMutableContextFromRoot(sim.get_mutable_context())
            plans += bench.striker.plan(sctx).n_plans
            plan_wall += bench.striker.plan(sctx).plan_wall_s
            bench.striker.restart(sctx)
            continue
        outcomes.append(score_serve(bench, rec, t_log, x_log, config.court, params))
    wall = time.perf_counter() - wall0
    sim_t = sim.get_context().get_time()
    plan = bench.striker.plan(bench.striker.GetMyContextFromRoot(sim.get_context()))
    n = len(outcomes)
    succ = [o for o in outcomes if o.outcome == "success"]
    hits = [o for o in outcomes if o.outcome in ("success", "out", "net")]
    return dict(
        outcomes=outcomes, serves=n, hits=len(hits), successes=len(succ),
        sr=len(succ) / max(n, 1),
        sr_f=sum(o.stroke == "F" for o in succ) / max(n, 1),
        sr_b=sum(o.stroke == "B" for o in succ) / max(n, 1),
        sr_j=sum(o.stroke == "J" for o in succ) / max(n, 1),
        falls=falls, sim_time_s=sim_t, wall_time_s=wall, real_time_factor=sim_t / wall,
        plans=plans + plan.n_plans, plan_wall_s=plan_wall + plan.plan_wall_s,
    )
