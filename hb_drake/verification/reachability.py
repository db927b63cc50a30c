"""Reachability map: where can the G1 put the racket centre, face toward the opponent?

A grid of racket-centre targets in the robot frame B (origin on the floor under the pelvis, x
forward, z up; the robot standing in its home posture at B's origin) is solved point by point
with the shared whole-body IK (``hb_drake.kinematics.racket_ik.solve_racket_pose``), in two
modes:

* ``standing``: feet planted at their home poses, CoM over the support polygon;
* ``jump``: feet free to leave the floor (and slide ``jump_foot_free_xy_m``), the CoM below the
  apex of the vertical jump the leg torque/velocity limits allow
  (``hb_drake.verification.jump_apex``) and above the take-off support polygon.

Columns of the grid (fixed x, y; z ascending) are solved in order with the previous success as
the warm start (neighbouring postures are close), falling back to the home posture, so each
point gets up to two starts. Results are cached on disk, keyed by the fingerprint of the
model's kinematics and mass properties (``hb_drake.models.g1_racket_kinematic_fingerprint``:
contact, actuation and solver settings do not change a map), the grid, the IK settings and the
jump estimate.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hb_drake.atomic_file import atomic_write

MODES = ("standing", "jump")
FACE_CODES = {"none": 0, "forehand": 1, "backhand": 2}
# Bump when the meaning of a cached map changes (solver strategy, constraints).
_MAP_VERSION = 1


def grid_axes(vcfg) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grid axes (m, frame B) from ``VerificationConfig``: both range ends included, spacing
    at most ``grid_step_m``."""
    axes = []
    for lo, hi in (vcfg.grid_x_range_m, vcfg.grid_y_range_m, vcfg.grid_z_range_m):
        n = int(np.ceil((hi - lo) / vcfg.grid_step_m - 1e-9)) + 1
        axes.append(np.linspace(lo, hi, n))
    return tuple(axes)


def ik_settings(vcfg) -> dict:
    """The IK keyword arguments shared by both modes (also part of the cache key)."""
    return dict(normal_tol_deg=vcfg.normal_tol_deg, face=vcfg.face,
                position_tol_m=vcfg.position_tol_m, body_clearance_m=vcfg.body_clearance_m,
                com_margin_m=vcfg.com_margin_m, optimality_tol=vcfg.ik_optimality_tol,
                max_iterations=vcfg.ik_max_iterations)  # fmt: skip


def mode_settings(vcfg, apex_com_height_m: float) -> dict[str, dict]:
    """Per-mode extra IK arguments."""
    return {
        "standing": dict(feet="planted"),
        "jump": dict(feet="free", foot_free_xy_m=vcfg.jump_foot_free_xy_m,
                     max_foot_lift_m=2.0, max_com_height_m=float(apex_com_height_m)),
    }  # fmt: skip


def cache_root() -> Path:
    """``$HB_DRAKE_CACHE/verification`` (default ``~/.cache/hb_drake/verification``)."""
    root = os.environ.get("HB_DRAKE_CACHE")
    return (Path(root) if root else Path.home() / ".cache" / "hb_drake") / "verification"


def map_key(fingerprint: str, axes, vcfg, apex_com_height_m: float) -> str:
    """Cache key: model fingerprint + grid + IK settings + jump apex + map version + the IK
    module's source (a change to the IK formulation invalidates the maps)."""
    import hb_drake.kinematics.racket_ik as racket_ik

    ik_src = hashlib.sha256(Path(racket_ik.__file__).read_bytes()).hexdigest()[:16]
    payload = dict(version=_MAP_VERSION, model=fingerprint, ik_source=ik_src,
                   axes=[np.round(a, 9).tolist() for a in axes],
                   normal_B=list(vcfg.face_normal_B), ik=ik_settings(vcfg),
                   modes=mode_settings(vcfg, round(apex_com_height_m, 9)))  # fmt: skip
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:20]


