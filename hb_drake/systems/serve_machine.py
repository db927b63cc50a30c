"""The serve machine: a seeded schedule of serves from the opponent's side, each parameterized by
where and when it reaches the robot (target crossing point + flight time), the launch velocity
solved under drag (``hb_drake.physics.serve_solver``).

Frames: court frame C = the plant's world frame W (origin on the floor under the net centre, +x
toward the opponent, z up). Units in names (m, s, m/s, 1/m).

Randomness: serve j draws from ``np.random.default_rng([seed, j, 0])`` and the wait before it
from ``np.random.default_rng([seed, j, 1])``, so the serve sequence depends only on the seed
(and the base position passed at each serve), never on call order or timing.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from pydrake.common.containers import namedview
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.framework import BasicVector, LeafSystem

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

# The machine's discrete state: the time of the next serve, then the current serve's record.
_ServeMachineStateView = namedview(
    "ServeMachineStateView", ["next_serve_t_s"] + list(ServeRecordView.get_fields()))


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


def launch_shuttle(plant, plant_context, shuttle_body, record: ServeRecord) -> None:
    """Put the shuttle free body at the serve's launch state (pose p0, no rotation; velocity v0,
    no spin) in the plant's context. Called by the runner between ``Simulator.AdvanceTo`` calls
    (a LeafSystem cannot write another system's state)."""
    plant.SetFreeBodyPose(plant_context, shuttle_body, RigidTransform(np.asarray(record.p0_C_m)))
    plant.SetFreeBodySpatialVelocity(plant_context, shuttle_body,
                                     SpatialVelocity(np.zeros(3), np.asarray(record.v0_C_mps)))


class ServeMachine(LeafSystem):
    """Schedules and draws serves; the rally runner launches them.

    Output ports:
        serve_record (14): the current serve (``ServeRecordView`` layout: serve_index, t_s,
            p0 (3, m), v0 (3, m/s), k_per_m, target (3, m), flight_time_s, needs_jump);
            serve_index = -1 before the first serve.
        drag_k_per_m (1): the current shuttle's k (1/m); before the first serve the middle of
            ``shuttle.drag_k_range_per_m``. Connect it to ShuttleAerodynamics' ``drag_k_per_m``.

    State (discrete, in the Context): the next serve time and the current record. There is no
    event: a LeafSystem cannot write the plant's shuttle state, so the runner drives serves.

    Launch pattern (what the rally runner does)::

        machine_ctx = machine.GetMyContextFromRoot(root_ctx)
        plant_ctx = plant.GetMyContextFromRoot(root_ctx)
        while True:
            t_serve = machine.next_serve_time_s(machine_ctx)
            if t_serve > t_end:
                simulator.AdvanceTo(t_end); break
            simulator.AdvanceTo(t_serve)
            record = machine.serve(machine_ctx)          # draws serve j, writes the state
            launch_shuttle(plant, plant_ctx, handles.shuttle, record)
            log.append(record.as_log_dict())

    ``serve(ctx, base_xy_m=...)`` aims at the given base position (e.g. the pelvis's current xy);
    by default at the placement passed to the constructor (``config.robot.base_xy_m``).
    """

    def __init__(self, config, seed: int | None = None, base_xy_m=None):
        """Args:
            config: ``HbConfig`` (sections serve, shuttle, robot, seed used).
            seed: serve seed; default ``config.seed``.
            base_xy_m: default aim (m, C); default ``config.robot.base_xy_m``.
        """
        super().__init__()
        self._serve_cfg = config.serve
        self._shuttle_cfg = config.shuttle
        self._seed = int(config.seed if seed is None else seed)
        self._base_xy_m = np.asarray(config.robot.base_xy_m if base_xy_m is None else base_xy_m,
                                     dtype=float)  # fmt: skip
        x0 = _ServeMachineStateView(np.zeros(len(_ServeMachineStateView.get_fields())))
        x0.next_serve_t_s = serve_wait_s(self._seed, 0, self._serve_cfg)
        x0.serve_index = -1
        x0.k_per_m = 0.5 * sum(self._shuttle_cfg.drag_k_range_per_m)
        self._state = self.DeclareDiscreteState(x0[:])
        self._record_port = self.DeclareVectorOutputPort(
            "serve_record", BasicVector(SERVE_RECORD_SIZE), self._calc_record,
            prerequisites_of_calc={self.xd_ticket()})  # fmt: skip
        self._k_port = self.DeclareVectorOutputPort(
            "drag_k_per_m", BasicVector(1), self._calc_k, prerequisites_of_calc={self.xd_ticket()})

    @property
    def seed(self) -> int:
        return self._seed

    def _view(self, context) -> _ServeMachineStateView:
        return _ServeMachineStateView(context.get_discrete_state(self._state).get_value())

    def _calc_record(self, context, output) -> None:
        output.SetFromVector(self._view(context)[1:])

    def _calc_k(self, context, output) -> None:
        output.SetAtIndex(0, self._view(context).k_per_m)

    def next_serve_time_s(self, context) -> float:
        """Simulation time (s) of the next serve."""
        return float(self._view(context).next_serve_t_s)

    def current_record(self, context) -> ServeRecord | None:
        """The last serve drawn, or None before the first."""
        v = self._view(context)
        return None if v.serve_index < 0 else ServeRecord.from_vector(v[1:])

    def serve(self, context, base_xy_m=None, serve_index: int | None = None) -> ServeRecord:
        """Draw the next serve (or serve ``serve_index``: an evaluation block starting at serve
        j) at the context's time, store it and schedule the one after.

        Call it when the simulation reaches ``next_serve_time_s`` (see the class docstring),
        then put the shuttle at the record's launch state with ``launch_shuttle``.
        """
        view = self._view(context)
        j = round(view.serve_index) + 1 if serve_index is None else int(serve_index)
        aim = self._base_xy_m if base_xy_m is None else np.asarray(base_xy_m, dtype=float)
        record = sample_serve(serve_rng(self._seed, j), self._serve_cfg, self._shuttle_cfg, aim,
                              context.get_time(), serve_index=j)  # fmt: skip
        x = _ServeMachineStateView(np.zeros(len(_ServeMachineStateView.get_fields())))
        x[1:] = record.to_vector()
        x.next_serve_t_s = context.get_time() + serve_wait_s(self._seed, j + 1, self._serve_cfg)
        context.SetDiscreteState(self._state, x[:])
        return record
