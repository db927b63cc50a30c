"""Legwork bench: the G1 on the runtime plant with the BalanceController and Legwork playing one
hand-given plan — a jump (apex height and time, both feet off the floor at the apex, landing
without a fall) or a side step (the foot's final placement against the planned one).

    python -m benchmarks.run legwork
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from benchmarks.registry import Figure, benchmark

FALL_PELVIS_Z_M = 0.5


@dataclass
class LegworkBench:
    diagram: object
    plant: object
    robot: object
    balance: object
    legwork: object


def scaled_striker(striker_cfg, gain_scale: float):
    """The striker config with legs/waist at ``gain_scale`` x the table's kp (kd by the square
    root), arms at gain_scale / 5 (at least 1x)."""
    f = float(gain_scale)
    r = np.sqrt(f)
    return dataclasses.replace(striker_cfg, leg_kp_scale=f, leg_kd_scale=r, waist_kp_scale=f,
                               waist_kd_scale=r, arm_kp_scale=max(1.0, f / 5),
                               arm_kd_scale=max(1.0, np.sqrt(f / 5)))  # fmt: skip


def ready_posture(config) -> np.ndarray:
    """The striker's ready posture (29, rad): the waist and arms the rally holds between
    strokes, racket up in front (at the home posture it hangs 0.15 m above the floor and a
    crouch puts it on the floor)."""
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.control.striker_controller import StrikerController
    from hb_drake.models.drake_plant import add_runtime_plant

    plant, _, robot = add_runtime_plant(DiagramBuilder(), config)
    plant.Finalize()
    # The ready posture does not depend on where along the flight the striker hits: no
    # reachability map is needed for it.
    still = dataclasses.replace(config, striker=dataclasses.replace(config.striker,
                                                                    hit_search_step_s=0.0))
    return StrikerController(plant, robot, still).q_ready


def build_legwork_bench(config, gain_scale: float = 1.0, jump=None) -> LegworkBench:
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Adder, ConstantVectorSource

    from hb_drake.control.stance_gains import apply_stance_gains
    from hb_drake.models.drake_plant import add_runtime_plant
    from hb_drake.models.robot_table import robot_table
    from hb_drake.systems.balance_controller import BalanceController
    from hb_drake.systems.legwork import Legwork
    from hb_drake.control.stance_drive import DriveGains
    from hb_drake.systems.stance_drive import StanceDrive

    builder = DiagramBuilder()
    plant, _, robot = add_runtime_plant(builder, config)
    apply_stance_gains(plant, robot, scaled_striker(config.striker, gain_scale))
    plant.Finalize()
    inst = robot.model_instance
    home = robot_table().home_q_rad().astype(float)
    hold = ready_posture(config)
    hold[:12] = home[:12]  # Legwork's leg offsets are from the home legs
    src = builder.AddSystem(ConstantVectorSource(np.concatenate([hold, np.zeros(len(home))])))
    legwork = builder.AddSystem(Legwork(plant, robot, config, jump=jump))
    add = builder.AddSystem(Adder(2, 2 * len(home)))
    builder.Connect(src.get_output_port(), add.get_input_port(0))
    builder.Connect(legwork.GetOutputPort("leg_offset"), add.get_input_port(1))
    builder.Connect(add.get_output_port(), plant.get_desired_state_input_port(inst))
    balance = builder.AddSystem(BalanceController(plant, robot, config.balance))
    state = plant.get_state_output_port(inst)
    builder.Connect(state, balance.GetInputPort("robot_state"))
    builder.Connect(state, legwork.GetInputPort("robot_state"))
    builder.Connect(add.get_output_port(), balance.GetInputPort("desired_state"))
    builder.Connect(legwork.GetOutputPort("support"), balance.GetInputPort("support"))
    builder.Connect(legwork.GetOutputPort("com_reference"), balance.GetInputPort("com_reference"))
    builder.Connect(legwork.GetOutputPort("momentum_gains"),
                    balance.GetInputPort("momentum_gains"))  # fmt: skip
    drive = builder.AddSystem(StanceDrive(plant, robot, config.striker.command_rate_hz,
                                          config.balance.planted_height_m,
                                          DriveGains(**dataclasses.asdict(config.legwork.drive))))
    builder.Connect(state, drive.GetInputPort("robot_state"))
    builder.Connect(balance.GetOutputPort("actuation"), drive.GetInputPort("balance_actuation"))
    builder.Connect(legwork.GetOutputPort("jump_phase"), drive.GetInputPort("jump_phase"))
    builder.Connect(legwork.GetOutputPort("com_reference"), drive.GetInputPort("com_reference"))
    builder.Connect(legwork.GetOutputPort("pelvis_pitch"), drive.GetInputPort("pelvis_pitch"))
    builder.Connect(drive.GetOutputPort("actuation"), plant.get_actuation_input_port(inst))
    crossing = builder.AddSystem(ConstantVectorSource(np.zeros(5)))  # nothing predicted
    builder.Connect(crossing.get_output_port(), legwork.GetInputPort("predicted_crossing"))
    return LegworkBench(builder.Build(), plant, robot, balance, legwork)


def _start(bench: LegworkBench, config):
    from pydrake.systems.analysis import Simulator

    from hb_drake.models.drake_plant import set_home_state

    sim = Simulator(bench.diagram)
    root = sim.get_mutable_context()
    pctx = bench.plant.GetMyMutableContextFromRoot(root)
    set_home_state(bench.plant, pctx, bench.robot, config.robot.base_xy_m,
                   config.robot.base_yaw_rad)  # fmt: skip
    q_idx = bench.robot.joint_position_indices(bench.plant)
    q_all = bench.plant.GetPositions(pctx)
    q_all[q_idx[12:]] = ready_posture(config)[12:]  # start at the held waist and arms
    bench.plant.SetPositions(pctx, q_all)
    sim.Initialize()
    return sim, root, pctx


def _scratch_at(bench, pctx):
    ctx = bench.plant.CreateDefaultContext()
    bench.plant.SetPositionsAndVelocities(ctx, bench.plant.GetPositionsAndVelocities(pctx))
    return ctx


def run_jump(config, z_cross_m: float = 2.15, gain_scale: float = 1.0, t_plan_s: float = 0.5,
             lead_s: float = 1.2, params=None) -> dict:  # fmt: skip
    """Stand, plan a jump for a crossing at ``z_cross_m`` ``lead_s`` after ``t_plan_s``, play it;
    report the planned and reached CoM apex, the feet's lowest corner and the pelvis's rise over
    its height at planning (m) at the planned apex, the centroidal angular momentum's size at
    the planned take-off (kg m^2/s), how far the feet's midpoint moved over the floor (m),
    whether it fell and the pelvis height after landing."""
    from hb_drake.control.balance_model import DrakeBalanceModel
    from hb_drake.control.jump import JumpParams, plan_jump

    params = params or JumpParams(**dataclasses.asdict(config.legwork.jump))
    bench = build_legwork_bench(config, gain_scale, jump=params)
    sim, root, pctx = _start(bench, config)
    sim.AdvanceTo(t_plan_s)
    plant, robot = bench.plant, bench.robot
    plan = plan_jump(plant, _scratch_at(bench, pctx), robot, z_cross_m, t_plan_s + lead_s,
                     params, t_plan_s)  # fmt: skip
    if plan is None:
        raise ValueError("no time for the jump: raise lead_s")
    bench.legwork.set_plan(bench.legwork.GetMyMutableContextFromRoot(root), plan)
    model = DrakeBalanceModel(plant, robot)
    t_apex = plan.events["t_apex_s"]
    com_z, ts, lowest_at_apex, fell = [], [], np.nan, False
    pelvis_z0 = float(plant.EvalBodyPoseInWorld(pctx, robot.pelvis).translation()[2])
    feet_xy0 = np.mean([plant.EvalBodyPoseInWorld(pctx, b).translation()[:2] for b in robot.feet],
                       axis=0)  # fmt: skip
    pelvis_rise_at_apex, L_takeoff = np.nan, np.full(3, np.nan)
    t_takeoff = plan.events["t_takeoff_s"]
    wall0 = time.perf_counter()
    t = t_plan_s
    while t < plan.end_s + 0.5:
        t += 0.005
        sim.AdvanceTo(t)
        com_z.append(model.com_state(pctx)[0][2])
        ts.append(t)
        if abs(t - t_takeoff) < 0.0025 + 1e-9:
            L_takeoff = model.com_state(pctx)[2]
        if abs(t - t_apex) < 0.0025 + 1e-9:
            lowest_at_apex = float(np.vstack(model.corners_W(pctx))[:, 2].min())
            pelvis_rise_at_apex = float(plant.EvalBodyPoseInWorld(pctx, robot.pelvis)
                                        .translation()[2]) - pelvis_z0  # fmt: skip
        if plant.EvalBodyPoseInWorld(pctx, robot.pelvis).translation()[2] < FALL_PELVIS_Z_M:
            fell = True
            break
    com_z, ts = np.array(com_z), np.array(ts)
    feet_xy1 = np.mean([plant.EvalBodyPoseInWorld(pctx, b).translation()[:2] for b in robot.feet],
                       axis=0)  # fmt: skip
    i = int(np.argmax(com_z))
    return {"plan": plan, "planned_apex_com_z_m": plan.events["apex_com_z_m"],
            "standing_com_z_m": float(plan.com_p_W[0, 2]), "apex_com_z_m": float(com_z[i]),
            "apex_t_s": float(ts[i]), "planned_apex_t_s": t_apex,
            "lowest_corner_at_apex_m": lowest_at_apex, "fell": fell,
            "pelvis_rise_at_apex_m": pelvis_rise_at_apex,
            "takeoff_L_kgm2ps": float(np.linalg.norm(L_takeoff)),
            "feet_moved_m": float(np.linalg.norm(feet_xy1 - feet_xy0)),
            "final_pelvis_z_m": float(plant.EvalBodyPoseInWorld(pctx, robot.pelvis)
                                      .translation()[2]),
            "wall_s": time.perf_counter() - wall0}  # fmt: skip


def _side_step_now(bench, pctx, t_s: float, offset_m: float, p):
    """The side step moving the body ``offset_m`` (+ left) from the bench's robot now (``t_s``),
    timed as soon as it can be, with no return."""
    from hb_drake.control.footwork import moves_duration_s, plan_side_step, step_moves

    t_hit = t_s + moves_duration_s(len(step_moves(offset_m, p)), p) + p.settle_before_hit_s
    return plan_side_step(bench.plant, _scratch_at(bench, pctx), bench.robot, t_s, offset_m,
                          t_hit, p, with_return=False)  # fmt: skip


def _play_plan(bench, sim, root, pctx, plan, tail_s: float = 0.5, until_s: float | None = None,
               set_plan: bool = True) -> bool:  # fmt: skip
    """Play ``plan`` on the bench from now until ``tail_s`` after its end (or until ``until_s``),
    in 10 ms steps (``set_plan`` False: the plan is already active); True (and stopped there)
    when the pelvis falls below ``FALL_PELVIS_Z_M``."""
    plant, robot = bench.plant, bench.robot
    if set_plan:
        bench.legwork.set_plan(bench.legwork.GetMyMutableContextFromRoot(root), plan)
    t = root.get_time()
    t_stop = plan.end_s + tail_s if until_s is None else until_s
    while t < t_stop - 1e-9:
        t += 0.01
        sim.AdvanceTo(t)
        if plant.EvalBodyPoseInWorld(pctx, robot.pelvis).translation()[2] < FALL_PELVIS_Z_M:
            return True
    return False


def run_side_step(config, offset_m: float = 0.1, gain_scale: float = 1.0,
                  t_plan_s: float = 0.5, params=None) -> dict:  # fmt: skip
    """Stand, plan a side step moving the body ``offset_m`` (+ left) with no return, play it;
    report each planned step's landing placement error (foot body origin, m), how far the feet
    that do not step slid (m) and falls."""
    from hb_drake.control.footwork import FootworkParams

    p = params or FootworkParams(**dataclasses.asdict(config.legwork.footwork))
    bench = build_legwork_bench(config, gain_scale)
    sim, root, pctx = _start(bench, config)
    sim.AdvanceTo(t_plan_s)
    plant, robot = bench.plant, bench.robot
    plan = _side_step_now(bench, pctx, t_plan_s, offset_m, p)
    p_start = [plant.EvalBodyPoseInWorld(pctx, f).translation().copy() for f in robot.feet]
    fell = _play_plan(bench, sim, root, pctx, plan)
    errors = []
    for s in plan.steps:
        p_now = plant.EvalBodyPoseInWorld(pctx, robot.feet[s.foot]).translation()
        errors.append(float(np.linalg.norm(p_now - s.p_to_W)))
    stepped = {s.foot for s in plan.steps}
    slip = [float(np.linalg.norm(plant.EvalBodyPoseInWorld(pctx, robot.feet[j]).translation()
                                 - p_start[j])) for j in range(2) if j not in stepped]
    return {"plan": plan, "placement_error_m": errors, "support_slip_m": slip, "fell": fell,
            "ik_residual": plan.events.get("ik_residual")}


def run_lean(config, offset_m: float = 0.08, gain_scale: float = 1.0, t_plan_s: float = 0.5,
             params=None) -> dict:  # fmt: skip
    """Stand, plan a lean moving the body ``offset_m`` (+ left) in place as soon as it can be,
    for a hit 0.1 s after, and play it with its shift back; report the pelvis' lateral move at
    the hit against the plan's CoM move (m), how far each foot slid over the whole lean (m),
    and falls."""
    from hb_drake.control.footwork import FootworkParams
    from hb_drake.control.lean import LeanParams, body_shift_W, plan_lean

    p = params or LeanParams(**dataclasses.asdict(config.legwork.lean))
    fw = FootworkParams(**dataclasses.asdict(config.legwork.footwork))
    bench = build_legwork_bench(config, gain_scale)
    sim, root, pctx = _start(bench, config)
    sim.AdvanceTo(t_plan_s)
    plant, robot = bench.plant, bench.robot
    t_hit = t_plan_s + p.hold_s + p.shift_s + p.settle_before_hit_s
    plan = plan_lean(plant, _scratch_at(bench, pctx), robot, t_plan_s, offset_m, t_hit, p, fw)
    y_W = plant.EvalBodyPoseInWorld(pctx, robot.pelvis).rotation().matrix()[:, 1]
    feet0 = [plant.EvalBodyPoseInWorld(pctx, f).translation().copy() for f in robot.feet]
    pelvis0 = plant.EvalBodyPoseInWorld(pctx, robot.pelvis).translation().copy()
    fell = _play_plan(bench, sim, root, pctx, plan, until_s=t_hit)
    move = float((plant.EvalBodyPoseInWorld(pctx, robot.pelvis).translation() - pelvis0) @ y_W)
    fell = fell or _play_plan(bench, sim, root, pctx, plan, set_plan=False)
    slip = [float(np.linalg.norm(plant.EvalBodyPoseInWorld(pctx, f).translation() - p0))
            for f, p0 in zip(robot.feet, feet0)]  # fmt: skip
    return {"plan": plan, "pelvis_move_at_hit_m": move, "fell": fell,
            "planned_com_move_m": float(body_shift_W(plan, t_plan_s, t_hit) @ y_W),
            "foot_slip_m": slip, "ik_residual": plan.events.get("ik_residual")}


def run_stance_return(config, offset_m: float = 0.03, gain_scale: float = 1.0,
                      t_plan_s: float = 0.5, params=None) -> dict:  # fmt: skip
    """Stand, side-step the body ``offset_m`` (no return: the stance is left off home), then plan
    the stance return from where the feet stand and play it; report each foot's distance (m)
    and heading error (rad) from its home pose before and after, and falls."""
    from hb_drake.control.footwork import FootworkParams
    from hb_drake.control.leg_plan import foot_poses
    from hb_drake.control.stance_return import (StanceReturnParams, home_foot_poses,
                                                plan_stance_return, stance_errors)  # fmt: skip

    fw = params or FootworkParams(**dataclasses.asdict(config.legwork.footwork))
    bench = build_legwork_bench(config, gain_scale)
    plant, robot = bench.plant, bench.robot
    X_home = home_foot_poses(plant, robot, config.robot.base_xy_m, config.robot.base_yaw_rad)
    sim, root, pctx = _start(bench, config)
    sim.AdvanceTo(t_plan_s)
    fell = _play_plan(bench, sim, root, pctx, _side_step_now(bench, pctx, t_plan_s, offset_m, fw))
    before = stance_errors(foot_poses(plant, pctx, robot), X_home)
    plan = None
    if not fell:
        plan = plan_stance_return(plant, _scratch_at(bench, pctx), robot, root.get_time(),
                                  X_home, fw, StanceReturnParams())  # fmt: skip
        if plan is not None:
            fell = _play_plan(bench, sim, root, pctx, plan)
    after = stance_errors(foot_poses(plant, pctx, robot), X_home)
    return {"plan": plan, "before": before, "after": after, "fell": fell,
            "ik_residual": plan.events.get("ik_residual") if plan else None}


@benchmark("legwork")
def run(config_path: str | None = None) -> list[Figure]:
    from hb_drake.config import load_config

    config = load_config(config_path)
    config = dataclasses.replace(config, balance=dataclasses.replace(config.balance, enabled=True))
    figs = []
    for z in (1.95, 2.15, 2.3):
        r = run_jump(config, z)
        figs.append(Figure(f"jump for a {z} m crossing: CoM apex rise", r["apex_com_z_m"]
                           - r["standing_com_z_m"], "m",
                           f"planned {r['planned_apex_com_z_m'] - r['standing_com_z_m']:.3f}, "
                           f"apex at {r['apex_t_s'] - r['planned_apex_t_s']:+.3f} s from plan, "
                           f"feet {r['lowest_corner_at_apex_m']:.3f} m up at the planned apex, "
                           f"|L| {r['takeoff_L_kgm2ps']:.2f} kg m^2/s at take-off, "
                           f"feet moved {r['feet_moved_m']:.3f} m, "
                           f"fell {r['fell']}"))  # fmt: skip
    from hb_drake.control.footwork import FootworkParams

    fw = dataclasses.asdict(config.legwork.footwork)
    for offset in (0.03, -0.03, 0.05, -0.05):
        for model in ("zmp", "lipm", "static"):
            r = run_side_step(config, offset, params=FootworkParams(**{**fw, "com_model": model}))
            figs.append(Figure(f"side step, body {offset:+.2f} m, CoM {model}: placement error",
                               max(r["placement_error_m"]), "m",
                               f"{len(r['plan'].steps)} step(s), fell {r['fell']}, "
                               f"the other foot slid {max(r['support_slip_m'] + [0.0]):.3f} m, "
                               f"plan IK residual {r['ik_residual']:.3f}"))  # fmt: skip
    for offset in (0.05, -0.05, 0.08):
        r = run_lean(config, offset)
        figs.append(Figure(f"lean, body {offset:+.2f} m: pelvis move at the hit",
                           r["pelvis_move_at_hit_m"], "m",
                           f"planned CoM move {r['planned_com_move_m']:+.3f} m, feet slid "
                           f"{max(r['foot_slip_m']):.4f} m over the lean and back, "
                           f"fell {r['fell']}"))  # fmt: skip
    return figs
