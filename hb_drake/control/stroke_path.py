"""The joint path of one stroke and the approach speed it asks for (pure functions).

A stroke's path is one C1 cubic Hermite spline (:class:`JointTrajectory`) through its knots:
the command now, the ready posture at rest (when the swing is *prepared*: it starts from rest
there ``swing_duration_s`` before the hit), the hit state, the follow-through at rest and the
ready posture again. The approach is the path up to ``until_hit_s`` before the hit: its fastest
joint is what the stroke planner's approach-speed gate bounds.
"""

from __future__ import annotations

import numpy as np

from hb_drake.control.strike_plan import JointTrajectory


def stroke_path(t0_s: float, t_hit_s: float, start: tuple, q_ready, hit: tuple, q_follow,
                swing_duration_s: float, follow_through_s: float, recover_s: float,
                prepared: bool) -> JointTrajectory:  # fmt: skip
    """The stroke's path from the command ``start`` = (q (29,), q̇ (29,)) at ``t0_s`` to the
    hit state ``hit`` = (q (29,), q̇ (29,)) at ``t_hit_s``, through the ready posture
    ``q_ready`` (29,) at rest ``swing_duration_s`` before the hit when ``prepared``; then at
    rest at ``q_follow`` (29,) ``follow_through_s`` after the hit and back at ``q_ready``
    ``recover_s`` later. Angles in rad, times in s (absolute)."""
    if prepared and not t0_s < t_hit_s - swing_duration_s:
        raise ValueError(f"a prepared swing needs its start {t_hit_s - swing_duration_s:.3f} s "
                         f"after the path's {t0_s:.3f} s")
    if not t0_s < t_hit_s:
        raise ValueError(f"the hit at {t_hit_s:.3f} s must come after the start {t0_s:.3f} s")
    (q0, qd0), (q_h, qd_h) = start, hit
    Z = np.zeros_like(np.asarray(q_h, float))
    t_f = t_hit_s + follow_through_s
    breaks = [t0_s, t_hit_s, t_f, t_f + recover_s]
    Q = [q0, q_h, q_follow, q_ready]
    Qd = [qd0, qd_h, Z, Z]
    if prepared:
        breaks.insert(1, t_hit_s - swing_duration_s)
        Q.insert(1, q_ready)
        Qd.insert(1, Z)
    return JointTrajectory(breaks, np.column_stack(Q), np.column_stack(Qd))


def approach_speed(traj: JointTrajectory, t0_s: float, t_hit_s: float,
                   until_hit_s: float = 0.1, samples: int = 16) -> tuple[float, int, float]:
    """(the fastest joint speed rad/s, that joint's index, how long before the hit it is
    reached s) of ``traj`` sampled at ``samples`` times from ``t0_s`` to ``until_hit_s`` before
    ``t_hit_s``."""
    ts = np.linspace(t0_s, max(t0_s, t_hit_s - until_hit_s), samples)
    speeds = np.abs(np.array([traj.derivative(t) for t in ts]))
    i_t, i_j = np.unravel_index(int(np.argmax(speeds)), speeds.shape)
    return float(speeds[i_t, i_j]), int(i_j), float(t_hit_s - ts[i_t])
