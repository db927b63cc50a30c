"""Contact windows: when is a served shuttle inside the robot's reachable set, and is there time
to act on it at 50 Hz?

For each serve of the configured distribution (drawn exactly as the runtime's ServeMachine does:
``hb_drake.physics.serves.sample_serve`` with ``serve_rng(seed, i)``, launch velocity from
``hb_drake.physics.serve_solver``), the flight (the engines' step law,
``hb_drake.physics.flight.law_step``) is sampled every ``flight_dt_s`` in the robot frame B and
tested against the reachability map's interpolated indicator (``ReachabilityMap.indicator``,
reachable where >= 0.5). Entry/exit times are the linear-interpolation crossings of the 0.5
level between samples.

Per serve and mode: the longest window [t_in, t_out], its duration, the number of policy ticks
inside it (ticks at t = j / policy_rate_hz after launch, i.e. the serve launched on a tick; the
worst phase gives floor(duration * rate)), the hit time t* (the tick nearest the window centre)
and whether [t* - n, t* + n] ticks fits inside the window. Latency budget: mocap latency +
estimator convergence (``MocapEstimator``'s ``MIN_VALID_SAMPLES`` mocap frames) + one control
period, against the time from launch to t*.

What the windows do not check (so they are necessary, not sufficient, conditions): the time the
robot needs to move from its ready posture to the hit posture (the reachable set is static), and
in the jump mode that the body is near its apex only briefly (the jump set is the envelope of
every height the jump passes through, so a jump-mode window is an upper bound).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from hb_drake.physics.flight import LAW_STEP_S, law_step


def crossing_windows(t_s: np.ndarray, value: np.ndarray, level: float = 0.5) -> list[tuple]:
    """Maximal intervals where ``value(t) >= level``, with the boundaries at the linear
    interpolation of the level crossing between samples.

    Args:
        t_s: increasing sample times (N,), s.
        value: samples (N,).

    Returns:
        list of (t_in_s, t_out_s); a window open at the first/last sample starts/ends there.
    """
    t = np.asarray(t_s, float)
    v = np.asarray(value, float) - level
    inside = v >= 0.0
    if not inside.any():
        return []
    edges = np.diff(inside.astype(np.int8))
    starts = list(np.flatnonzero(edges == 1) + 1)  # first inside sample of each run
    ends = list(np.flatnonzero(edges == -1))  # last inside sample of each run
    if inside[0]:
        starts.insert(0, 0)
    if inside[-1]:
        ends.append(len(t) - 1)
    out = []
    for i, j in zip(starts, ends):
        if i == 0:
            t_in = t[0]
        else:
            a, b = v[i - 1], v[i]
            t_in = t[i - 1] + (t[i] - t[i - 1]) * (-a) / (b - a)
        if j == len(t) - 1:
            t_out = t[-1]
        else:
            a, b = v[j], v[j + 1]
            t_out = t[j] + (t[j + 1] - t[j]) * a / (a - b)
        out.append((float(t_in), float(t_out)))
    return out


def ticks_in(t_in_s: float, t_out_s: float, period_s: float) -> np.ndarray:
    """Tick indices j with t_in <= j * period <= t_out (ticks at multiples of ``period_s``)."""
    lo = int(np.ceil(t_in_s / period_s - 1e-9))
    hi = int(np.floor(t_out_s / period_s + 1e-9))
    return np.arange(lo, hi + 1)


@dataclass(frozen=True)
class WindowReport:
    """The longest window of one serve in one mode (NaN / 0 when there is none)."""

    t_in_s: float
    t_out_s: float
    duration_s: float
    ticks: int  # policy ticks inside (launch on a tick)
    ticks_worst_phase: int  # floor(duration / period)
    t_star_s: float  # hit tick nearest the window centre
    hit_window_fits: bool  # [t* - n, t* + n] ticks inside, launch on a tick
    hit_window_fits_any_phase: bool  # ... whatever the launch phase
    n_windows: int


def window_report(t_s, value, period_s: float, half_ticks: int, wins=None) -> WindowReport:
    """The longest reachable window of one flight (see module doc); ``wins`` the flight's
    ``crossing_windows`` when already computed."""
    wins = crossing_windows(t_s, value) if wins is None else wins
    if not wins:
        return WindowReport(np.nan, np.nan, 0.0, 0, 0, np.nan, False, False, 0)
    t_in, t_out = max(wins, key=lambda w: w[1] - w[0])
    d = t_out - t_in
    ticks = ticks_in(t_in, t_out, period_s)
    if len(ticks):
        j_star = int(ticks[np.argmin(np.abs(ticks * period_s - 0.5 * (t_in + t_out)))])
        # The centred tick maximizes the margin; fits iff j* +- n are both inside.
        fits = bool(ticks[0] <= j_star - half_ticks and j_star + half_ticks <= ticks[-1])
        t_star = j_star * period_s
    else:
        fits, t_star = False, 0.5 * (t_in + t_out)
    worst = int(np.floor(d / period_s + 1e-9))
    return WindowReport(float(t_in), float(t_out), float(d), int(len(ticks)), worst,
                        float(t_star), fits, worst >= 2 * half_ticks + 1, len(wins))  # fmt: skip


def flights_B(records, base_xy_m, base_yaw_rad: float, dt_s: float, t_max_s: float,
              law_step_s: float = LAW_STEP_S):  # fmt: skip
    """Sampled law flights of ``records`` (ServeRecords) in the robot frame B, batched.

    Each flight is stepped by the law (``law_step_s``) and sampled every ``dt_s`` (a whole
    number of law steps) from launch until ``t_max_s`` (samples after the shuttle reaches the
    floor are set far below it, so they are never inside the reachable set).

    Returns:
        (t (T,), p_B (S, T, 3)).
    """
    p = np.array([r.p0_C_m for r in records], float)
    v = np.array([r.v0_C_mps for r in records], float)
    k = np.array([r.k_per_m for r in records], float)
    per = round(dt_s / law_step_s)
    if per < 1 or abs(per * law_step_s - dt_s) > 1e-9 * dt_s:
        raise ValueError(f"flight sampling step {dt_s} s must be a whole number of law steps "
                         f"({law_step_s} s)")  # fmt: skip
    n = int(np.ceil(t_max_s / dt_s))
    P = np.empty((len(records), n + 1, 3))
    P[:, 0] = p
    landed = p[:, 2] < 0.0
    for i in range(n):
        for _ in range(per):
            p, v = law_step(p, v, k, law_step_s)
        landed |= p[:, 2] < 0.0
        P[:, i + 1] = p
        P[landed, i + 1, 2] = -10.0
    return np.arange(n + 1) * dt_s, court_to_B(P, base_xy_m, base_yaw_rad)


def court_to_B(p_C_m, base_xy_m, base_yaw_rad: float) -> np.ndarray:
    """Court-frame points (..., 3) in the robot frame B (origin on the floor at the base xy,
    x along the base heading)."""
    c, s = np.cos(base_yaw_rad), np.sin(base_yaw_rad)
    R_BC = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # rotation C -> B (yaw^-1)
    base = np.array([base_xy_m[0], base_xy_m[1], 0.0])
    return (np.asarray(p_C_m, float) - base) @ R_BC.T


def latency_budget_s(config) -> dict:
    """The time between a serve and the first moment the controller can act on it."""
    v = config.verification
    from hb_drake.systems.mocap_estimator import MIN_VALID_SAMPLES

    # The estimator flags its estimate valid after MIN_VALID_SAMPLES frames of a segment.
    conv = MIN_VALID_SAMPLES / config.mocap.rate_hz
    period = config.sim.policy_period_s
    return dict(mocap_latency_s=v.mocap_latency_s, estimator_convergence_s=conv,
                estimator_min_valid_samples=MIN_VALID_SAMPLES,
                control_period_s=period, total_s=v.mocap_latency_s + conv + period)  # fmt: skip


def scaled_range(lo_hi, scale: float) -> tuple[float, float]:
    """A range scaled about its centre."""
    lo, hi = lo_hi
    c, w = 0.5 * (lo + hi), 0.5 * (hi - lo)
    return (c - scale * w, c + scale * w)


def serve_config_variant(config, target_scale: float = 1.0, drag_k: float | None = None):
    """``config`` with the hit-target ranges scaled about their centres and/or drag k fixed."""
    serve = dataclasses.replace(
        config.serve,
        target_y_offset_range_m=scaled_range(config.serve.target_y_offset_range_m, target_scale),
        target_z_range_m=scaled_range(config.serve.target_z_range_m, target_scale),
        jump_target_z_range_m=scaled_range(config.serve.jump_target_z_range_m, target_scale))
    shuttle = config.shuttle
    if drag_k is not None:
        shuttle = dataclasses.replace(shuttle, drag_k_range_per_m=(drag_k, drag_k))
    return dataclasses.replace(config, serve=serve, shuttle=shuttle)


def draw_serves_range(config, lo: int, hi: int):
    """Serves ``lo .. hi-1`` of ``config``'s ServeMachine stream (seed ``config.seed``), aimed at
    ``config.robot.base_xy_m``. Serves whose launch cannot be solved are returned as None
    (counted as infeasible)."""
    from hb_drake.physics.serve_solver import ServeSolveError
    from hb_drake.physics.serves import sample_serve, serve_rng

    out = []
    for i in range(lo, hi):
        try:
            out.append(sample_serve(serve_rng(config.seed, i), config.serve, config.shuttle,
                                    config.robot.base_xy_m, 0.0, serve_index=i))  # fmt: skip
        except ServeSolveError:
            out.append(None)
    return out


def analyse_serves(config, rmap, records, modes=("standing", "jump")) -> dict:
    """Per-serve windows in each mode, the latency budget and the feasibility classes.

    A serve is feasible in a mode when the hit window fits (launch on a tick) and t* leaves the
    latency budget. Classes: ``standing`` (feasible standing), ``jump_only`` (feasible in the
    jump mode only), ``infeasible`` (neither, including unsolvable launches). ``fractions``
    allow the hit anywhere on the flight (the longest window); ``fractions_at_crossing`` only at
    the serve's planned crossing (its target point at ``flight_time_s``, where the model-based
    striker aims): the hit window centred on the crossing tick must lie inside one window.
    """
    vcfg = config.verification
    period = config.sim.policy_period_s
    lat = latency_budget_s(config)
    valid = [r for r in records if r is not None]
    t_max = max(r.flight_time_s for r in valid) + 1.0 if valid else 1.0
    per_serve = [dict(serve_index=i, solved=r is not None) for i, r in enumerate(records)]
    if valid:
        t, p_B = flights_B(valid, config.robot.base_xy_m, config.robot.base_yaw_rad,
                           vcfg.flight_dt_s, t_max)  # fmt: skip
        for m in modes:
            ind = rmap.indicator(m)
            vals = ind(p_B.reshape(-1, 3)).reshape(p_B.shape[:2])
            j = 0
            for rec in per_serve:
                if not rec["solved"]:
                    continue
                wins = crossing_windows(t, vals[j])
                w = window_report(t, vals[j], period, config.skill.hit_window_half_ticks, wins)
                d = dataclasses.asdict(w)
                d["latency_margin_s"] = (w.t_star_s - lat["total_s"]) if w.ticks else np.nan
                d["feasible"] = bool(w.hit_window_fits and d["latency_margin_s"] > 0.0)
                # At the planned crossing (the serve's target, where the striker aims): the
                # hit window centred on the tick nearest the crossing time inside one window.
                T = valid[j].flight_time_s
                jt = int(round(T / period))
                n_half = config.skill.hit_window_half_ticks
                d["at_crossing_reachable"] = bool(
                    ind(court_to_B(valid[j].target_p_C_m, config.robot.base_xy_m,
                                   config.robot.base_yaw_rad))[0] >= 0.5)  # fmt: skip
                lo_s, hi_s = (jt - n_half) * period, (jt + n_half) * period
                d["at_crossing_feasible"] = bool(T > lat["total_s"] and any(
                    a <= lo_s + 1e-9 and hi_s <= b + 1e-9 for a, b in wins))
                rec[m] = d
                j += 1
        j = 0
        for rec in per_serve:
            if rec["solved"]:
                r = valid[j]
                rec.update(k_per_m=r.k_per_m, flight_time_s=r.flight_time_s,
                           target_B_m=court_to_B(r.target_p_C_m, config.robot.base_xy_m,
                                                 config.robot.base_yaw_rad).tolist(),
                           needs_jump=bool(r.needs_jump))  # fmt: skip
                j += 1
    n = max(1, len(per_serve))
    out = {}
    for name, key in (("class", "feasible"), ("class_at_crossing", "at_crossing_feasible")):
        classes = []
        for rec in per_serve:
            st = rec.get("standing", {}).get(key, False)
            jp = rec.get("jump", {}).get(key, False)
            classes.append("standing" if st else ("jump_only" if jp else "infeasible"))
            rec[name] = classes[-1]
        out[name] = {c: classes.count(c) / n for c in ("standing", "jump_only", "infeasible")}
    # Cross-check with the ServeMachine's own label (its jump branch aims above standing reach).
    branch = {}
    for label in (False, True):
        recs = [r for r in per_serve if r.get("needs_jump") is label]
        branch["jump_branch" if label else "standing_branch"] = dict(
            serves=len(recs), **{c: sum(r["class_at_crossing"] == c for r in recs)
                                 for c in ("standing", "jump_only", "infeasible")})  # fmt: skip
    return dict(per_serve=per_serve, fractions=out["class"],
                fractions_at_crossing=out["class_at_crossing"], at_crossing_by_branch=branch,
                latency_budget=lat,
                num_serves=len(per_serve), num_unsolved=len(records) - len(valid))  # fmt: skip
