"""ServeJudge: the rally referee's serve judging as plain Python, for an engine without Drake's
contact results (the MuJoCo evaluator). The definitions are ``RallyReferee``'s
(``hb_drake.systems.rally_referee``, its module docstring): first racket contact, stroke class at
that contact (J if neither foot is on the floor, else F / B by the face hit), net clearance at the
return's first crossing of x = 0 (interpolated), landing when the shuttle centre is within the
tolerance of its radius above the floor, outcomes SUCCESS / MISS / NET / OUT / FALL, a fall
(pelvis below 0.45 m or a non-foot robot body on the floor) failing a serve not yet hit, and a
return still flying at the next launch finished by the drag model (5 ms RK4 steps, as the
referee does).

Call :meth:`new_serve` at each launch and :meth:`update` at each judging tick with the engine's
state; judged serves appear in :attr:`outcomes` (serve index -> the record fields of
``hb_drake.evaluation.records.serve_row``'s ``judged``).
"""

from __future__ import annotations

import math

from hb_drake.physics.drag import rk4_step_xyz
from hb_drake.systems.rally_outcomes import nan_if_none
from hb_drake.systems.rally_referee import classify_return

_IDLE, _INCOMING, _RETURNED = 0, 1, 2


class ServeJudge:
    """Per-serve judging (module docstring). ``court``: ``CourtGeometry``."""

    def __init__(self, court, shuttle_radius_m: float, *, pelvis_min_height_m: float = 0.45,
                 landing_tolerance_m: float = 0.005):  # fmt: skip
        self._court = court
        self._land_z = float(shuttle_radius_m) + float(landing_tolerance_m)
        self._pelvis_min = float(pelvis_min_height_m)
        self.outcomes: dict[int, dict] = {}
        self.fallen = False
        self.falls = 0
        self._phase = _IDLE
        self._serve = -1
        self._hits_seen = 0
        self._prev = None  # (p, v) at the last tick
        self._k, self._contact_t, self._stroke = 0.0, math.nan, "none"
        self._speeds = (math.nan, math.nan)  # racket and exit speed at the first contact (m/s)
        self._net_cleared = self._net_checked = self._fell = False

    # ---- events -------------------------------------------------------------------------------
    def new_serve(self, serve_index: int, k_per_m: float) -> None:
        """A launch: finish the previous serve, then track this one."""
        if self._phase == _RETURNED and self._prev is not None:
            self._finish_by_model()
        elif self._phase == _INCOMING:
            self._record("miss")
        self._serve, self._k = int(serve_index), max(float(k_per_m), 0.0)
        self._phase, self._contact_t, self._stroke = _INCOMING, math.nan, "none"
        self._speeds = (math.nan, math.nan)
        self._net_cleared = self._net_checked = self._fell = False
        self._prev = None  # the shuttle was just teleported to the launch point

    def update(self, p, v, feet_on_floor, other_on_floor: bool, pelvis_z_m: float,
               hit_count: int, hit_t_s: float, hit_side: float, hit_racket_speed_mps: float = -1.0,
               hit_exit_speed_mps: float = -1.0) -> None:  # fmt: skip
        """One judging tick: shuttle p (m), v (m/s); feet (left, right) on the floor; another
        robot body on the floor; pelvis height (m); the racket hits so far, the last one's time
        (s), face (+1 forehand), racket string-bed point speed and shuttle exit speed (m/s)."""
        p, v = tuple(map(float, p)), tuple(map(float, v))
        fallen = pelvis_z_m < self._pelvis_min or bool(other_on_floor)
        if fallen and not self.fallen:
            self.falls += 1
            self._fell = self._fell or self._phase != _IDLE
            if self._phase == _INCOMING:
                self._record("fall")
        self.fallen = fallen
        first = False
        if hit_count > self._hits_seen:
            self._hits_seen = int(hit_count)
            if self._phase == _INCOMING:
                first = True
                self._phase, self._contact_t = _RETURNED, float(hit_t_s)
                self._speeds = (nan_if_none(hit_racket_speed_mps),
                                nan_if_none(hit_exit_speed_mps))  # fmt: skip
                self._stroke = "J" if not any(feet_on_floor) else ("F" if hit_side > 0 else "B")
        if self._phase == _RETURNED and self._prev is not None and not first:
            self._check_net(self._prev[0], p)
        if self._phase != _IDLE and p[2] <= self._land_z:
            self._judge_landing(p[0], p[1])
        self._prev = (p, v)

    # ---- judging ------------------------------------------------------------------------------
    def _record(self, outcome: str, land=(math.nan, math.nan), predicted=False) -> None:
        self.outcomes[self._serve] = {
            "contact_t_s": self._contact_t, "stroke": self._stroke, "outcome": outcome,
            "landing_x_m": float(land[0]), "landing_y_m": float(land[1]), "fell": self._fell,
            "predicted": bool(predicted), "racket_speed_mps": self._speeds[0],
            "exit_speed_mps": self._speeds[1]}  # fmt: skip
        self._phase = _IDLE

    def _judge_landing(self, x, y, predicted=False) -> None:
        if self._phase == _INCOMING:
            self._record("miss", (x, y), predicted)
        else:
            outcome = classify_return(self._net_cleared, (x, y), self._court)
            self._record(outcome.name.lower(), (x, y), predicted)

    def _check_net(self, p_prev, p) -> None:
        if self._net_checked or not (p_prev[0] < 0.0 <= p[0]):
            return
        a = -p_prev[0] / (p[0] - p_prev[0])
        y, z = p_prev[1] + a * (p[1] - p_prev[1]), p_prev[2] + a * (p[2] - p_prev[2])
        self._net_checked = True
        self._net_cleared = z >= self._court.net_height_m and abs(y) <= self._court.net_half_width_m

    def _finish_by_model(self) -> None:
        p, v = self._prev
        for _ in range(int(5.0 / 0.005)):  # at most 5 s of flight, 5 ms RK4 steps
            p1, v1 = rk4_step_xyz(p, v, self._k, 0.005)
            self._check_net(p, p1)
            if p1[2] <= self._land_z:
                a = (p[2] - self._land_z) / max(p[2] - p1[2], 1e-12)
                self._judge_landing(p[0] + a * (p1[0] - p[0]), p[1] + a * (p1[1] - p[1]),
                                    predicted=True)  # fmt: skip
                return
            p, v = p1, v1
        self._record("out" if self._net_cleared else "net", predicted=True)
