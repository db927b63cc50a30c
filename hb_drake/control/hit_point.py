"""Where along the predicted flight to hit: candidate hit points the standing robot can reach.

The predicted crossing of the striker's plane is tried first (``StrikerController``) when its
height is inside ``hit_height_range_m``. When no swing reaches it, or it is out of that range
(a high serve crossing at 2.1-3.0 m descends into reach later), the shuttle estimate is flown
(the fitted drag) to the crossing time plus each offset of ``striker.hit_search_s`` (spacing
``hit_search_step_s``), and the points inside the standing reachable set are tried, deepest
inside first (the reach margin), then nearest the crossing; each is then planned in full
(face, IK, the aim's predicted landing, the gates), the first that swings is kept — or, with
``striker.hit_choose_by_aim``, the swing whose predicted landing is nearest the return target,
trying later points only while that miss is above ``aim_tolerance_m``. With jumps on, a high
ball's jump candidates (:meth:`HitPointSearch.jump_candidates`: out of the standing reach, in
that of the body risen by the jump) are tried before these. The reachable
set is the analytic verification's standing map (``hb_drake.verification.reachability``: the
whole-body racket IK with the feet planted, on a grid in the robot frame B, trilinearly
interpolated; inside = indicator >= 0.5), so the striker and the verification read one map. The
diagram builder loads it (``hb_drake.diagrams.rally_build.standing_reach_indicator``, from the
verification's disk cache, keyed on the robot alone; computing it when missing takes minutes,
once) and hands it in.
"""

from __future__ import annotations

import numpy as np

from hb_drake.control import strike_planning as sp

MAX_EXTRA_CANDIDATES = 3  # points along the flight tried after the crossing (IK cost bound)
# The jump's search grid (s): a ~0.09 m rise opens 15-25 ms of a descending high serve's
# flight (4-6 m/s down) that the standing set does not cover; the standing grid's 50 ms misses it.
JUMP_SEARCH_STEP_S = 0.01


def in_height_range(striker_cfg, p_C) -> bool:
    """Whether a point's height is inside ``striker.hit_height_range_m``."""
    lo, hi = striker_cfg.hit_height_range_m
    return bool(lo <= p_C[2] <= hi)


def swing_fits(striker_cfg, t_s: float, t_hit_s: float) -> bool:
    """Whether a third of the swing still fits between ``t_s`` and the commanded hit for a
    shuttle at its point at ``t_hit_s`` (the plan commands it ``timing_lead_s`` earlier)."""
    c = striker_cfg
    return bool(t_hit_s - c.timing_lead_s - t_s >= c.swing_duration_s / 3.0 + 1e-3)


def hit_candidates(striker_cfg, search, t_s: float, t_cross_s: float, p_cross_C_m,
                   shuttle_estimate, k_per_m: float, incoming_velocity) -> list:  # fmt: skip
    """[(t_hit_s, p_hit_C_m (3,), v_in_C_mps (3,)), ...] to try, best first (t_hit_s the
    shuttle's time at the point; the plan commands its hit ``timing_lead_s`` before it): the
    predicted crossing when its height is in range and the swing fits (:func:`swing_fits`),
    then (``search`` not None, an estimate given) the points along the flight of
    :meth:`HitPointSearch.candidates`. ``incoming_velocity(t_s, t_cross_s, estimate, k)``
    gives the shuttle velocity at the crossing."""
    c = striker_cfg
    out = []
    if in_height_range(c, p_cross_C_m) and swing_fits(c, t_s, t_cross_s):
        out.append((t_cross_s, np.asarray(p_cross_C_m, float),
                    incoming_velocity(t_s, t_cross_s, shuttle_estimate, k_per_m)))
    if search is not None and shuttle_estimate is not None:
        out += search.candidates(t_s, t_cross_s, shuttle_estimate, k_per_m)
    return out


def hit_search_enabled(striker_cfg) -> bool:
    """Whether ``striker.hit_search_s`` / ``hit_search_step_s`` span more than the crossing."""
    lo, hi = striker_cfg.hit_search_s
    return striker_cfg.hit_search_step_s > 0.0 and not lo == hi == 0.0


