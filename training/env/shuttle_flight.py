"""Shuttles of N worlds: analytic flight, swept string-bed contact, floor and net, per physics step.

Why analytic flight with swept contact, not MuJoCo's fluid model:
  - the flight must be the Drake runtime's exactly (v' = g - k|v|v, k per shuttle). This steps
    the shuttle's law, hb_drake.physics.flight.law_step (the 1 kHz semi-implicit Euler step with
    the drag from the step-start velocity, what both engines do to a free body), so a launch
    flies the same path here as in Drake and in MuJoCo to rounding, and there is no second
    aerodynamics to keep in agreement (MuJoCo's inertia-box fluid model has blunt drag with a
    density/viscosity/box-size parametrisation, plus terms that have to be switched off, and
    its k follows only indirectly).
  - racket contact is the project's shared impact (hb_drake.physics.impact): the MJCF's
    collision bits exclude shuttle-racket pairs in both engines. A swept test of the shuttle's
    path relative to the racket over each physics step, from the racket pose and velocity read
    from sensors at every physics step, cannot tunnel at any speed, whereas a 14 mm sphere
    against a 15 mm thick string bed in discrete contact misses once the relative speed exceeds
    ~43 mm per 1 ms step (43 m/s), and grazes unreliably well below that.
  - it is cheap: a few numpy operations on (N, 3) arrays per physics step.

Per physics step (dt), for every world whose shuttle is in flight:
  1. free flight p0, v0 -> p1, v1 by one step of the law;
  2. racket contact by ``hb_drake.physics.impact.predict_step_hit`` from the racket's pose and
     spatial velocity at the step's start (sensor sample i) and the shuttle's state: the same
     prediction the Drake runtime's RacketImpact makes from its plant state. On a hit the step
     ends at v1 = v_out, p1 = p0 + dt v_out, which is where Drake's discrete plant ends the step
     under RacketImpact's force (see ``impact_force_N``), so both sides agree;
  3. net (plane x = 0, |y| <= half width, centre height within [net bottom, net top + r]): the
     shuttle stops there (net hit); otherwise a crossing is reported with its height;
  4. floor (z <= r): the shuttle stops at the interpolated landing point.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from hb_drake.models.string_bed import StringBedParams
from hb_drake.physics.flight import law_step
from hb_drake.physics.impact import predict_step_hit


@dataclass
class NetGeometry:
    """The net as the plane x = 0 in the court frame (m)."""

    bottom_m: float
    top_m: float
    half_width_m: float


@dataclass
class RacketSamples:
    """Racket kinematics at the physics-step boundaries t_0 ... t_n of one policy step (the
    contact uses sample i for step i; sample n is the state after the policy step).

    Arrays (N, n + 1, ...): origin position p_WR (m), orientation quaternion (wxyz), origin
    velocity v_WR (m/s) and angular velocity w_WR (rad/s), all in the world (= court) frame.
    """

    p_m: np.ndarray
    quat_wxyz: np.ndarray
    v_mps: np.ndarray
    w_radps: np.ndarray


@dataclass
class ShuttleEvents:
    """What happened to each world's shuttle during the last policy step (arrays over worlds).

    A hit, a landing or a net event is recorded once per policy step (the first one). Times are
    world times (s since the world's reset). Positions/velocities in the court frame.
    """

    hit: np.ndarray  # (N,) bool
    hit_time_s: np.ndarray  # (N,)
    hit_p_m: np.ndarray  # (N, 3) shuttle centre at contact
    hit_racket_v_mps: np.ndarray  # (N, 3) velocity of the racket point in contact
    hit_exit_v_mps: np.ndarray  # (N, 3) shuttle velocity after the impact
    hit_in_v_mps: np.ndarray  # (N, 3) shuttle velocity before the impact
    hit_normal: np.ndarray  # (N, 3) face normal toward the side the shuttle came from
    hit_side: np.ndarray  # (N,) +1 forehand face (+z_R), -1 backhand face
    landed: np.ndarray  # (N,) bool
    landing_p_m: np.ndarray  # (N, 3)
    net_hit: np.ndarray  # (N,) bool
    net_crossed: np.ndarray  # (N,) bool: passed the plane x = 0 outside the net
    net_crossing_p_m: np.ndarray  # (N, 3)
    net_crossing_direction: np.ndarray  # (N,) +1 toward the opponent (+x), -1 toward us

    @classmethod
    def empty(cls, n: int) -> "ShuttleEvents":
        out = {}
        for f in fields(cls):
            if f.name in ("hit", "landed", "net_hit", "net_crossed"):
                out[f.name] = np.zeros(n, dtype=bool)
            elif f.name in ("hit_time_s", "hit_side", "net_crossing_direction"):
                out[f.name] = np.zeros(n)
            else:
                out[f.name] = np.zeros((n, 3))
        return cls(**out)

    def clear(self) -> None:
        for f in fields(self):
            getattr(self, f.name)[...] = 0


def quat_to_rotation(q_wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4) (w, x, y, z)."""
    w, x, y, z = np.moveaxis(np.asarray(q_wxyz, dtype=float), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)  # fmt: skip


class ShuttleBatch:
    """Shuttle state of N worlds (court frame) and the per-physics-step update.

    Attributes:
        p_m, v_mps: (N, 3) position and velocity.
        k_per_m: (N,) drag coefficient of each world's current shuttle.
        in_flight: (N,) bool; a shuttle that landed, hit the net or was never served rests.
        hits_this_serve: (N,) int, racket hits since the last serve.
        events: the events of the current policy step (cleared by :meth:`begin_policy_step`).
    """

    def __init__(self, n: int, params: StringBedParams, net: NetGeometry,
                 park_p_m: tuple[float, float, float]):  # fmt: skip
        self.params = params
        self.net = net
        self.park_p_m = np.asarray(park_p_m, dtype=float)
        self.p_m = np.tile(self.park_p_m, (n, 1))
        self.v_mps = np.zeros((n, 3))
        self.k_per_m = np.zeros(n)
        self.in_flight = np.zeros(n, dtype=bool)
        self.hits_this_serve = np.zeros(n, dtype=int)
        self.events = ShuttleEvents.empty(n)
        # Racket proximity filter: only worlds whose shuttle is within reach of the string bed
        # this step run the swept test (a few cm plus what both can travel in one step).
        self._reach_m = params.net_radius_m + params.net_half_thickness_m + params.shuttle_radius_m

    def park(self, ids: np.ndarray) -> None:
        """Put the shuttles of ``ids`` at rest at the park position (off court)."""
        self.p_m[ids] = self.park_p_m
        self.v_mps[ids] = 0.0
        self.in_flight[ids] = False
        self.hits_this_serve[ids] = 0

    def launch(self, ids: np.ndarray, p0_m: np.ndarray, v0_mps: np.ndarray,
               k_per_m: np.ndarray) -> None:  # fmt: skip
        """Start a flight from p0 with v0 in the worlds ``ids`` (a serve): the state at the
        start of the next ``physics_step``, the step boundary the launch is stamped with."""
        self.p_m[ids] = p0_m
        self.v_mps[ids] = v0_mps
        self.k_per_m[ids] = k_per_m
        self.in_flight[ids] = True
        self.hits_this_serve[ids] = 0

    def begin_policy_step(self) -> None:
        self.events.clear()

    def physics_step(self, racket: RacketSamples, i: int, t_s: np.ndarray, dt_s: float) -> None:
        """Advance every in-flight shuttle over physics step i (racket samples i -> i + 1).

        Args:
            racket: the racket samples of this policy step.
            i: index of the physics step within the policy step.
            t_s: (N,) world times at the start of the step (for event times).
            dt_s: physics step (s).
        """
        ids = np.flatnonzero(self.in_flight)
        if ids.size == 0:
            return
        p0, v0 = self.p_m[ids], self.v_mps[ids]
        p1, v1 = law_step(p0, v0, self.k_per_m[ids], dt_s)

        # -- racket: only worlds with the shuttle near the string bed -----------------------
        pr0 = racket.p_m[ids, i]
        vr0 = racket.v_mps[ids, i]
        wr0 = racket.w_radps[ids, i]
        travel = (np.linalg.norm(v0, axis=1) + np.linalg.norm(vr0, axis=1)
                  + np.linalg.norm(wr0, axis=1) * self.params.net_radius_m) * dt_s * 2.0 + 0.01
        near = np.linalg.norm(p0 - pr0, axis=1) <= self._reach_m + travel
        if near.any():
            sel = np.flatnonzero(near)
            R_WR = quat_to_rotation(racket.quat_wxyz[ids[sel], i])
            pred = predict_step_hit(R_WR, pr0[sel], wr0[sel], vr0[sel], p0[sel], v0[sel], dt_s,
                                    self.params)  # fmt: skip
            if pred.hit.any():
                hit = pred.hit
                h = sel[hit]
                wh = ids[h]
                v_out = pred.v_out_W_mps[hit]
                p1[h] = p0[h] + dt_s * v_out
                v1[h] = v_out
                self.hits_this_serve[wh] += 1
                ev = self.events
                first = ~ev.hit[wh]
                wf = wh[first]
                ev.hit[wf] = True
                ev.hit_time_s[wf] = t_s[wf] + pred.s[hit][first] * dt_s
                ev.hit_p_m[wf] = pred.p_WS_m[hit][first]
                ev.hit_racket_v_mps[wf] = pred.v_C_W_mps[hit][first]
                ev.hit_exit_v_mps[wf] = v_out[first]
                ev.hit_in_v_mps[wf] = pred.v_in_W_mps[hit][first]
                ev.hit_normal[wf] = pred.n_W[hit][first]
                ev.hit_side[wf] = pred.side[hit][first]

        # -- net (x = 0) and floor (z = r), whichever comes first ---------------------------
        r = self.params.shuttle_radius_m
        stopped = np.zeros(ids.size, dtype=bool)
        with np.errstate(divide="ignore", invalid="ignore"):
            f_net = np.where(np.signbit(p0[:, 0]) != np.signbit(p1[:, 0]),
                             p0[:, 0] / (p0[:, 0] - p1[:, 0]), np.inf)  # fmt: skip
            f_floor = np.where(p1[:, 2] <= r, (p0[:, 2] - r) / (p0[:, 2] - p1[:, 2]), np.inf)
        f_floor = np.where(np.isfinite(f_floor), np.clip(f_floor, 0.0, 1.0), np.inf)
        cross = np.isfinite(f_net) & (f_net <= f_floor)
        if cross.any():
            c = np.flatnonzero(cross)
            pc = p0[c] + f_net[c, None] * (p1[c] - p0[c])
            in_net = ((np.abs(pc[:, 1]) <= self.net.half_width_m) & (pc[:, 2] >= self.net.bottom_m)
                      & (pc[:, 2] <= self.net.top_m + r))  # fmt: skip
            ev = self.events
            wc = ids[c]
            direction = np.sign(p1[c, 0] - p0[c, 0])
            ev.net_hit[wc[in_net]] = True
            ev.net_crossed[wc[~in_net]] = True
            ev.net_crossing_p_m[wc] = pc
            ev.net_crossing_direction[wc] = direction
            stop = c[in_net]
            # A shuttle caught by the net stays on its side of the plane, at rest.
            p1[stop] = pc[in_net] - 1e-6 * direction[in_net, None] * np.array([1.0, 0.0, 0.0])
            v1[stop] = 0.0
            stopped[stop] = True
        land = np.isfinite(f_floor) & ~stopped
        if land.any():
            g = np.flatnonzero(land)
            pl = p0[g] + f_floor[g, None] * (p1[g] - p0[g])
            pl[:, 2] = r
            p1[g] = pl
            v1[g] = 0.0
            stopped[g] = True
            self.events.landed[ids[g]] = True
            self.events.landing_p_m[ids[g]] = pl
        self.p_m[ids] = p1
        self.v_mps[ids] = v1
        self.in_flight[ids[stopped]] = False
