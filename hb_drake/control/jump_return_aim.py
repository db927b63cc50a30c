"""The in-flight aim (``hb_drake.control.aerial_aim``) on the striker's plans: which ticks aim,
at what point, and the correction kept from tick to tick."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hb_drake.control import strike_planning as sp
from hb_drake.control.aerial_aim import AerialAim
from hb_drake.control.strike_plan import StrikePlan


class JumpReturnAim:
    """A jump return's in-flight aim for the striker's command ticks.

    Args:
        aim: the kinematics (``AerialAim``).
        rise_m: the rise the arm plan assumed (``JumpHit.rise_m``): the plan's hit point lies
            this much below the shuttle's.
        timing_lead_s: ``striker.timing_lead_s`` (the shuttle's hit time is the plan's plus it).
        command_lead_s: the command's sample time after its tick.
        from_estimate: aim at the latest shuttle estimate flown to the hit, not the plan's point.
        drag_k: the drag k (1/m) to fly the estimate with, from the fitted one (or None).
    """

    def __init__(self, aim: AerialAim, rise_m: float, timing_lead_s: float,
                 command_lead_s: float, from_estimate: bool,
                 drag_k: Callable[[float | None], float]):  # fmt: skip
        self.aim = aim
        self._rise = np.array([0.0, 0.0, float(rise_m)])
        self._timing_lead_s, self._command_lead_s = float(timing_lead_s), float(command_lead_s)
        self._from_estimate, self._drag_k = bool(from_estimate), drag_k

    def from_estimate_at(self, plan: StrikePlan, t_s: float) -> bool:
        """Whether the tick at ``t_s`` aims ``plan`` from the shuttle's estimate."""
        t_shuttle = plan.t_hit_s + self._timing_lead_s
        return (self._from_estimate and plan.jump_return
                and self.aim.opens(t_s + self._command_lead_s, t_shuttle))

    def command(self, plan: StrikePlan, t_s: float, command, x_robot, shuttle_now, state,
                q_lo, q_hi) -> np.ndarray:
        """``command`` of the tick at ``t_s`` with the aim: made again on every tick of the
        window before the hit and kept in ``state`` (30,: [hit time s, dq (29)], updated in
        place), which holds the last one where none can be made (a foot down) and after the
        hit. ``shuttle_now``: (estimate (7,), fitted k or None) or None."""
        if not plan.jump_return:
            return command
        t_shuttle = plan.t_hit_s + self._timing_lead_s
        t_cmd = t_s + self._command_lead_s
        if self.aim.opens(t_cmd, t_shuttle):
            p_shuttle = plan.p_hit_C_m + self._rise
            if self._from_estimate and shuttle_now is not None:
                est = np.asarray(shuttle_now[0], float)
                if est[6] > 0.5 and np.all(np.isfinite(est[:6])):
                    p_shuttle, _ = sp.fly(est[:3], est[3:6], self._drag_k(shuttle_now[1]),
                                          t_shuttle - t_s)  # fmt: skip
            dq = self.aim.correction(x_robot, plan.traj.value(plan.t_hit_s).ravel(), p_shuttle,
                                     t_shuttle - t_cmd, plan.n_hit_W, plan.face)  # fmt: skip
            if dq is not None:
                state[0], state[1:] = t_shuttle, dq
        if state[0] != t_shuttle:
            return command
        return self.aim.apply(command, state[1:], t_cmd, t_shuttle, q_lo, q_hi)


__all__ = ["JumpReturnAim"]
