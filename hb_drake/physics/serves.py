"""Serves from the opponent's side: the seeded draw of each serve and its launch velocity solved
under drag (``hb_drake.physics.serve_solver``). Pure functions over NumPy generators, shared by the
Drake ``ServeMachine`` and training's batched worlds.

Each serve is parameterized by where and when it reaches the robot (target crossing point +
flight time). Frames: court frame C (origin on the floor under the net centre, +x toward the
opponent, z up). Units in names (m, s, m/s, 1/m).

Randomness: serve j draws from ``np.random.default_rng([seed, j, 0])`` (:func:`serve_rng`) and the
wait before it from ``np.random.default_rng([seed, j, 1])`` (:func:`serve_wait_s`), so the serve
sequence depends only on the seed (and the base position passed at each serve), never on call
order or timing.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from pydrake.common.containers import namedview

from hb_drake.physics.serve_solver import solve_launch_velocities, solve_launch_velocity

ServeRecordView = namedview("ServeRecordView", [
    "serve_index",  # -1 before the first serve
    "t_s",
    "p0_x_m", "p0_y_m", "p0_z_m",
    "v0_x_mps", "v0_y_mps", "v0_z_mps",
    "k_per_m",
    "target_x_m", "target_y_m", "target_z_m",
    "flight_time_s",
    "needs_jump",  # 1.0 / 0.0
])  # fmt: skip
SERVE_RECORD_SIZE = len(ServeRecordView.get_fields())


@dataclass(frozen=True)
class ServeRecord:
    """One serve, for the log and for launching the shuttle.

    Attributes:
        t_s: launch time (s, simulation clock).
        p0_C_m: launch position (m, C).
        v0_C_mps: launch velocity (m/s, C).
        k_per_m: the shuttle's drag coefficient k (1/m) in v' = g - k|v|v.
        target_p_C_m: the point the shuttle passes through ``flight_time_s`` after launch (m, C).
        flight_time_s: launch to target crossing (s).
        needs_jump: drawn from the high-ball branch (target above the standing reach).
        serve_index: 0, 1, ... in launch order.
    """

    t_s: float
    p0_C_m: np.ndarray
    v0_C_mps: np.ndarray
    k_per_m: float
    target_p_C_m: np.ndarray
    flight_time_s: float
    needs_jump: bool
    serve_index: int = 0

    def to_vector(self) -> np.ndarray:
        v = ServeRecordView(np.zeros(SERVE_RECORD_SIZE))
        v.serve_index = self.serve_index
        v.t_s = self.t_s
        v.p0_x_m, v.p0_y_m, v.p0_z_m = self.p0_C_m
        v.v0_x_mps, v.v0_y_mps, v.v0_z_mps = self.v0_C_mps
        v.k_per_m = self.k_per_m
        v.target_x_m, v.target_y_m, v.target_z_m = self.target_p_C_m
        v.flight_time_s = self.flight_time_s
        v.needs_jump = float(self.needs_jump)
        return v[:].copy()

    @classmethod
    def from_vector(cls, x) -> ServeRecord:
        v = ServeRecordView(np.asarray(x, dtype=float))
        return cls(t_s=float(v.t_s), p0_C_m=np.array([v.p0_x_m, v.p0_y_m, v.p0_z_m]),
                   v0_C_mps=np.array([v.v0_x_mps, v.v0_y_mps, v.v0_z_mps]),
                   k_per_m=float(v.k_per_m),
                   target_p_C_m=np.array([v.target_x_m, v.target_y_m, v.target_z_m]),
                   flight_time_s=float(v.flight_time_s), needs_jump=bool(v.needs_jump > 0.5),
                   serve_index=round(v.serve_index))  # fmt: skip

    def as_log_dict(self) -> dict:
        """JSON-ready dict (lists instead of arrays)."""
        d = asdict(self)
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in d.items()}


def serve_rng(seed: int, serve_index: int) -> np.random.Generator:
    """The generator serve ``serve_index`` draws its parameters from."""
    return np.random.default_rng([int(seed), int(serve_index), 0])


def serve_wait_s(seed: int, serve_index: int, serve_cfg) -> float:
    """Wait (s) before serve ``serve_index`` (after the previous one, or after t = 0 for the
    first), drawn U[interval_range_s] from its own seeded stream."""
    lo, hi = serve_cfg.interval_range_s
    return float(np.random.default_rng([int(seed), int(serve_index), 1]).uniform(lo, hi))


def _draw_serve(rng: np.random.Generator, serve_cfg, shuttle_cfg, base_xy_m):
    """The random part of a serve, in the fixed draw order: (p0, k, flight_time, needs_jump,
    target)."""
    base = np.asarray(base_xy_m, dtype=float)
    if base.shape != (2,) or not np.all(np.isfinite(base)):
        raise ValueError(f"base_xy_m must be a finite (x, y), got {base_xy_m!r}")
    p0 = np.array([rng.uniform(*serve_cfg.launch_x_range_m),
                   rng.uniform(*serve_cfg.launch_y_range_m),
                   rng.uniform(*serve_cfg.launch_z_range_m)])  # fmt: skip
    k = float(rng.uniform(*shuttle_cfg.drag_k_range_per_m))
    flight_time = float(rng.uniform(*serve_cfg.flight_time_range_s))
    needs_jump = bool(rng.random() < serve_cfg.jump_probability)
    dy = rng.uniform(*serve_cfg.target_y_offset_range_m)
    z_range = serve_cfg.jump_target_z_range_m if needs_jump else serve_cfg.target_z_range_m
    target = np.array([base[0] + serve_cfg.target_plane_offset_m, base[1] + dy,
                       rng.uniform(*z_range)])  # fmt: skip
    return p0, k, flight_time, needs_jump, target


def sample_serve(rng: np.random.Generator, serve_cfg, shuttle_cfg, base_xy_m, t_s: float,
                 serve_index: int = 0) -> ServeRecord:  # fmt: skip
    """Draw one serve and solve its launch velocity under drag.

    Draw order (fixed, so a seed fixes the serve): launch x, y, z; drag k; flight time; the
    jump branch (probability ``serve_cfg.jump_probability``); target y offset; target height
    (``jump_target_z_range_m`` on the jump branch, else ``target_z_range_m``). The target lies on
    the plane x = base_x + ``target_plane_offset_m``, at y = base_y + offset.

    Args:
        rng: the serve's generator (see ``serve_rng``).
        serve_cfg: ``HbConfig.serve``; shuttle_cfg: ``HbConfig.shuttle``.
        base_xy_m: the robot base position (m, C) the serve is aimed at.
        t_s: launch time (s).
    """
    p0, k, flight_time, needs_jump, target = _draw_serve(rng, serve_cfg, shuttle_cfg, base_xy_m)
    v0 = solve_launch_velocity(p0, target, flight_time, k)
    return ServeRecord(t_s=float(t_s), p0_C_m=p0, v0_C_mps=v0, k_per_m=k, target_p_C_m=target,
                       flight_time_s=flight_time, needs_jump=needs_jump,
                       serve_index=int(serve_index))  # fmt: skip


def sample_serves(rngs, serve_cfg, shuttle_cfg, base_xy_m, t_s, serve_indices=None
                  ) -> list[ServeRecord]:  # fmt: skip
    """N serves at once (training's batched worlds): serve i draws from ``rngs[i]`` exactly as
    :func:`sample_serve` does (same draws, same order), and all launch velocities are solved in
    one batch (``solve_launch_velocities``: ~0.5 ms per serve instead of ~20 ms). The v0 agree
    with ``sample_serve``'s to ~1e-5 m/s (both reach the target within 0.1 mm).

    Args:
        rngs: N generators; base_xy_m: (N, 2) aims (m, C); t_s: (N,) launch times (s);
        serve_indices: (N,) serve numbers for the records (default 0).
    """
    n = len(rngs)
    base = np.broadcast_to(np.asarray(base_xy_m, dtype=float), (n, 2))
    times = np.broadcast_to(np.asarray(t_s, dtype=float), (n,))
    idx = np.zeros(n, dtype=int) if serve_indices is None else np.asarray(serve_indices)
    draws = [_draw_serve(rng, serve_cfg, shuttle_cfg, base[i]) for i, rng in enumerate(rngs)]
    if n == 0:
        return []
    p0 = np.array([d[0] for d in draws])
    k = np.array([d[1] for d in draws])
    flight = np.array([d[2] for d in draws])
    target = np.array([d[4] for d in draws])
    v0 = solve_launch_velocities(p0, target, flight, k)
    return [ServeRecord(t_s=float(times[i]), p0_C_m=p0[i], v0_C_mps=v0[i], k_per_m=float(k[i]),
                        target_p_C_m=target[i], flight_time_s=float(flight[i]),
                        needs_jump=draws[i][3], serve_index=int(idx[i]))
            for i in range(n)]  # fmt: skip
