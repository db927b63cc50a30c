"""Legwork's abstract state and the bookkeeping on its plan history (pure; the system is
:mod:`hb_drake.systems.legwork`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hb_drake.control.lean import body_shift_W
from hb_drake.control.leg_plan import LegPlan

# Crossing times closer than this (s) belong to the same serve (the estimate's crossing time
# moves by a few ms between frames; serves are 1.5 s or more apart).
SAME_SERVE_S = 0.3


@dataclass(frozen=True)
class LegworkState:
    """The abstract state: the active plan (or None), the body's planned displacement at the
    hit (W, m) and the crossing time it was planned for, and the plans made so far."""

    plan: LegPlan | None = None
    shift_W: tuple = (0.0, 0.0, 0.0)
    t_cross_s: float = float("nan")
    history: tuple = ()
    on_request: bool = False  # the active plan is a jump the striker asked for

    def __deepcopy__(self, memo):
        return self


def jump_decided(history, t_cross_s: float) -> bool:
    """A jump was kept (not dropped) or refused for the serve crossing at ``t_cross_s``: that
    serve's jump is decided."""
    return any(h["kind"] == "jump" and (not h.get("dropped") or h.get("refused"))
               and abs(h["t_contact_s"] - t_cross_s) < SAME_SERVE_S for h in history)


def last_dropped(history) -> tuple:
    """``history`` with its last plan marked dropped."""
    return history[:-1] + ({**history[-1], "dropped": 1.0},)


def shift_to_come_W(st: LegworkState, t_s: float, t_cross_s: float) -> np.ndarray:
    """The body's planned move (W, m) from ``t_s`` to the hit of a shuttle crossing at
    ``t_cross_s``: along a lean, from ``t_s`` to that time (clamped to the plan: for a later
    serve's shuttle, the rest of the lean's way back; the striker plans on the measured body);
    for the other plans the whole planned move (``st.shift_W``) for their own serve's shuttle
    and none for another's."""
    if st.plan is None:
        return np.zeros(3)
    if st.plan.kind == "lean":
        return body_shift_W(st.plan, t_s, t_cross_s)
    if abs(t_cross_s - st.t_cross_s) < SAME_SERVE_S:
        return np.asarray(st.shift_W, float)
    return np.zeros(3)
