"""Model-based striker: stance, per-call cost, and SR over 100 serves on the striker bench.

1. stance: the G1 standing 10 s (1 kHz SAP) with the striker's stance gains, and with the
   table's 10 Hz PD gains (the control case): pelvis height at the end.
2. cost: the striker's command update (the held ``desired_state`` and the ankle loop, at
   ``striker.command_rate_hz``) and one re-plan (return solve + impact inversion + arm IK), wall
   time per call.
3. SR: 100 serves of the default distribution (``ServeMachine``'s sampler and schedule, seed 0)
   on ``rigs.striker_harness`` (oracle crossing: a perfect estimator, 0.1 s after
   launch; hits scored with the shared string-bed model); SR / SR-F / SR-B / SR-J, falls, and
   the bench's real-time factor.

``python -m benchmarks.striker --serves N --seed S [--config YAML] --out DIR`` runs item 3 on
any configuration and writes the per-serve rows, the summary (landing error, racket speed at
contact over the plan's, tracking error at the planned hit) and the loss table
(``rigs.striker_losses``).
"""

from __future__ import annotations

import json
import time

import numpy as np

from benchmarks.registry import Figure, benchmark

N_SERVES = 100


def _stance_height(config, seconds: float) -> float:
    from rigs.striker_harness import build_bench

    bench = build_bench(config, [])
    bench.simulator.AdvanceTo(seconds)
    pc = bench.plant.GetMyContextFromRoot(bench.simulator.get_context())
    return float(bench.plant.EvalBodyPoseInWorld(pc, bench.handles.pelvis).translation()[2])


@benchmark("striker")
def run(config_path: str | None = None) -> list[Figure]:
    from hb_drake.config import load_config
    from rigs.striker_harness import build_bench, make_serves, run_bench

    cfg = load_config(config_path)
    figs = []
    figs.append(Figure("stance: pelvis z after 10 s, stance gains", _stance_height(cfg, 10.0), "m",
                       "standing: 0.784 m"))  # fmt: skip
    soft = load_config(config_path, overrides={
        "striker": {"leg_kp_scale": 1.0, "leg_kd_scale": 1.0,
                    "waist_kp_scale": 1.0, "waist_kd_scale": 1.0}})
    figs.append(Figure("stance: pelvis z after 10 s, table 10 Hz PD gains",
                       _stance_height(soft, 10.0), "m", "control case"))  # fmt: skip

    # Per-call cost of the command update (fixed inputs, the start-up plan in progress; a new
    # time each call, on the command ticks).
    bench = build_bench(cfg, [])
    st = bench.striker
    ctx = st.CreateDefaultContext()
    pc = bench.plant.GetMyContextFromRoot(bench.simulator.get_context())
    x = bench.plant.GetPositionsAndVelocities(pc, bench.handles.model_instance)
    st.GetInputPort("robot_state").FixValue(ctx, x)
    st.GetInputPort("predicted_crossing").FixValue(ctx, [np.nan] * 4 + [0.0])
    xd = ctx.get_discrete_state().Clone()
    n = 2000
    period = 1.0 / cfg.striker.command_rate_hz
    t0 = time.perf_counter()
    for i in range(n):
        ctx.SetTime((i % 150) * period)
        st._update_command(ctx, xd)
    us = (time.perf_counter() - t0) / n * 1e6
    figs.append(Figure("command update (desired state + ankle loop)", us, "us/call",
                       f"1 call per {1e3 * period:.0f} ms (striker.command_rate_hz)"))

    serves = make_serves(cfg, N_SERVES, seed=0)
    res = run_bench(build_bench(cfg, serves), cfg, progress=True)
    figs += [
        Figure("bench SR (oracle crossing)", res["sr"], "", f"{N_SERVES} serves, seed 0"),
        Figure("bench SR-F", res["sr_f"], ""), Figure("bench SR-B", res["sr_b"], ""),
        Figure("bench SR-J", res["sr_j"], ""),
        Figure("bench hits", res["hits"], "serves"),
        Figure("bench falls", res["falls"], "serves"),
        Figure("plans (IK re-plans) per serve", res["plans"] / N_SERVES, ""),
        Figure("wall time per plan", 1e3 * res["plan_wall_s"] / max(res["plans"], 1), "ms",
               "return solve + impact inversion + arm IK (1-6 SNOPT solves)"),
        Figure("bench real-time factor", res["real_time_factor"], "x",
               "plant + striker + oracle, no estimator/referee"),
    ]
    return figs


