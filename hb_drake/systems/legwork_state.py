"""Legwork's abstract state and the bookkeeping on its plan history (pure; the system is
:mod:`hb_drake.systems.legwork`)."""

from __future__ import annotations

from dataclasses import dataclass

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