@dataclass
class ReachabilityMap:
    """Reachability over the grid (axes in m, frame B); arrays indexed [mode][ix, iy, iz]."""

    x_m: np.ndarray
    y_m: np.ndarray
    z_m: np.ndarray
    reachable: dict[str, np.ndarray]  # bool
    face: dict[str, np.ndarray]  # int8, FACE_CODES
    solve_time_s: dict[str, np.ndarray]  # float, per point (all starts)
    key: str
    meta: dict = field(default_factory=dict)

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.x_m, self.y_m, self.z_m

    def save_npz(self, path: Path) -> None:
        """Write the raw grid (atomically)."""
        arrays = dict(x_m=self.x_m, y_m=self.y_m, z_m=self.z_m, key=np.array(self.key),
                      meta_json=np.array(json.dumps(self.meta)))  # fmt: skip
        for m in self.reachable:
            arrays[f"reachable_{m}"] = self.reachable[m]
            arrays[f"face_{m}"] = self.face[m]
            arrays[f"solve_time_s_{m}"] = self.solve_time_s[m]
        with atomic_write(path) as f:
            np.savez_compressed(f, **arrays)

    @classmethod
    def load_npz(cls, path: Path) -> ReachabilityMap:
        with np.load(path) as d:
            modes = [k[len("reachable_"):] for k in d.files if k.startswith("reachable_")]
            return cls(x_m=d["x_m"], y_m=d["y_m"], z_m=d["z_m"],
                       reachable={m: d[f"reachable_{m}"] for m in modes},
                       face={m: d[f"face_{m}"] for m in modes},
                       solve_time_s={m: d[f"solve_time_s_{m}"] for m in modes},
                       key=str(d["key"]), meta=json.loads(str(d["meta_json"])))  # fmt: skip

    def band_fractions(self, mode: str, band_edges_m) -> list[dict]:
        """Reachable fraction of the grid points in each height band [lo, hi) (last closed)."""
        out = []
        edges = list(band_edges_m)
        for i, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
            last = i == len(edges) - 2
            sel = (self.z_m >= lo) & ((self.z_m <= hi) if last else (self.z_m < hi))
            r = self.reachable[mode][:, :, sel]
            frac = float(r.mean()) if r.size else float("nan")
            out.append(dict(z_lo_m=float(lo), z_hi_m=float(hi), points=int(r.size),
                            reachable_fraction=frac))  # fmt: skip
        return out

    def indicator(self, mode: str):
        """Callable p_B (N, 3) -> (N,) in [0, 1]: the reachable mask trilinearly interpolated
        (0 outside the grid). The reachable set is read as {indicator >= 0.5}."""
        from scipy.interpolate import RegularGridInterpolator

        rgi = RegularGridInterpolator(self.axes, self.reachable[mode].astype(float),
                                      method="linear", bounds_error=False,
                                      fill_value=0.0)  # fmt: skip
        lo = np.array([a[0] for a in self.axes])
        hi = np.array([a[-1] for a in self.axes])

        def indicator(p):
            p = np.atleast_2d(p)
            out = np.zeros(len(p))
            inside = np.all((p >= lo) & (p <= hi), axis=1)  # most flight samples are not
            out[inside] = rgi(p[inside])
            return out

        return indicator


def striker_map_config(config):
    """``config`` with court, shuttle and sim at their defaults (what the generated model holds
    besides the robot and racket): the standing map is racket kinematics with the shuttle held,
    so every net height or contact radius a rally runs with reads one cached map."""
    import dataclasses

    from hb_drake.config import load_config

    d = load_config()
    return dataclasses.replace(config, court=d.court, shuttle=d.shuttle, sim=d.sim)


# --- solving ------------------------------------------------------------------------------------

_WORKER: dict = {}


def _standing_plant(config):
    """A plant + handles + context with the robot at home at B's origin (W = B)."""
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    from hb_drake.models.drake_plant import add_g1_racket, set_home_state

    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=config.sim.time_step_s), builder)
    handles = add_g1_racket(plant, sg, config)
    plant.Finalize()
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(root)
    set_home_state(plant, pc, handles, base_xy_m=(0.0, 0.0), base_yaw_rad=0.0)
    return dict(plant=plant, handles=handles, diagram=diagram, root=root, pc=pc)


def _worker_init(config) -> None:
    _WORKER.update(_standing_plant(config))


def _solve_column(task):
    """Solve one (mode, ix, iy) column bottom-up; returns (mode, ix, iy, ok, face, times).

    Warm start: the previous point's solution when it succeeded, then the home posture; after a
    failure only the home posture. Points in ``known`` (reachable standing, so reachable in the
    jump mode too: a standing solution satisfies every jump-mode constraint) are not re-solved.
    """
    from hb_drake.kinematics.racket_ik import solve_racket_pose

    mode, ix, iy, x, y, zs, normal, kw, known_ok, known_face = task
    plant, handles, pc = _WORKER["plant"], _WORKER["handles"], _WORKER["pc"]
    ok = np.zeros(len(zs), bool)
    face = np.zeros(len(zs), np.int8)
    times = np.zeros(len(zs))
    seed = None
    for k, z in enumerate(zs):
        if known_ok is not None and known_ok[k]:
            ok[k], face[k], seed = True, known_face[k], None
            continue
        for q0 in ([seed, None] if seed is not None else [None]):
            r = solve_racket_pose(plant, pc, handles, [x, y, z], normal, q_seed=q0, **kw)
            times[k] += r.solve_time_s
            if r.success:
                ok[k], face[k] = True, FACE_CODES[r.info["face"]]
                break
        seed = r.q if ok[k] else None
    return mode, ix, iy, ok, face, times


