"""How the model-based striker's strokes meet their plans at contact.

``python -m rigs.hit_execution [--serves N] [--seed S] [--config YAML] [--out DIR]`` plays a
Drake rally (the rally runner's serve loop and fall reset) and, at every racket contact, reads the
racket impact's latched hit (``RacketImpact`` "hit": the face normal, the string-bed point's
velocity, the shuttle's velocity before and after) beside the striker's plan in force (its
planned normal, racket velocity and exit velocity, hit time and point). Per hit it writes the
racket speed planned and reached, the face normal's error, the racket velocity's direction
error, the exit speed and elevation planned and reached, the timing error, the miss of the
planned point, the plan's age (ms from its making to the contact) and the height over the net
tape its string-bed model predicted for the stroke (``predicted_net_margin_m``; < 0: planned
into the net), with the serve's outcome once the referee has judged it; ``hits.csv`` and
``summary.json`` (medians and p90 per outcome) go into ``--out``.

Beside each hit, how the swing joints (``SWING_JOINT_NAMES``: the waist yaw and the racket arm)
followed the plan into it (:func:`arm_tracking`): their largest position error and their rate
against the plan's at the first poll after the contact, and the share of the last 50 ms in which
one of them was at its effort limit; and what the floating base's motion added to the racket's
velocity there (:func:`racket_velocity_parts`: the joints' part alone, the base's share along
the planned stroke, and the swing joint whose lag costs the racket the most speed).

The plan is read within ``_POLL_S`` of the contact, before the striker's next planning tick
can replace it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from collections import deque

from rigs.csv_rows import write_rows

_POLL_S = 0.005  # simulated time between reads of the hit output (s)
_TRACKING_WINDOW_S = 0.05  # how far before the contact the effort limits are watched (s)
_SATURATED = 0.98  # a joint at this share of its effort limit is saturated


def _angle_deg(a, b, unsigned_axis: bool = False) -> float:
    """Angle (deg) between vectors a and b; with ``unsigned_axis`` between the lines they span."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    c = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(np.degrees(np.arccos(np.clip(abs(c) if unsigned_axis else c, -1.0, 1.0))))


def elevation_deg(v) -> float:
    """Elevation (deg) of velocity v above the horizontal."""
    v = np.asarray(v, float)
    return float(np.degrees(np.arctan2(v[2], np.hypot(v[0], v[1]))))


def hit_row(hit, plan) -> dict:
    """The comparison of one hit (a ``RacketHit`` view) with the plan in force (``StrikePlan``)."""
    n = np.array([hit.n_W_x, hit.n_W_y, hit.n_W_z])
    v_c = np.array([hit.v_C_W_x, hit.v_C_W_y, hit.v_C_W_z])
    v_out = np.array([hit.v_out_W_x, hit.v_out_W_y, hit.v_out_W_z])
    p = np.array([hit.p_WS_x, hit.p_WS_y, hit.p_WS_z])
    v_plan, vo_plan = np.asarray(plan.v_racket_W_mps), np.asarray(plan.v_out_C_mps)
    return dict(
        t_s=float(hit.t_s), dt_hit_ms=1e3 * (float(hit.t_s) - plan.t_hit_s), face=plan.face,
        plan_age_ms=1e3 * (float(hit.t_s) - plan.t_planned_s),
        racket_speed_plan_mps=float(np.linalg.norm(v_plan)),
        racket_speed_mps=float(np.linalg.norm(v_c)),
        normal_error_deg=_angle_deg(n, plan.n_hit_W, unsigned_axis=True),
        racket_direction_error_deg=_angle_deg(v_c, v_plan),
        exit_speed_plan_mps=float(np.linalg.norm(vo_plan)),
        exit_speed_mps=float(np.linalg.norm(v_out)),
        exit_elevation_plan_deg=elevation_deg(vo_plan), exit_elevation_deg=elevation_deg(v_out),
        miss_cm=100.0 * float(np.linalg.norm(p - np.asarray(plan.p_hit_C_m))),
        jump=bool(np.isfinite(plan.jump_apex_s)),
        predicted_net_margin_m=float(plan.ik_info.get("predicted_net_margin_m", np.nan)))


