"""Verification timings: racket IK per query, the reachability map, and the cached re-run.

Runs the default-config verification twice in one process: first with the cache bypassed
(recomputed and re-cached), then from the cache; the ratio of the two wall times is the
re-run speed-up (required >= 20x). Also probes the map's false-negative rate: a sample of points
reported unreachable is re-solved with 5x the iteration cap from three perturbed home postures.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.registry import Figure, benchmark


def _ik_query_times(config, n: int, rng: np.random.Generator) -> list[Figure]:
    from hb_drake.kinematics.racket_ik import solve_racket_pose
    from hb_drake.verification.jump_apex import estimate_jump_apex
    from hb_drake.verification.reachability import _standing_plant, ik_settings, mode_settings

    v = config.verification
    w = _standing_plant(config)
    apex = estimate_jump_apex(w["plant"], w["handles"], v.jump_crouch_knee_rad,
                              v.jump_takeoff_knee_rad)  # fmt: skip
    lo = [v.grid_x_range_m[0], v.grid_y_range_m[0], v.grid_z_range_m[0]]
    hi = [v.grid_x_range_m[1], v.grid_y_range_m[1], v.grid_z_range_m[1]]
    pts = rng.uniform(lo, hi, size=(n, 3))
    figs = []
    for mode, extra in mode_settings(v, apex.apex_com_height_m).items():
        times, ok = [], []
        for p in pts:
            r = solve_racket_pose(w["plant"], w["pc"], w["handles"], p, v.face_normal_B,
                                  **ik_settings(v), **extra)  # fmt: skip
            times.append(r.solve_time_s)
            ok.append(r.success)
        times, ok = np.array(times), np.array(ok)
        figs += [
            Figure(f"ik {mode}: median solve time per query", float(np.median(times)) * 1e3, "ms",
                   f"{n} random grid-box targets, cold start, face={v.face}"),
            Figure(f"ik {mode}: solve time, reachable targets", float(np.mean(times[ok])) * 1e3
                   if ok.any() else float("nan"), "ms", f"{int(ok.sum())} reachable"),
            Figure(f"ik {mode}: solve time, unreachable targets", float(np.mean(times[~ok])) * 1e3
                   if (~ok).any() else float("nan"), "ms", f"{int((~ok).sum())} unreachable"),
        ]  # fmt: skip
    return figs


def _false_negative_probe(config, summary_dir: Path, n: int, rng) -> list[Figure]:
    from hb_drake.kinematics.racket_ik import solve_racket_pose
    from hb_drake.verification.reachability import (
        ReachabilityMap, _standing_plant, ik_settings, mode_settings,
    )  # fmt: skip

    v = config.verification
    rmap = ReachabilityMap.load_npz(summary_dir / "reachability.npz")
    w = _standing_plant(config)
    idx = np.argwhere(~rmap.reachable["standing"])
    pick = idx[rng.choice(len(idx), size=min(n, len(idx)), replace=False)]
    kw = dict(ik_settings(v), max_iterations=5 * v.ik_max_iterations)
    kw.update(mode_settings(v, 0.0)["standing"])
    q_home = w["plant"].GetPositions(w["pc"])
    j_idx = w["handles"].joint_position_indices(w["plant"])
    rescued = 0
    for ix, iy, iz in pick:
        p = [rmap.x_m[ix], rmap.y_m[iy], rmap.z_m[iz]]
        for _ in range(3):
            q0 = q_home.copy()
            q0[j_idx] += rng.normal(0.0, 0.3, len(j_idx))
            if solve_racket_pose(w["plant"], w["pc"], w["handles"], p, v.face_normal_B,
                                 q_seed=q0, **kw).success:  # fmt: skip
                rescued += 1
                break
    return [Figure("map: unreachable points found reachable on retry", 100.0 * rescued / len(pick),
                   "%", f"{rescued}/{len(pick)} standing points, 5x iterations, 3 random starts")]


@benchmark("verification")
def run(ik_queries: int = 30, probe_points: int = 15, config_path: str | None = None) -> list[Figure]:
    from hb_drake.config import load_config
    from hb_drake.diagrams.verification import run_verification

    config = load_config(config_path)
    rng = np.random.default_rng(0)
    figs = _ik_query_times(config, ik_queries, rng)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        s1 = run_verification(config, Path(tmp) / "first", use_cache=False, progress=True)
        first = time.perf_counter() - t0
        t1 = time.perf_counter()
        s2 = run_verification(config, Path(tmp) / "second", use_cache=True, progress=False)
        second = time.perf_counter() - t1
        assert s2["cache_hit"]["reachability"] and s2["cache_hit"]["serves"]
        meta = s1["map_meta"]
        figs += [
            Figure("map: total wall time (first run)", s1["timings_s"]["reachability_s"], "s",
                   f"{meta['points']} IK points, {meta['workers']} workers, "
                   f"step {config.verification.grid_step_m} m"),
            Figure("map: mean IK time per point", meta["solves_time_s"] / meta["points"] * 1e3,
                   "ms", "all starts and faces of a point"),
            Figure("verification CLI: first run", first, "s", "map + serves + windows + plots"),
            Figure("verification CLI: cached re-run", second, "s", "same process"),
            Figure("verification CLI: re-run speed-up", first / second, "x", "required >= 20"),
            Figure("reachable fraction standing", s1["reachable_fraction"]["standing"], "",
                   "of the grid"),
            Figure("reachable fraction jump", s1["reachable_fraction"]["jump"], "", "of the grid"),
            Figure("jump apex CoM rise", s1["jump_apex"]["apex_rise_m"], "m",
                   f"take-off {s1['jump_apex']['takeoff_speed_mps']:.2f} m/s"),
        ]  # fmt: skip
        for c, f in s1["contact_windows"]["fractions"].items():
            figs.append(Figure(f"serves {c}", f, "", f"{config.verification.num_serves} serves"))
        figs += _false_negative_probe(config, Path(tmp) / "first", probe_points, rng)
    return figs
