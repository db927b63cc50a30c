"""Analytic verification on the runtime's MultibodyPlant: is the task physically feasible, and
how much timing margin does the 50 Hz control have?

    python -m hb_drake.diagrams.verification [--config FILE.yaml] [--out DIR] [--no-cache]

Uses the plant the runtime uses (``hb_drake.models.drake_plant.add_g1_racket``) and the serve
distribution the runtime's ServeMachine draws from. Writes into ``--out``:

* ``reachability.npz``: the raw grid (axes, reachable mask, face, solve time per point and mode);
* ``reachability_standing.png``, ``reachability_jump.png``: heatmaps;
* ``contact_windows.json`` + ``contact_windows.png``: per-serve windows, latency budget,
  feasibility fractions, the sensitivity study;
* ``sensitivity.png``; ``summary.json``: band fractions, the jump-apex computation, timings.

The reachability map and the serve draws are cached (``$HB_DRAKE_CACHE/verification``) keyed by
the model fingerprint, grid and IK settings (resp. the serve config and the serve code), so a
re-run is instant. Configuration: section ``verification`` of the runtime config.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

HEIGHT_BANDS_M = (0.3, 0.8, 1.3, 1.8, 2.3, 2.6)


def _jsonable(o):
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return _jsonable(o.tolist())
    if isinstance(o, (np.floating, float)):
        return None if not np.isfinite(o) else float(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    return o


def _band_edges(z_range) -> list[float]:
    lo, hi = z_range
    inner = [e for e in HEIGHT_BANDS_M if lo < e < hi]
    return [lo, *inner, hi]


def run_verification(config, out_dir: Path, *, use_cache: bool = True, progress: bool = True,
                     workers: int | None = None, num_serves: int | None = None,
                     sensitivity: bool = True) -> dict:  # fmt: skip
    """Run the whole verification; returns the summary dict (also written to summary.json)."""
    from hb_drake.models import g1_racket_fingerprint
    from hb_drake.verification import plots
    from hb_drake.verification.contact_windows import analyse_serves, serve_config_variant
    from hb_drake.verification.jump_apex import estimate_jump_apex
    from hb_drake.verification.reachability import (
        MODES, _standing_plant, compute_reachability, grid_axes,
    )  # fmt: skip
    from hb_drake.verification.serve_cache import cached_serves

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    vcfg = config.verification
    timings = {}
    t0 = time.perf_counter()
    world = _standing_plant(config)
    apex = estimate_jump_apex(world["plant"], world["handles"], vcfg.jump_crouch_knee_rad,
                              vcfg.jump_takeoff_knee_rad)  # fmt: skip
    timings["plant_and_jump_apex_s"] = time.perf_counter() - t0

    t1 = time.perf_counter()
    rmap, map_hit = compute_reachability(config, apex_com_height_m=apex.apex_com_height_m,
                                         use_cache=use_cache, progress=progress,
                                         workers=workers)  # fmt: skip
    timings["reachability_s"] = time.perf_counter() - t1
    rmap.save_npz(out_dir / "reachability.npz")
    edges = _band_edges(vcfg.grid_z_range_m)
    bands = {m: rmap.band_fractions(m, edges) for m in MODES}
    x_plane = config.serve.target_plane_offset_m
    for m in MODES:
        plots.reachability_heatmap(rmap, m, out_dir / f"reachability_{m}.png", x_plane,
                                   title=f"G1 racket-centre reachability, {m} "
                                         f"(face within {vcfg.normal_tol_deg:.0f} deg of "
                                         f"{list(vcfg.face_normal_B)})")  # fmt: skip

    # Contact windows on the default serve distribution, then the sensitivity variants.
    t2 = time.perf_counter()
    n = int(num_serves if num_serves is not None else vcfg.num_serves)
    variants = [(f"target x{s:g}", serve_config_variant(config, target_scale=s))
                for s in vcfg.sensitivity_target_scales] if sensitivity else []  # fmt: skip
    if sensitivity:
        k_lo, k_hi = config.shuttle.drag_k_range_per_m
        variants += [(f"k = {k_lo:g} 1/m", serve_config_variant(config, drag_k=k_lo)),
                     (f"k = {k_hi:g} 1/m", serve_config_variant(config, drag_k=k_hi))]  # fmt: skip
    serve_workers = int(workers or vcfg.workers)
    base_records, hit = _cached_or_pooled(config, n, use_cache, serve_workers)
    serve_hits = [hit]
    analysis = analyse_serves(config, rmap, base_records, MODES)
    rows = []
    for name, cfg in variants:
        recs, hit = _cached_or_pooled(cfg, n, use_cache, serve_workers)
        serve_hits.append(hit)
        a = analyse_serves(cfg, rmap, recs, MODES)
        rows.append(dict(variant=name, fractions=a["fractions"],
                         fractions_at_crossing=a["fractions_at_crossing"],
                         target_y_offset_range_m=cfg.serve.target_y_offset_range_m,
                         target_z_range_m=cfg.serve.target_z_range_m,
                         drag_k_range_per_m=cfg.shuttle.drag_k_range_per_m,
                         num_unsolved=a["num_unsolved"]))  # fmt: skip
    timings["contact_windows_s"] = time.perf_counter() - t2
    plots.contact_window_histograms(analysis, out_dir / "contact_windows.png",
                                    config.sim.policy_period_s,
                                    config.skill.hit_window_half_ticks)  # fmt: skip
    if rows:
        plots.sensitivity_plot(rows, out_dir / "sensitivity.png")
    analysis["sensitivity"] = rows
    analysis["summary"] = _window_summary(analysis)
    (out_dir / "contact_windows.json").write_text(json.dumps(_jsonable(analysis), indent=1))
    timings["total_s"] = time.perf_counter() - t0

    summary = dict(
        model_fingerprint=g1_racket_fingerprint(config), map_key=rmap.key,
        cache_hit=dict(reachability=map_hit, serves=all(serve_hits)),
        grid=dict(x_m=[float(rmap.x_m[0]), float(rmap.x_m[-1]), len(rmap.x_m)],
                  y_m=[float(rmap.y_m[0]), float(rmap.y_m[-1]), len(rmap.y_m)],
                  z_m=[float(rmap.z_m[0]), float(rmap.z_m[-1]), len(rmap.z_m)]),
        reachable_fraction={m: float(rmap.reachable[m].mean()) for m in MODES},
        height_bands=bands, jump_apex=apex.as_dict(), map_meta=rmap.meta,
        contact_windows=dict(fractions=analysis["fractions"],
                             fractions_at_crossing=analysis["fractions_at_crossing"],
                             at_crossing_by_branch=analysis["at_crossing_by_branch"],
                             summary=analysis["summary"],
                             latency_budget=analysis["latency_budget"]),
        sensitivity=rows, timings_s=timings)  # fmt: skip
    (out_dir / "summary.json").write_text(json.dumps(_jsonable(summary), indent=1))
    return summary


def _cached_or_pooled(cfg, n, use_cache, workers):
    """Serve draws from the cache, else drawn (in a short-lived process pool if workers > 1)."""
    from hb_drake.verification.reachability import cache_root
    from hb_drake.verification.serve_cache import cached_serves, serve_key

    cached = use_cache and (cache_root() / f"serves-{serve_key(cfg, n)}.npz").exists()
    if cached or workers <= 1:
        return cached_serves(cfg, n, use_cache=use_cache)
    import multiprocessing as mp

    with mp.get_context("spawn").Pool(workers) as pool:
        return cached_serves(cfg, n, use_cache=use_cache, pool=pool)


def _window_summary(analysis: dict) -> dict:
    out = {}
    serves = [s for s in analysis["per_serve"] if s["solved"]]
    for m in ("standing", "jump"):
        rows = [s[m] for s in serves if m in s]
        if not rows:
            continue
        d = np.array([r["duration_s"] for r in rows])
        ticks = np.array([r["ticks"] for r in rows])
        marg = np.array([r["latency_margin_s"] for r in rows], float)
        has = d > 0
        out[m] = dict(
            with_window_fraction=float(has.mean()),
            duration_s_median=float(np.median(d[has])) if has.any() else None,
            duration_s_p10=float(np.percentile(d[has], 10)) if has.any() else None,
            ticks_median=float(np.median(ticks[has])) if has.any() else None,
            hit_window_fits_fraction=float(np.mean([r["hit_window_fits"] for r in rows])),
            hit_window_fits_any_phase_fraction=float(
                np.mean([r["hit_window_fits_any_phase"] for r in rows])),
            latency_margin_s_min=float(np.nanmin(marg)) if np.isfinite(marg).any() else None,
            latency_margin_s_median=float(np.nanmedian(marg)) if np.isfinite(marg).any() else None,
        )  # fmt: skip
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hb_drake.diagrams.verification",
                                     description=__doc__.split("\n\n")[0])  # fmt: skip
    parser.add_argument("--config", type=Path, default=None, help="YAML merged over default.yaml")
    parser.add_argument("--out", type=Path, default=Path("runs/verification"),
                        help="output directory (default runs/verification)")  # fmt: skip
    parser.add_argument("--no-cache", action="store_true", help="recompute (and re-cache)")
    parser.add_argument("--workers", type=int, default=None, help="override verification.workers")
    parser.add_argument("--num-serves", type=int, default=None)
    parser.add_argument("--no-sensitivity", action="store_true")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)

    from hb_drake.config import ConfigError, load_config

    try:
        config = load_config(args.config)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    s = run_verification(config, args.out, use_cache=not args.no_cache, progress=not args.quiet,
                         workers=args.workers, num_serves=args.num_serves,
                         sensitivity=not args.no_sensitivity)  # fmt: skip
    ap = s["jump_apex"]
    print(f"reachable fraction: standing {s['reachable_fraction']['standing']:.3f}, "
          f"jump {s['reachable_fraction']['jump']:.3f} (cache hit: {s['cache_hit']})")
    for m, bands in s["height_bands"].items():
        txt = ", ".join(f"[{b['z_lo_m']:.1f},{b['z_hi_m']:.1f}) {b['reachable_fraction']:.2f}"
                        for b in bands)  # fmt: skip
        print(f"  {m:8s} by height: {txt}")
    print(f"jump: take-off {ap['takeoff_speed_mps']:.2f} m/s -> CoM apex rise "
          f"{ap['apex_rise_m']:.3f} m (CoM bound {ap['apex_com_height_m']:.3f} m)")
    fr = s["contact_windows"]["fractions"]
    print(f"serves: feasible standing {fr['standing']:.3f}, jump only {fr['jump_only']:.3f}, "
          f"infeasible {fr['infeasible']:.3f}; latency budget "
          f"{s['contact_windows']['latency_budget']['total_s'] * 1e3:.1f} ms")
    fc = s["contact_windows"]["fractions_at_crossing"]
    print(f"  at the planned crossing: standing {fc['standing']:.3f}, jump only "
          f"{fc['jump_only']:.3f}, infeasible {fc['infeasible']:.3f}")
    for name, d in s["contact_windows"]["at_crossing_by_branch"].items():
        print(f"    ServeMachine {name}: {d['serves']} serves -> standing {d['standing']}, "
              f"jump only {d['jump_only']}, infeasible {d['infeasible']}")
    print("sensitivity (anywhere on the flight | at the planned crossing):")
    for r in s["sensitivity"]:
        f, g = r["fractions"], r["fractions_at_crossing"]
        print(f"  {r['variant']:14s} standing {f['standing']:.3f} jump-only {f['jump_only']:.3f} "
              f"infeasible {f['infeasible']:.3f} | standing {g['standing']:.3f} jump-only "
              f"{g['jump_only']:.3f} infeasible {g['infeasible']:.3f}")
    print(f"outputs in {args.out} ({s['timings_s']['total_s']:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
