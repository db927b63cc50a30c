"""Running the rally: stand the robot, launch the serves, write the log.

:func:`start_rally` builds the diagram (:mod:`hb_drake.diagrams.rally_build`) and a Simulator with
the robot standing home; :func:`launch_serve` puts each serve's shuttle in flight;
:func:`run_rally` simulates N serves, writing ``rally_log.npz`` (see
:mod:`hb_drake.diagrams.rally_log`) and ``summary.json`` after every serve and on every exit
path (exception, Ctrl-C), then renders the replay (:mod:`hb_drake.diagrams.replay`). A fall
fails the serve and resets the robot to its ready stance (:mod:`hb_drake.diagrams.fall_reset`,
the evaluator's rule), so a long rally goes on after one; the summary lists the resets.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from hb_drake.atomic_file import atomic_write
from hb_drake.control.placement import landing_error_summary
from hb_drake.diagrams.fall_reset import advance_with_fall_checks
from hb_drake.diagrams.legwork_log import legwork_counts, legwork_records, write_legwork_log
from hb_drake.diagrams.rally_build import MODEL_BASED, RallyHandles, build_rally_diagram
from hb_drake.diagrams.rally_log import RallyLogWriter
from hb_drake.diagrams.rally_series import SeriesDrain
from hb_drake.diagrams.serve_decisions import assign_decisions
from hb_drake.models.drake_plant import set_home_state

_PROGRESS_CHUNK_S = 0.25  # simulated seconds between progress-bar updates
_WRITE_BUDGET_INV = 10.0  # a log write may take at most ~1/10 of the wall time between writes


def default_run_dir() -> Path:
    """``runs/rally-<UTC timestamp>/`` (relative to the working directory)."""
    return Path("runs") / ("rally-" + datetime.now(UTC).strftime("%Y%m%d-%H%M%S"))


def config_dict(config) -> dict:
    """The configuration as plain JSON-ready data (dataclasses as dicts, tuples as lists), as
    ``summary.json`` and the evaluator's ``metrics.json`` hold it."""

    def conv(x):
        if dataclasses.is_dataclass(x):
            return {f.name: conv(getattr(x, f.name)) for f in dataclasses.fields(x)}
        if isinstance(x, tuple):
            return [conv(v) for v in x]
        return x

    return conv(config)


@dataclass
class RallyResult:
    """What :func:`run_rally` produced."""

    out_dir: Path
    log_path: Path
    summary: dict
    replay: object | None = None


def _outcomes(handles: RallyHandles, root_context) -> list:
    ref_ctx = handles.referee.GetMyContextFromRoot(root_context)
    return list(handles.referee.GetOutputPort("outcomes").Eval(ref_ctx))


_INT_METRICS = ("serves", "hits", "successes", "falls")


def _metrics(handles: RallyHandles, root_context) -> dict:
    from hb_drake.systems.rally_referee import MetricsView

    ref_ctx = handles.referee.GetMyContextFromRoot(root_context)
    m = handles.referee.GetOutputPort("metrics").Eval(ref_ctx)
    names = MetricsView.get_fields()
    return {n: (int(round(x)) if n in _INT_METRICS else float(x)) for n, x in zip(names, m)}


def _merge_outcomes(serves: list[dict], outcomes: list) -> None:
    """Copy the referee's judged outcomes into the per-serve records (codes as strings:
    outcome = the ``Outcome`` name in lower case, stroke F/B/J/none, contact_t NaN if none)."""
    for rec in outcomes:
        j = int(rec.serve_index)
        if 0 <= j < len(serves):
            serves[j]["contact_t"] = float(rec.contact_t_s) if rec.contact_t_s >= 0 else np.nan
            serves[j]["outcome"] = rec.outcome.name.lower()
            serves[j]["stroke"] = "none" if rec.stroke.name == "NONE" else rec.stroke.name
            land = tuple(rec.landing_xy_m)  # (0, 0): it never landed
            serves[j]["landing_xy_m"] = [np.nan, np.nan] if land == (0.0, 0.0) else list(land)


@dataclasses.dataclass
class RallySimulation:
    """A built rally with its simulator, the robot standing home and no serve launched yet."""

    diagram: object
    handles: RallyHandles
    simulator: Simulator
    root: object          # the simulator's root context
    plant_context: object
    machine_context: object  # the ServeMachine's context (serve timing, launches)


