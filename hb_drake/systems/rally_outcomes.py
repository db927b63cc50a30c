"""The rally's judging vocabulary and its metrics, as plain data and pure functions (the
``RallyReferee`` LeafSystem, the evaluator's judge and the striker rigs share them).

Outcome codes (``Outcome``): SUCCESS = contact, net cleared and landed in the region; MISS = no
contact before the shuttle landed (or before the next serve); NET = contact but the return did
not clear the net (into the net, under it, or landed short on our side); OUT = cleared the net,
landed outside the region; FALL = the robot fell before making contact. Strokes (``Stroke``): F
(forehand face), B (backhand face), J (neither foot on the floor at contact).

Metrics (``MetricsView``, :func:`compute_metrics`):
  sr = successes / serves; sr_f, sr_b, sr_j = successes whose first contact was F, B, J
  / serves (so sr = sr_f + sr_b + sr_j); hits = serves with a racket contact; falls = fall
  onsets; ac = average consecutive hits: successive successful returns form a streak, a streak
  ends at a failed serve or when it reaches 10 (the cap; the next success starts a new one);
  ac = mean length of the streaks, each holding at least one success (0 if there is none).
  A failure after a failure opens no streak: with successes i.i.d. at rate p this gives
  ac = (1 - p^10) / (1 - p), e.g. 6.08 at the reference design's SR 0.883 against its published
  AC 5.98 (counting empty streaks would give 0.88 x that).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from pydrake.common.containers import namedview

STREAK_CAP = 10


class Outcome(IntEnum):
    PENDING = 0
    SUCCESS = 1
    MISS = 2
    NET = 3
    OUT = 4
    FALL = 5


class Stroke(IntEnum):
    NONE = 0
    F = 1
    B = 2
    J = 3


@dataclass(frozen=True)
class ServeOutcome:
    """One judged serve (times in s, positions in m, court frame C)."""

    serve_index: int
    serve_t_s: float
    contact_t_s: float  # NaN-free: -1 when there was no contact
    outcome: Outcome
    stroke: Stroke
    landing_xy_m: tuple[float, float]  # (0, 0) when it never landed (e.g. MISS by next serve)
    fell: bool
    predicted: bool  # finished by the drag model (the next serve came first)
    # At the first contact (m/s, -1 without one): the racket's string-bed point, and the
    # shuttle's speed leaving the strings.
    racket_speed_mps: float = -1.0
    exit_speed_mps: float = -1.0


def nan_if_none(x: float) -> float:
    """``x``, or NaN for the -1 a ``ServeOutcome`` holds where there is none (no contact)."""
    return float(x) if x >= 0.0 else float("nan")


MetricsView = namedview("RefereeMetrics", ["serves", "hits", "successes", "sr", "sr_f", "sr_b",
                                           "sr_j", "ac", "falls"])  # fmt: skip
METRICS_SIZE = len(MetricsView.get_fields())

def compute_metrics(outcomes, falls: int = 0) -> np.ndarray:
    """The ``metrics`` vector (``MetricsView`` layout) of judged outcomes (in serve order)."""
    judged = [o for o in outcomes if o.outcome != Outcome.PENDING]
    m = MetricsView(np.zeros(METRICS_SIZE))
    n = len(judged)
    m.serves = n
    m.hits = sum(o.contact_t_s >= 0.0 for o in judged)
    ok = [o for o in judged if o.outcome == Outcome.SUCCESS]
    m.successes = len(ok)
    if n:
        m.sr = len(ok) / n
        m.sr_f = sum(o.stroke == Stroke.F for o in ok) / n
        m.sr_b = sum(o.stroke == Stroke.B for o in ok) / n
        m.sr_j = sum(o.stroke == Stroke.J for o in ok) / n
    m.ac = average_consecutive_hits([o.outcome == Outcome.SUCCESS for o in judged])
    m.falls = falls
    return m[:].copy()


def classify_return(net_cleared: bool, landing_xy_m, court) -> Outcome:
    """The outcome of a serve that was hit: NET if the return did not clear the net, else
    SUCCESS if it landed in the singles region (``court.in_landing_region``), else OUT."""
    if not net_cleared:
        return Outcome.NET
    return Outcome.SUCCESS if bool(court.in_landing_region(*landing_xy_m)) else Outcome.OUT


def average_consecutive_hits(successes, cap: int = STREAK_CAP) -> float:
    """Mean streak length of consecutive successes (see the module docstring), streaks capped
    at ``cap``."""
    streaks, current = [], 0
    for s in successes:
        if s:
            current += 1
            if current == cap:
                streaks.append(current)
                current = 0
        else:
            if current > 0:
                streaks.append(current)
            current = 0
    if current > 0:
        streaks.append(current)
    return float(np.mean(streaks)) if streaks else 0.0