# Maps shipped with the package (the striker's standing map at the default robot, grid and IK
# settings), so a fresh install does not spend minutes of IK before its first rally. A shipped
# map is read only under its exact cache key: a changed robot, grid or IK misses it and is
# computed; tests/diagrams/test_verification.py fails when the shipped map's key is stale.
SHIPPED_MAPS_DIR = Path(__file__).with_name("maps")


def compute_reachability(config, *, apex_com_height_m: float, use_cache: bool = True,
                         progress: bool = True, workers: int | None = None,
                         modes=MODES) -> tuple[ReachabilityMap, bool]:  # fmt: skip
    """The reachability map for ``config`` (an ``HbConfig``), from the cache (or the maps shipped
    in ``SHIPPED_MAPS_DIR``) when present (``use_cache=False`` recomputes and overwrites the
    cache entry).

    Args:
        apex_com_height_m: CoM height bound of the jump mode (``JumpApex.apex_com_height_m``).
        workers: IK processes (default ``config.verification.workers``); 1 runs in-process.

    Returns:
        (map, cache_hit).
    """
    from hb_drake.models import g1_racket_kinematic_fingerprint

    vcfg = config.verification
    axes = grid_axes(vcfg)
    key = map_key(g1_racket_kinematic_fingerprint(config), axes, vcfg, apex_com_height_m)
    path = cache_root() / f"reachability-{key}.npz"
    if use_cache:
        for found in (path, SHIPPED_MAPS_DIR / path.name):
            if found.exists():
                cached = ReachabilityMap.load_npz(found)
                if set(modes) <= set(cached.reachable):
                    return cached, True

    normal = np.asarray(vcfg.face_normal_B, float)
    normal /= np.linalg.norm(normal)
    base = ik_settings(vcfg)
    per_mode = mode_settings(vcfg, apex_com_height_m)
    x, y, z = axes
    shape = (len(x), len(y), len(z))
    reach = {m: np.zeros(shape, bool) for m in modes}
    faces = {m: np.zeros(shape, np.int8) for m in modes}
    times = {m: np.zeros(shape) for m in modes}
    n_workers = int(workers if workers is not None else vcfg.workers)
    t0 = time.perf_counter()
    from tqdm import tqdm

    bar = tqdm(total=len(modes) * x.size * y.size * z.size, desc="reachability IK", unit="pt",
               disable=not progress)  # fmt: skip
    pool = None
    if n_workers <= 1:
        _worker_init(config)
        run = lambda tasks: map(_solve_column, tasks)  # noqa: E731
    else:
        import multiprocessing as mp

        # spawn: each worker builds its own plant (Drake objects are not shared across fork).
        pool = mp.get_context("spawn").Pool(n_workers, initializer=_worker_init,
                                            initargs=(config,))  # fmt: skip
        run = lambda tasks: pool.imap_unordered(_solve_column, tasks, chunksize=1)  # noqa: E731
    try:
        # Standing first: its reachable points carry over to the jump mode unsolved.
        for m in sorted(modes, key=lambda m: m != "standing"):
            inherit = m == "jump" and "standing" in modes
            tasks = [(m, ix, iy, x[ix], y[iy], z, normal, dict(base, **per_mode[m]),
                      reach["standing"][ix, iy] if inherit else None,
                      faces["standing"][ix, iy] if inherit else None)
                     for ix in range(len(x)) for iy in range(len(y))]  # fmt: skip
            for mm, ix, iy, ok, fc, ts in run(tasks):
                reach[mm][ix, iy] = ok
                faces[mm][ix, iy] = fc
                times[mm][ix, iy] = ts
                bar.update(len(ok))
    finally:
        bar.close()
        if pool is not None:
            pool.close()
            pool.join()
    wall = time.perf_counter() - t0
    meta = dict(modes=list(modes), normal_B=normal.tolist(), ik=base, mode_settings=per_mode,
                workers=n_workers, map_wall_time_s=wall,
                points=int(len(modes) * x.size * y.size * z.size),
                solves_time_s=float(sum(t.sum() for t in times.values())),
                apex_com_height_m=float(apex_com_height_m))  # fmt: skip
    rmap = ReachabilityMap(x, y, z, reach, faces, times, key, meta)
    rmap.save_npz(path)  # also when use_cache is False: "recompute" refreshes the cache
    return rmap, False