def launch_serve(rs: RallySimulation, serve_index: int | None = None):
    """Draw the next serve (or serve ``serve_index``) at the context's time, put the shuttle at
    its launch state and disarm RacketImpact (a force armed from the old shuttle must not act on
    the new one). Returns the ServeRecord. Call it when the simulation reaches the machine's
    next serve time."""
    from hb_drake.systems.serve_machine import launch_shuttle

    h = rs.handles
    record = h.serve_machine.serve(rs.machine_context, serve_index=serve_index)
    launch_shuttle(h.plant, rs.plant_context, h.robot.shuttle, record)
    h.impact.disarm(h.impact.GetMyMutableContextFromRoot(rs.root))
    return record


def start_rally(config, policy: str = MODEL_BASED, *,
                mocap_seed: int | None = None) -> RallySimulation:  # fmt: skip
    """Build the rally diagram and a Simulator, and stand the robot in its home posture at
    ``config.robot``'s placement (what ``run_rally`` and the RTF benchmark both start from)."""
    diagram, h = build_rally_diagram(config, policy, mocap_seed=mocap_seed)
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    plant_ctx = h.plant.GetMyMutableContextFromRoot(root)
    set_home_state(h.plant, plant_ctx, h.robot, config.robot.base_xy_m, config.robot.base_yaw_rad)
    return RallySimulation(diagram, h, simulator, root, plant_ctx,
                           h.serve_machine.GetMyMutableContextFromRoot(root))  # fmt: skip