class HitPointSearch:
    """Candidate hit points along a predicted flight (see the module docstring).

    Args:
        striker_cfg: ``HbConfig.striker``.
        base_xy_m, base_yaw_rad: the robot's stance in C (frame B's placement).
        indicator: p_B (N, 3) -> (N,) reachability in [0, 1].
    """

    def __init__(self, striker_cfg, base_xy_m, base_yaw_rad: float, indicator):
        self._cfg = striker_cfg
        lo, hi = striker_cfg.hit_search_s
        step = striker_cfg.hit_search_step_s
        n_lo, n_hi = int(np.floor(-lo / step + 1e-9)), int(np.floor(hi / step + 1e-9))
        offs = [k * step for k in range(-n_lo, n_hi + 1) if k != 0]
        self.offsets_s = np.array(sorted(offs, key=abs))
        self._base = np.asarray(base_xy_m, float)
        self._yaw = float(base_yaw_rad)
        self._indicator = indicator

    @classmethod
    def from_config(cls, config, indicator=None):
        """The search for ``config``, or None when ``hit_search_s`` holds only the crossing.

        Raises:
            ValueError: the search is configured but no reachability ``indicator`` is given.
        """
        c = config.striker
        if not hit_search_enabled(c):
            return None
        if indicator is None:
            raise ValueError("striker.hit_search_s needs the standing reachability indicator "
                             "(hb_drake.diagrams.rally_build.standing_reach_indicator)")
        return cls(c, config.robot.base_xy_m, config.robot.base_yaw_rad, indicator)

    def at_stance(self, base_xy_m, base_yaw_rad: float) -> "HitPointSearch":
        """The same search with frame B at another stance (the feet moved: a jump's landing)."""
        return HitPointSearch(self._cfg, base_xy_m, base_yaw_rad, self._indicator)

    def to_B(self, p_C) -> np.ndarray:
        """Court-frame points (N, 3) in the robot frame B."""
        c, s = np.cos(self._yaw), np.sin(self._yaw)
        d = np.atleast_2d(p_C) - np.array([self._base[0], self._base[1], 0.0])
        return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]])

    def reach(self, p_C) -> np.ndarray:
        """Indicator (N,) of court-frame points."""
        return self._indicator(self.to_B(p_C))

    def jump_candidates(self, t_s: float, t_cross_s: float, shuttle_estimate, k_per_m: float,
                        rise_m: float, min_lead_s: float) -> list:  # fmt: skip
        """[(t_hit_s, p_hit_C_m - rise (3,), v_in_C_mps (3,)), ...] best first, at most
        ``MAX_EXTRA_CANDIDATES``: flight points every ``JUMP_SEARCH_STEP_S`` over
        ``hit_search_s`` that the standing robot cannot reach (above ``hit_height_range_m`` or
        outside the standing set) but a body risen by ``rise_m`` can (the point lowered by the
        rise inside both), at least ``min_lead_s`` ahead (a jump's crouch and push); deepest
        inside first, then nearest the crossing. The points are handed back lowered: the arm
        is planned on the standing body."""
        c = self._cfg
        est = np.asarray(shuttle_estimate, float)
        if est[6] <= 0.5 or not np.all(np.isfinite(est[:6])):
            return []
        lift = np.array([0.0, 0.0, float(rise_m)])
        pts = []
        lo, hi = c.hit_search_s
        for d in np.arange(lo, hi + 1e-9, JUMP_SEARCH_STEP_S):
            t_hit = t_cross_s + float(d)
            if t_hit - t_s < min_lead_s or not swing_fits(c, t_s, t_hit):
                continue
            p, v = sp.fly(est[:3], est[3:6], k_per_m, t_hit - t_s, 0.025)
            if in_height_range(c, p - lift):
                pts.append((t_hit, p, v, abs(d)))
        if not pts:
            return []
        p_all = np.array([p for _, p, _, _ in pts])
        r_stand, r_risen = self.reach(p_all), self.reach(p_all - lift)
        # Out of the standing robot's reach: above its height range or outside its set.
        stand = [in_height_range(c, p) and r >= 0.5 for p, r in zip(p_all, r_stand)]
        inside = [i for i in range(len(pts)) if r_risen[i] >= 0.5 and not stand[i]]
        order = sorted(inside, key=lambda i: (-r_risen[i], pts[i][3]))
        return [(pts[i][0], pts[i][1] - lift, pts[i][2]) for i in order[:MAX_EXTRA_CANDIDATES]]

    def candidates(self, t_s: float, t_cross_s: float, shuttle_estimate, k_per_m: float):
        """[(t_hit_s, p_hit_C_m (3,), v_in_C_mps (3,)), ...] best first, at most
        ``MAX_EXTRA_CANDIDATES``: flight points at the offsets that are reachable in time
        (t_hit_s the shuttle's time there, kept where :func:`swing_fits`)."""
        c = self._cfg
        est = np.asarray(shuttle_estimate, float)
        if est[6] <= 0.5 or not np.all(np.isfinite(est[:6])):
            return []
        pts = []
        for d in self.offsets_s:
            t_hit = t_cross_s + d
            if not swing_fits(c, t_s, t_hit):
                continue  # too late to swing there
            p, v = sp.fly(est[:3], est[3:6], k_per_m, t_hit - t_s, 0.025)
            if c.hit_height_range_m[0] <= p[2] <= c.hit_height_range_m[1]:
                pts.append((t_hit, p, v, abs(d)))
        if not pts:
            return []
        r = self.reach(np.array([p for _, p, _, _ in pts]))
        inside = [i for i in range(len(pts)) if r[i] >= 0.5]
        order = sorted(inside, key=lambda i: (-r[i], pts[i][3]))
        return [pts[i][:3] for i in order[:MAX_EXTRA_CANDIDATES]]