def speed_tracking(records) -> dict:
    """Racket speed at contact over the plan's, and the tracking errors at the planned hit,
    over the serves that were hit with a swing planned."""
    hits = [r for r in records if np.isfinite(r.racket_speed_mps)
            and np.isfinite(r.planned_speed_mps)]  # fmt: skip
    ratio = np.array([r.racket_speed_mps / r.planned_speed_mps for r in hits])
    swung = [r for r in records if np.isfinite(r.tracking_error_rad)]
    return dict(
        hits_with_plan=len(hits),
        speed_ratio_mean=float(ratio.mean()) if hits else float("nan"),
        speed_ratio_p10=float(np.percentile(ratio, 10)) if hits else float("nan"),
        speed_ratio_p90=float(np.percentile(ratio, 90)) if hits else float("nan"),
        racket_speed_mean_mps=float(np.mean([r.racket_speed_mps for r in hits])) if hits
        else float("nan"),
        planned_speed_mean_mps=float(np.mean([r.planned_speed_mps for r in hits])) if hits
        else float("nan"),
        swings=len(swung),
        tracking_error_mean_rad=float(np.mean([r.tracking_error_rad for r in swung])) if swung
        else float("nan"),
        racket_error_mean_m=float(np.mean([r.racket_error_m for r in swung])) if swung
        else float("nan"))  # fmt: skip


def main(argv=None) -> int:
    """``python -m benchmarks.striker --serves N --seed S [--config YAML] --out DIR``: the
    striker bench on N serves; writes serves.csv, summary.json (SR, landing error, racket
    speed vs plan, the loss table) and losses.md."""
    import argparse
    from pathlib import Path

    from hb_drake.config import load_config
    from hb_drake.control.placement import landing_error_summary
    from rigs.striker_harness import build_bench, make_serves, run_bench
    from rigs.striker_losses import loss_table, serve_rows, write_run

    ap = argparse.ArgumentParser(prog="python -m benchmarks.striker", description=main.__doc__)
    ap.add_argument("--serves", type=int, default=N_SERVES)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--config", default=None, help="YAML merged over the default config")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    cfg = load_config(args.config, overrides={"seed": args.seed})
    serves = make_serves(cfg, args.serves, seed=args.seed)
    res = run_bench(build_bench(cfg, serves), cfg, progress=True)
    rows = serve_rows(res["outcomes"], serves, cfg.robot.base_xy_m[1])
    summary = {k: v for k, v in res.items() if k != "outcomes"}
    summary.update(landing_error_summary([r.landing_error_m for r in res["outcomes"]]))
    summary.update(speed_tracking(res["outcomes"]))
    from collections import Counter

    reasons = Counter(r["no_swing_reason"] for r in rows if r["loss_class"] == "no_swing")
    summary.update(seed=args.seed, config=args.config, net_height_m=cfg.court.net_height_m,
                   losses=loss_table(rows), no_swing_reasons=dict(reasons))  # fmt: skip
    write_run(Path(args.out), rows, summary)
    keys = ("serves", "sr", "sr_f", "sr_b", "sr_j", "hits", "falls", "landing_error_mean_m",
            "speed_ratio_mean", "tracking_error_mean_rad", "real_time_factor")
    print(json.dumps({k: summary[k] for k in keys}, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
