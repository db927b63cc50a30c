"""Disk cache of drawn serves (the launch solve costs ~0.1 s per serve; re-runs are instant).

Keyed by the serve/shuttle/robot config sections, the seed, the count and the source text of the
modules that draw and solve serves, so a change to any of them draws afresh.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np

from hb_drake.atomic_file import atomic_write
from hb_drake.verification.reachability import cache_root

_FIELDS = ("t_s", "p0_C_m", "v0_C_mps", "k_per_m", "target_p_C_m", "flight_time_s", "needs_jump",
           "serve_index")  # fmt: skip


def serve_key(config, num_serves: int) -> str:
    import hb_drake.physics.drag as drag
    import hb_drake.physics.flight as flight
    import hb_drake.physics.serve_solver as solver
    import hb_drake.physics.serves as serves

    # The key covers the code that draws and solves the serves, so an edit there is a miss.
    src = "".join(Path(m.__file__).read_text() for m in (drag, flight, solver, serves))
    payload = json.dumps(dict(serve=dataclasses.asdict(config.serve),
                              shuttle=dataclasses.asdict(config.shuttle),
                              robot=dataclasses.asdict(config.robot), seed=config.seed,
                              n=int(num_serves)), sort_keys=True, default=list)  # fmt: skip
    return hashlib.sha256((payload + src).encode()).hexdigest()[:20]


def _draw_chunk(args):
    from hb_drake.verification.contact_windows import draw_serves_range

    config, lo, hi = args
    return lo, draw_serves_range(config, lo, hi)


def cached_serves(config, num_serves: int, *, use_cache: bool = True, pool=None):
    """The first ``num_serves`` serves of ``config`` (list of ServeRecord or None), from the
    cache when present; drawn with ``pool`` (a multiprocessing pool) when given.

    Returns:
        (records, cache_hit).
    """
    from hb_drake.physics.serves import ServeRecord
    from hb_drake.verification.contact_windows import draw_serves_range

    path = cache_root() / f"serves-{serve_key(config, num_serves)}.npz"
    if use_cache and path.exists():
        with np.load(path) as npz:
            d = {k: npz[k] for k in npz.files}  # read each array once
            ok = d["solved"]
            recs = [ServeRecord(t_s=float(d["t_s"][i]), p0_C_m=d["p0_C_m"][i],
                                v0_C_mps=d["v0_C_mps"][i], k_per_m=float(d["k_per_m"][i]),
                                target_p_C_m=d["target_p_C_m"][i],
                                flight_time_s=float(d["flight_time_s"][i]),
                                needs_jump=bool(d["needs_jump"][i]),
                                serve_index=int(d["serve_index"][i])) if ok[i] else None
                    for i in range(len(ok))]  # fmt: skip
        return recs, True
    if pool is None:
        recs = draw_serves_range(config, 0, num_serves)
    else:
        step = max(1, num_serves // 16)
        chunks = [(config, lo, min(num_serves, lo + step)) for lo in range(0, num_serves, step)]
        recs = [None] * num_serves
        for lo, part in pool.imap_unordered(_draw_chunk, chunks):
            recs[lo:lo + len(part)] = part
    # Written also when use_cache is False (a recompute refreshes the cache).
    ok = np.array([r is not None for r in recs])
    arrays = {"solved": ok}
    for f in _FIELDS:
        vals = [getattr(r, f) if r is not None else None for r in recs]
        proto = next((v for v in vals if v is not None), 0.0)
        fill = np.zeros_like(np.asarray(proto, dtype=float))
        arrays[f] = np.array([np.asarray(v, float) if v is not None else fill for v in vals])
    with atomic_write(path) as f:
        np.savez(f, **arrays)
    return recs, False