def run_rally(config, *, serves: int = 10, policy: str = MODEL_BASED,
              out_dir: str | Path | None = None, progress: bool = True,
              render: bool | None = None,
              on_serve: Callable[[int], None] | None = None) -> RallyResult:  # fmt: skip
    """Simulate ``serves`` serves and write the log, the summary and (optionally) the replay.

    Args:
        config: ``HbConfig`` (its ``seed`` seeds the serves and the mocap noise).
        serves: number of serves launched; the run ends ``rally.tail_s`` after the last one.
        policy: ``"model-based"`` or a checkpoint (see :func:`resolve_policy`).
        out_dir: run directory (default ``runs/rally-<UTC timestamp>/``).
        progress: show a tqdm bar (simulated seconds, with the serve and the real-time factor).
        render: render the replay at the end (default ``config.rally.render_replay``).
        on_serve: called with the serve index at each serve boundary, after the log is written
            (a test hook).

    The log and the summary are rewritten at every serve boundary (skipped only while a rewrite
    of the growing file would take over ~10% of the wall time since the last one) and always on
    every exit path, so an exception or Ctrl-C keeps every completed serve (the exception is
    re-raised) and even a hard kill loses at most the last few serves of a long rally.
    """
    from tqdm import tqdm

    from hb_drake.physics.serves import serve_wait_s

    if serves < 1:
        raise ValueError(f"serves must be >= 1, got {serves}")
    out = Path(out_dir) if out_dir is not None else default_run_dir()
    build_t0 = time.perf_counter()
    rs = start_rally(config, policy)  # refuses a bad checkpoint before any directory is made
    out.mkdir(parents=True, exist_ok=True)
    h, simulator, root = rs.handles, rs.simulator, rs.root
    machine_ctx = rs.machine_context
    series = SeriesDrain(h)
    writer = RallyLogWriter(out / "rally_log.npz", h.layout.robot_q_names,
                            with_z=h.low_level is not None)  # fmt: skip
    summary_path = out / "summary.json"
    state = {"wall_s": 0.0, "complete": False, "stopped_by": "running", "resets_t_s": []}

    io = {"last_write": -np.inf, "write_s": 0.0}

    def flush(force: bool = True):
        chunk = series.drain(root)
        if chunk is not None:
            writer.append_series(chunk)
        _merge_outcomes(writer.serves, _outcomes(h, root))
        if h.striker is not None:
            s_ctx = h.striker.GetMyContextFromRoot(root)
            assign_decisions(writer.serves, h.striker.decisions(s_ctx))
        # Every serve boundary writes, unless writing would cost more than ~10% of the wall time
        # (a long rally's log is rewritten whole each time); exit paths always write.
        now = time.perf_counter()
        if not (force or now - io["last_write"] >= _WRITE_BUDGET_INV * io["write_s"]):
            return None
        writer.flush()
        legwork = {}
        if h.legwork is not None:
            records = legwork_records(h.legwork.history(h.legwork.GetMyContextFromRoot(root)),
                                      [r["t_s"] for r in writer.serves])  # fmt: skip
            write_legwork_log(out / "legwork.json", records)
            legwork = legwork_counts(records)
        metrics = _metrics(h, root)
        sim_t = float(root.get_time())
        summary = {
            **{k: metrics.get(k) for k in ("serves", "hits", "successes", "sr", "sr_f", "sr_b",
                                           "sr_j", "ac", "falls")},
            "sim_time_s": sim_t, "wall_time_s": state["wall_s"],
            "real_time_factor": sim_t / state["wall_s"] if state["wall_s"] > 0 else None,
            "seed": int(config.seed), "config": config_dict(config),
            "policy": h.policy_name, "serves_planned": int(serves),
            "serves_launched": len(writer.serves), "complete": state["complete"],
            "stopped_by": state["stopped_by"], "log_rate_hz": config.rally.log_rate_hz,
            "build_time_s": build_time_s,
            "resets": len(state["resets_t_s"]), "reset_t_s": list(state["resets_t_s"]),
            **landing_error_summary(writer.arrays()["landing_error"]), **legwork,
        }  # fmt: skip
        with atomic_write(summary_path, "w") as f:
            f.write(json.dumps(summary, indent=2, default=json_default))
        io["write_s"], io["last_write"] = time.perf_counter() - now, time.perf_counter()
        return summary

    simulator.Initialize()
    build_time_s = time.perf_counter() - build_t0
    # The serve schedule depends only on the seed (ServeMachine draws wait j from its own
    # stream), so the bar's total simulated time is known up front.
    t_total = sum(serve_wait_s(h.serve_machine.seed, j, config.serve) for j in range(serves))
    t_total += config.rally.tail_s
    bar = tqdm(total=round(t_total, 3), desc="rally", unit="sim s", disable=not progress,
               bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}"
                          "{postfix}]")  # fmt: skip

    def timed_advance_to(t_s: float) -> None:  # the simulation's own wall time, for the RTF
        w0 = time.perf_counter()
        simulator.AdvanceTo(t_s)
        state["wall_s"] += time.perf_counter() - w0

    def advance(t_target: float, serve_label: str) -> None:
        def on_chunk(t_next: float, reset: bool) -> None:
            if reset:
                state["resets_t_s"].append(round(float(root.get_time()), 6))
            if t_next - bar.n < _PROGRESS_CHUNK_S and t_next < t_target:
                return
            bar.update(min(t_next, bar.total) - bar.n)
            bar.set_postfix_str(f"serve {serve_label}, "
                                f"rtf {root.get_time() / max(state['wall_s'], 1e-9):.2f}")

        advance_with_fall_checks(rs, config, t_target, on_chunk, advance_to=timed_advance_to)

    try:
        for j in range(serves):
            advance(h.serve_machine.next_serve_time_s(machine_ctx), f"{j}/{serves}")
            flush(force=False)
            if on_serve is not None:
                on_serve(j)
            record = launch_serve(rs)
            writer.serves.append(record.as_log_dict())
        advance(float(root.get_time()) + config.rally.tail_s, f"{serves}/{serves}")
        state["complete"], state["stopped_by"] = True, "finished"
    except BaseException as e:  # keep the completed serves on every exit path, then re-raise
        state["stopped_by"] = ("KeyboardInterrupt" if isinstance(e, KeyboardInterrupt)
                               else f"{type(e).__name__}: {e}")  # fmt: skip
        bar.close()
        flush()
        raise
    bar.close()
    summary = flush()
    result = RallyResult(out, writer.path, summary)
    if config.rally.render_replay if render is None else render:
        from hb_drake.diagrams.replay import render_replay

        result.replay = render_replay(writer.path, out, config=config)
    return result


def json_default(x):
    """``json.dump`` default for NumPy scalars and arrays (anything else as its str)."""
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)
