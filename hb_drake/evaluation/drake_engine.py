"""The Drake engine of the evaluation: the rally diagram played block by block.

Each block (``hb_drake.evaluation.protocol``) builds the rally diagram for the player, stands the
robot at home at t = 0 and launches serves ``first .. stop-1`` at the protocol's drawn times
(serve j is the serve machine's draw j). The rally referee judges every serve. A fall fails the
serve and resets the robot to its ready stance and the player to start-up
(:mod:`hb_drake.diagrams.fall_reset`, the rally runner's rule too); the samples after the reset
start a new segment. The block ends with the launch of serve ``stop`` (not recorded),
so the block's last serve is judged exactly like the others: at its landing or at the next
launch.

Joint samples come from the diagram's loggers at ``config.rally.log_rate_hz`` (the policy rate).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hb_drake.diagrams.fall_reset import advance_with_fall_checks
from hb_drake.diagrams.serve_decisions import legwork_plans, striker_decision
from hb_drake.evaluation.metrics import motion_sums
from hb_drake.evaluation.protocol import block_launch_times_s, mocap_seed
from hb_drake.evaluation.records import ServeResult, serve_row
from hb_drake.physics.flight import launch_time_s
from hb_drake.systems.rally_outcomes import nan_if_none


def judged_from_outcome(o) -> dict:
    """The record fields of a ``RallyReferee`` ``ServeOutcome``."""
    land = (np.nan, np.nan) if tuple(o.landing_xy_m) == (0.0, 0.0) else tuple(o.landing_xy_m)
    return {"contact_t_s": nan_if_none(o.contact_t_s),
            "stroke": "none" if o.stroke.name == "NONE" else o.stroke.name,
            "outcome": o.outcome.name.lower(), "landing_x_m": land[0], "landing_y_m": land[1],
            "fell": bool(o.fell), "predicted": bool(o.predicted),
            "racket_speed_mps": nan_if_none(o.racket_speed_mps),
            "exit_speed_mps": nan_if_none(o.exit_speed_mps)}  # fmt: skip


class DrakeEngine:
    """Plays evaluation blocks in the Drake rally diagram.

    Args:
        config: ``HbConfig`` with the protocol applied (``apply_protocol``); its seed seeds the
            serves.
        player: ``"model-based"`` or a checkpoint directory (``build_rally_diagram``'s policy).
    """

    name = "drake"

    def __init__(self, config, player: str):
        self.config = config
        self.player = player
        self.sample_rate_hz = float(config.rally.log_rate_hz)

    def check_player(self) -> None:
        """Build the diagram once: a checkpoint the runtime refuses raises here."""
        from hb_drake.diagrams.rally_build import build_rally_diagram

        build_rally_diagram(self.config, self.player)

    def play_block(self, block_index: int, first: int, stop: int,
                   on_serve: Callable[[ServeResult], None]) -> None:  # fmt: skip
        from hb_drake.diagrams.rally_run import launch_serve, start_rally

        cfg = self.config
        rs = start_rally(cfg, self.player,
                         mocap_seed=mocap_seed(cfg.seed, block_index, cfg.mocap.noise_stream))
        h, sim, root = rs.handles, rs.simulator, rs.root
        sim.Initialize()
        referee_ctx = h.referee.GetMyContextFromRoot(root)
        times = block_launch_times_s(cfg.seed, first, stop, cfg.serve)
        samples = _Samples(h)
        pending: dict[int, tuple] = {}  # serve index -> (record, window start, window end)
        emitted: set[int] = set()

        def emit_judged():
            for o in h.referee.outcomes(referee_ctx):
                j = int(o.serve_index)
                if j in pending and j not in emitted and pending[j][2] is not None:
                    rec, t0, t1 = pending[j]
                    motion = samples.window(t0, t1)
                    sums = motion_sums(motion["v_radps"], motion["tau_Nm"],
                                       1.0 / self.sample_rate_hz, motion["segment"])
                    row = serve_row(rec, block_index, cfg.robot.base_xy_m,
                                    judged_from_outcome(o), sums,
                                    striker_decision(h.striker, root, t0, t1),
                                    legwork_plans(h.legwork, root, t0, t1))  # fmt: skip
                    emitted.add(j)
                    on_serve(ServeResult(row, motion))

        def on_chunk(_t_s: float, reset: bool) -> None:
            samples.drain(root)  # the chunk's samples, logged before any reset
            if reset:
                samples.segment += 1
            emit_judged()

        def advance(t_target):
            advance_with_fall_checks(rs, cfg, t_target, on_chunk)

        h_s = float(cfg.sim.time_step_s)
        for i, j in enumerate(range(first, stop + 1)):
            advance(launch_time_s(float(times[i]), h_s))  # launches on a step boundary
            t = float(root.get_time())
            if j - 1 in pending:
                rec, t0, _ = pending[j - 1]
                pending[j - 1] = (rec, t0, t)
            record = launch_serve(rs, serve_index=j)
            if j < stop:
                pending[j] = (record, t, None)
        # The launch of serve ``stop`` ends serve stop-1; the referee judges it at its next tick.
        advance(float(root.get_time()) + 2.0 * cfg.rally.referee_period_s)
        missing = [j for j in range(first, stop) if j not in emitted]
        if missing:
            raise RuntimeError(f"serves {missing} were not judged by the end of block "
                               f"{block_index}")  # fmt: skip


class _Samples:
    """The loggers' joint samples (q, q̇ from the state log, τ = net actuation), with the
    segment counter (incremented by a reset)."""

    def __init__(self, handles):
        self.h = handles
        self.segment = 0
        L = handles.layout
        self._q, self._v = np.asarray(L.joint_q), np.asarray(L.joint_v)
        self._parts = {k: [] for k in ("t_s", "q_rad", "v_radps", "tau_Nm", "segment")}

    def drain(self, root) -> None:
        logs = {n: self.h.loggers[n].FindMutableLog(root) for n in ("state", "tau")}
        t = logs["state"].sample_times().copy()
        x, tau = logs["state"].data().T.copy(), logs["tau"].data().T.copy()
        for lg in logs.values():
            lg.Clear()
        n = min(len(t), len(tau))
        if n == 0:
            return
        self._parts["t_s"].append(t[:n])
        self._parts["q_rad"].append(x[:n, self._q])
        self._parts["v_radps"].append(x[:n, self._v])
        self._parts["tau_Nm"].append(tau[:n])
        self._parts["segment"].append(np.full(n, self.segment))

    def window(self, t0: float, t1: float) -> dict:
        """Samples with t0 <= t < t1 (s)."""
        cat = {k: np.concatenate(v) if v else np.zeros((0,)) for k, v in self._parts.items()}
        self._parts = {k: [v] for k, v in cat.items()}
        m = (cat["t_s"] >= t0 - 1e-9) & (cat["t_s"] < t1 - 1e-9)
        return {k: v[m] for k, v in cat.items()}