def arm_tracking(samples, plan, t_hit_s: float, cols, effort_limits_Nm,
                 window_s: float = _TRACKING_WINDOW_S) -> dict:  # fmt: skip
    """How the joints ``cols`` (JOINT_NAMES columns) followed ``plan`` into a hit at ``t_hit_s``.
    ``samples``: (t_s, q (29,) rad, v (29,) rad/s, tau (29,) N·m) in time order, the last at or
    after the hit. Returns arm_q_error_rad (the largest |q_plan - q| at the first sample at or
    after the hit), arm_rate_ratio (|v| / |v_plan| over those joints there) and
    arm_saturated_share (the share of the samples in [t_hit_s - window_s, t_hit_s] with one of
    them at ``_SATURATED`` of its effort limit)."""
    cols = np.asarray(cols)
    after = [x for x in samples if x[0] >= t_hit_s - 1e-9]
    if not after:
        raise ValueError("arm_tracking needs a sample at or after the hit")
    t, q, v, _ = after[0]
    q_ref, v_ref, _ = plan.reference(t)
    window = [x for x in samples if t_hit_s - window_s - 1e-9 <= x[0] <= t_hit_s + 1e-9]
    limits = np.asarray(effort_limits_Nm, float)[cols]
    saturated = [bool(np.any(np.abs(np.asarray(x[3])[cols]) >= _SATURATED * limits))
                 for x in window]  # fmt: skip
    return dict(
        arm_q_error_rad=float(np.max(np.abs(np.asarray(q_ref)[cols] - np.asarray(q)[cols]))),
        arm_rate_ratio=float(np.linalg.norm(np.asarray(v)[cols])
                             / max(float(np.linalg.norm(np.asarray(v_ref)[cols])), 1e-9)),
        arm_saturated_share=float(np.mean(saturated)) if saturated else float("nan"))


def racket_velocity_parts(plant, ctx, racket_body, p_W_m, base_v_cols, v_plan_W_mps,
                          joint_v_cols=None, v_ref_joints=None,
                          joint_names=()) -> dict:  # fmt: skip
    """Where the racket's velocity at the point ``p_W_m`` (W) comes from in the state of ``ctx``:
    it is J v, the floating base's share J_base v_base (``base_v_cols``: the pelvis's 6
    velocities). Returns racket_speed_joints_mps (|J v - J_base v_base|: the joints' part
    alone) and base_along_stroke_mps (the base's share along the planned racket velocity
    ``v_plan_W_mps``; < 0: the body moves against the stroke). With the joints' planned rates
    ``v_ref_joints`` at their columns ``joint_v_cols`` (named ``joint_names``): lagging_joint,
    the joint whose rate shortfall J_j (v_ref_j - v_j) costs the racket the most speed along
    the stroke, and lagging_joint_mps, that cost (m/s)."""
    from pydrake.multibody.tree import JacobianWrtVariable

    W = plant.world_frame()
    p_R = plant.EvalBodyPoseInWorld(ctx, racket_body).inverse().multiply(np.asarray(p_W_m, float))
    J = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV,
                                                racket_body.body_frame(), p_R, W, W)  # fmt: skip
    v = plant.GetVelocities(ctx)
    cols = np.asarray(base_v_cols)
    v_base = J[:, cols] @ v[cols]
    u = np.asarray(v_plan_W_mps, float)
    u = u / max(float(np.linalg.norm(u)), 1e-9)
    out = dict(racket_speed_joints_mps=float(np.linalg.norm(J @ v - v_base)),
               base_along_stroke_mps=float(v_base @ u))
    if joint_v_cols is not None:
        jc = np.asarray(joint_v_cols)
        cost = (u @ J[:, jc]) * (np.asarray(v_ref_joints, float) - v[jc])
        k = int(np.argmax(cost))
        out.update(lagging_joint=str(joint_names[k]), lagging_joint_mps=float(cost[k]))
    return out


