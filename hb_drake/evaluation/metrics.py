"""The evaluation's metrics, defined once: pure functions of per-serve records and of the joint
samples taken at the policy rate (50 Hz by default; the rate is part of every output because the
motion figures depend on it).

Success metrics (over the N served shuttles, in serve order):
  - SR = successes / N; SR-F, SR-B, SR-J = successes whose first contact was a forehand,
    backhand or jump stroke / N, so SR = SR-F + SR-B + SR-J (fractions, 0..1).
  - AC = mean length of the streaks of consecutive successes, each capped at 10
    (``hb_drake.systems.rally_referee.average_consecutive_hits``).

Motion metrics, from joint velocities q̇_k and torques τ_k sampled every dt = 1 / rate (s), by
finite differences inside one continuous segment (a reset starts a new segment; no difference
spans one):
  - joint acceleration  a_k = (q̇_{k+1} - q̇_k) / dt,             mean_{k,i} |a_{k,i}| (rad/s²)
  - joint jerk          j_k = (q̇_{k+2} - 2 q̇_{k+1} + q̇_k) / dt², mean_{k,i} |j_{k,i}| (rad/s³)
  - torque              mean_{k,i} |τ_{k,i}| (N·m)
  the means run over the 29 joints i and every difference / sample k of every serve. Velocities
  are the engines' own (not differenced positions), so a cubic q(t) gives the exact constant jerk
  6 c3 and the acceleration is the interval's mean.

Placement (successful returns of the model-based striker, which logs its target per serve):
  - landing_error_mean_m, landing_error_p90_m: mean and 90th percentile of the floor-plane
    distance between landing point and return target; landing_error_n their count.

Per serve the sums and counts are kept (:class:`MotionSums`), so the means over any set of serves
are exact whatever process played which serve.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hb_drake.control.placement import landing_error_summary
from hb_drake.systems.rally_referee import STREAK_CAP, average_consecutive_hits

STROKES = ("F", "B", "J")


@dataclass(frozen=True)
class MotionSums:
    """Sums of |a| (rad/s²), |jerk| (rad/s³), |τ| (N·m) and their element counts."""

    acc_abs_sum: float = 0.0
    acc_count: int = 0
    jerk_abs_sum: float = 0.0
    jerk_count: int = 0
    torque_abs_sum: float = 0.0
    torque_count: int = 0

    def __add__(self, other: MotionSums) -> MotionSums:
        return MotionSums(*(a + b for a, b in zip(self.as_tuple(), other.as_tuple())))

    def as_tuple(self) -> tuple:
        return (self.acc_abs_sum, self.acc_count, self.jerk_abs_sum, self.jerk_count,
                self.torque_abs_sum, self.torque_count)  # fmt: skip

    def means(self) -> dict[str, float]:
        """{joint_acc_radps2, jerk_radps3, torque_Nm} (NaN where nothing was sampled)."""
        def mean(s, n):
            return float(s / n) if n > 0 else float("nan")

        return {"joint_acc_radps2": mean(self.acc_abs_sum, self.acc_count),
                "jerk_radps3": mean(self.jerk_abs_sum, self.jerk_count),
                "torque_Nm": mean(self.torque_abs_sum, self.torque_count)}  # fmt: skip


def _segments(segment_id: np.ndarray | None, n: int) -> list[slice]:
    if segment_id is None:
        return [slice(0, n)]
    seg = np.asarray(segment_id)
    cuts = np.flatnonzero(np.diff(seg) != 0) + 1
    edges = [0, *cuts.tolist(), n]
    return [slice(a, b) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def joint_acceleration_radps2(v_radps: np.ndarray, dt_s: float) -> np.ndarray:
    """Forward differences (q̇_{k+1} - q̇_k) / dt of (T, n) velocity samples: (T-1, n) rad/s²."""
    return np.diff(np.asarray(v_radps, dtype=float), axis=0) / dt_s


def joint_jerk_radps3(v_radps: np.ndarray, dt_s: float) -> np.ndarray:
    """Second differences (q̇_{k+2} - 2 q̇_{k+1} + q̇_k) / dt² of (T, n) velocity samples:
    (T-2, n) rad/s³."""
    return np.diff(np.asarray(v_radps, dtype=float), n=2, axis=0) / dt_s**2


def motion_sums(v_radps: np.ndarray, tau_Nm: np.ndarray, dt_s: float,
                segment_id: np.ndarray | None = None) -> MotionSums:  # fmt: skip
    """:class:`MotionSums` of one serve's samples (T, 29) at period ``dt_s`` (s); differences
    only inside runs of equal ``segment_id`` (T,)."""
    if not dt_s > 0.0:
        raise ValueError(f"dt_s must be > 0, got {dt_s}")
    v = np.asarray(v_radps, dtype=float)
    tau = np.asarray(tau_Nm, dtype=float)
    if v.ndim != 2 or tau.shape != v.shape:
        raise ValueError(f"v {v.shape} and tau {tau.shape} must both be (T, joints)")
    acc_s = jerk_s = 0.0
    acc_n = jerk_n = 0
    for sl in _segments(segment_id, len(v)):
        a = joint_acceleration_radps2(v[sl], dt_s)
        j = joint_jerk_radps3(v[sl], dt_s)
        acc_s, acc_n = acc_s + float(np.abs(a).sum()), acc_n + a.size
        jerk_s, jerk_n = jerk_s + float(np.abs(j).sum()), jerk_n + j.size
    return MotionSums(acc_s, acc_n, jerk_s, jerk_n, float(np.abs(tau).sum()), tau.size)


def success_metrics(outcomes: Sequence[str], strokes: Sequence[str]) -> dict:
    """SR, SR-F/B/J (fractions of the served shuttles) and AC from per-serve outcome strings
    (``success`` is a success; anything else a failure) and first-contact strokes (F/B/J/none),
    in serve order."""
    if len(outcomes) != len(strokes):
        raise ValueError("outcomes and strokes must have one entry per serve")
    n = len(outcomes)
    ok = [o == "success" for o in outcomes]
    out = {"serves": n, "successes": int(sum(ok))}
    out["sr"] = out["successes"] / n if n else float("nan")
    for s in STROKES:
        hits = sum(1 for o, k in zip(ok, strokes) if o and k == s)
        out[f"sr_{s.lower()}"] = hits / n if n else float("nan")
    out["ac"] = average_consecutive_hits(ok, cap=STREAK_CAP)
    return out


def landing_error_metrics(rows: Sequence[dict]) -> dict:
    """landing_error_mean_m / _p90_m / _n over per-serve records (``landing_error_m``; NaN
    where the serve was not a successful return with a target; records without the column,
    written before it existed, count as NaN)."""
    return landing_error_summary([float(r.get("landing_error_m", float("nan"))) for r in rows])
