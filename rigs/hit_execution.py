"""How the model-based striker's strokes meet their plans at contact.

``python -m rigs.hit_execution [--serves N] [--seed S] [--config YAML] [--out DIR]`` plays a
Drake rally (the rally runner's serve loop and fall reset) and, at every racket contact, reads the
racket impact's latched hit (``RacketImpact`` "hit": the face normal, the string-bed point's
velocity, the shuttle's velocity before and after) beside the striker's plan in force (its
planned normal, racket velocity and exit velocity, hit time and point). Per hit it writes the
racket speed planned and reached, the face normal's error, the racket velocity's direction
error, the exit speed and elevation planned and reached, the timing error and the miss of the
planned point, with the serve's outcome once the referee has judged it; ``hits.csv`` and
``summary.json`` (medians and p90 per outcome) go into ``--out``.

The plan is read within ``_POLL_S`` of the contact, before the striker's next planning tick
can replace it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from rigs.csv_rows import write_rows

_POLL_S = 0.005  # simulated time between reads of the hit output (s)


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
        racket_speed_plan_mps=float(np.linalg.norm(v_plan)),
        racket_speed_mps=float(np.linalg.norm(v_c)),
        normal_error_deg=_angle_deg(n, plan.n_hit_W, unsigned_axis=True),
        racket_direction_error_deg=_angle_deg(v_c, v_plan),
        exit_speed_plan_mps=float(np.linalg.norm(vo_plan)),
        exit_speed_mps=float(np.linalg.norm(v_out)),
        exit_elevation_plan_deg=elevation_deg(vo_plan), exit_elevation_deg=elevation_deg(v_out),
        miss_cm=100.0 * float(np.linalg.norm(p - np.asarray(plan.p_hit_C_m))),
        jump=bool(np.isfinite(plan.jump_apex_s)))


def collect(config, serves: int) -> list[dict]:
    """Play ``serves`` serves; one ``hit_row`` per racket contact, with its serve's outcome.
    The simulation is the rally runner's to the bit: the same serve loop, and the fall check at
    the same times (every ``FALL_CHECK_S`` from each launch), read between shorter polls."""
    from hb_drake.diagrams.fall_reset import advance_with_fall_checks
    from hb_drake.diagrams.rally_run import launch_serve, start_rally
    from hb_drake.systems.racket_impact import RacketHit

    rs = start_rally(config)
    h, sim, root = rs.handles, rs.simulator, rs.root
    if h.striker is None:
        raise ValueError("rigs.hit_execution needs the model-based striker")
    sim.Initialize()
    impact_ctx = h.impact.GetMyContextFromRoot(root)
    striker_ctx = h.striker.GetMyContextFromRoot(root)
    hit_port = h.impact.GetOutputPort("hit")
    rows, state = [], {"count": 0.0, "serve": -1}

    def poll():
        hit = RacketHit(np.array(hit_port.Eval(impact_ctx), float))
        if hit.count > state["count"]:
            state["count"] = hit.count
            plan = h.striker.plan(striker_ctx)
            if plan.swing:
                rows.append({"serve_index": state["serve"], **hit_row(hit, plan)})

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


_SUMMARY_KEYS = ("normal_error_deg", "racket_direction_error_deg", "dt_hit_ms", "miss_cm")


def summarize(rows: list[dict]) -> dict:
    """Medians and p90 per outcome and over all hits: of the absolute errors (face normal,
    racket direction, exit elevation: reached - planned, timing, miss) and of the reached /
    planned racket and exit speeds."""
    def stats(rs):
        if not rs:
            return {"hits": 0}
        col = {k: np.array([r[k] for r in rs], float) for k in rs[0]
               if k not in ("face", "outcome")}
        d = {"hits": len(rs)}
        derived = {"racket_speed_ratio": col["racket_speed_mps"] / col["racket_speed_plan_mps"],
                   "exit_speed_ratio": col["exit_speed_mps"] / col["exit_speed_plan_mps"],
                   "exit_elevation_error_deg": col["exit_elevation_deg"]
                   - col["exit_elevation_plan_deg"]}  # fmt: skip
        for k, v in {**{k: col[k] for k in _SUMMARY_KEYS}, **derived}.items():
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
              "racket_speed_ratio"):
        if k in a:
            print(f"  {k}: median {a[k]['median']:.3g}, p90 {a[k]['p90']:.3g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