def collect(config, serves: int) -> list[dict]:
    """Play ``serves`` serves; one ``hit_row`` per racket contact, with its serve's outcome.
    The simulation is the rally runner's to the bit: the same serve loop, and the fall check at
    the same times (every ``FALL_CHECK_S`` from each launch), read between shorter polls."""
    from hb_drake.diagrams.fall_reset import advance_with_fall_checks
    from hb_drake.diagrams.rally_run import launch_serve, start_rally
    from hb_drake.kinematics.racket_arm_ik import SWING_JOINT_NAMES
    from hb_drake.models.robot_table import JOINT_NAMES, robot_table
    from hb_drake.systems.racket_impact import RacketHit

    rs = start_rally(config)
    h, sim, root = rs.handles, rs.simulator, rs.root
    if h.striker is None:
        raise ValueError("rigs.hit_execution needs the model-based striker")
    sim.Initialize()
    impact_ctx = h.impact.GetMyContextFromRoot(root)
    striker_ctx = h.striker.GetMyContextFromRoot(root)
    hit_port = h.impact.GetOutputPort("hit")
    plant, plant_ctx, inst = h.plant, rs.plant_context, h.robot.model_instance
    tau_port = plant.get_net_actuation_output_port(inst)
    q_cols = h.robot.joint_position_indices(plant)
    v_cols = h.robot.joint_velocity_indices(plant)
    arm_cols = [JOINT_NAMES.index(n) for n in SWING_JOINT_NAMES]
    v0 = int(h.robot.pelvis.floating_velocities_start_in_v())
    base_cols = np.arange(v0, v0 + 6)
    limits = robot_table().effort_limits_Nm()
    samples = deque(maxlen=int(round(2 * _TRACKING_WINDOW_S / _POLL_S)) + 2)
    rows, state = [], {"count": 0.0, "serve": -1, "pending": None}

    def poll():
        samples.append((float(root.get_time()), plant.GetPositions(plant_ctx)[q_cols],
                        plant.GetVelocities(plant_ctx)[v_cols],
                        np.array(tau_port.Eval(plant_ctx), float)))  # fmt: skip
        hit = RacketHit(np.array(hit_port.Eval(impact_ctx), float))
        if hit.count > state["count"]:
            state["count"] = hit.count
            state["pending"] = (hit, h.striker.plan(striker_ctx))
        # The impact latches a hit over its 5-step window, so its time can fall after the poll
        # that first sees it: it is read at the first poll at or after its time.
        if state["pending"] is not None and samples[-1][0] >= float(state["pending"][0].t_s):
            hit, plan = state["pending"]
            state["pending"] = None
            if plan.swing:
                p_hit = [hit.p_WS_x, hit.p_WS_y, hit.p_WS_z]
                v_ref = plan.reference(float(root.get_time()))[1][arm_cols]
                rows.append({"serve_index": state["serve"], **hit_row(hit, plan),
                             **arm_tracking(samples, plan, float(hit.t_s), arm_cols, limits),
                             **racket_velocity_parts(plant, plant_ctx, h.robot.racket, p_hit,
                                                     base_cols, plan.v_racket_W_mps,
                                                     v_cols[arm_cols], v_ref,
                                                     SWING_JOINT_NAMES)})  # fmt: skip

    def advance(t_target: float) -> None:
        advance_with_fall_checks(rs, config, t_target, poll_s=_POLL_S, on_poll=poll)

    for j in range(serves):
        advance(h.serve_machine.next_serve_time_s(rs.machine_context))
        launch_serve(rs)
        state["serve"] = j
    advance(float(root.get_time()) + config.rally.tail_s)
    outcomes = {int(o.serve_index): o.outcome.name.lower()
                for o in h.referee.outcomes(h.referee.GetMyContextFromRoot(root))}  # fmt: skip
    for r in rows:
        r["outcome"] = outcomes.get(r["serve_index"], "pending")
    return rows


_SUMMARY_KEYS = ("normal_error_deg", "racket_direction_error_deg", "dt_hit_ms", "miss_cm",
                 "arm_q_error_rad", "arm_rate_ratio", "arm_saturated_share",
                 "base_along_stroke_mps", "lagging_joint_mps", "plan_age_ms")


def summarize(rows: list[dict]) -> dict:
    """Medians and p90 per outcome and over all hits: of the absolute errors (face normal,
    racket direction, exit elevation: reached - planned, timing, miss) and of the reached /
    planned racket and exit speeds."""
    def stats(rs):
        if not rs:
            return {"hits": 0}
        col = {k: np.array([r[k] for r in rs], float) for k in rs[0]
               if not isinstance(rs[0][k], str)}  # the names (face, outcome, a joint) left out
        d = {"hits": len(rs)}
        derived = {"racket_speed_ratio": col["racket_speed_mps"] / col["racket_speed_plan_mps"],
                   "exit_speed_ratio": col["exit_speed_mps"] / col["exit_speed_plan_mps"],
                   "exit_elevation_error_deg": col["exit_elevation_deg"]
                   - col["exit_elevation_plan_deg"]}  # fmt: skip
        for k, v in {**{k: col[k] for k in _SUMMARY_KEYS if k in col}, **derived}.items():
            a = np.abs(v) if k.endswith("error_deg") or k == "dt_hit_ms" else v
            d[k] = {"median": float(np.median(a)), "p90": float(np.percentile(a, 90))}
        return d

    by = {o: [r for r in rows if r["outcome"] == o] for o in sorted({r["outcome"] for r in rows})}
    return {"all": stats(rows), **{o: stats(rs) for o, rs in by.items()}}


def main(argv: list[str] | None = None) -> int:
    from hb_drake.config import load_config

    ap = argparse.ArgumentParser(prog="python -m rigs.hit_execution", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--serves", type=int, default=20)
    ap.add_argument("--seed", type=int, default=None, help="default: the config's")
    ap.add_argument("--config", default=None, help="YAML merged over the default config")
    ap.add_argument("--out", default="runs/hit-execution")
    args = ap.parse_args(argv)
    if args.serves < 1:
        ap.error("--serves must be >= 1")
    cfg = load_config(args.config)
    if args.seed is not None:
        cfg = dataclasses.replace(cfg, seed=args.seed)
    rows = collect(cfg, args.serves)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_rows(out / "hits.csv", rows)
    summary = summarize(rows)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    a = summary["all"]
    print(f"{a['hits']} hits over {args.serves} serves -> {out}")
    for k in ("normal_error_deg", "racket_direction_error_deg", "exit_elevation_error_deg",
              "racket_speed_ratio", "arm_q_error_rad", "arm_rate_ratio", "arm_saturated_share"):
        if k in a:
            print(f"  {k}: median {a[k]['median']:.3g}, p90 {a[k]['p90']:.3g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
