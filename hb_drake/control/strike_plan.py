"""The model-based striker's plan as an immutable value: the joint trajectory, the sampled
command table and what the plan was made for.

Why immutable: a LeafSystem keeps the plan as abstract state, and Drake copies abstract state
(``copy.deepcopy``) whenever it clones a Context or runs an unrestricted update (50 Hz here).
Every array below is read-only, the diagnostic mapping is a read-only view, and the trajectory
is reachable only through evaluation methods, so sharing one plan object between copies is safe
and the copies cost nothing (``__deepcopy__`` returns the object itself). A new plan is a new
object (``dataclasses.replace`` or the constructor), never an edit.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from hb_drake.models.robot_table import NUM_JOINTS


def frozen_array(a) -> np.ndarray:
    """A read-only float copy of ``a``."""
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def frozen_mapping(d: dict) -> MappingProxyType:
    """A read-only view of a copy of ``d`` whose array values are read-only copies."""
    return MappingProxyType({k: frozen_array(v) if isinstance(v, np.ndarray) else v
                             for k, v in d.items()})  # fmt: skip


def hermite_range(q0, qd0, q1, qd1, duration_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(lowest, highest) position of each joint over one cubic Hermite segment from (q0, qd0)
    to (q1, qd1) in ``duration_s`` (arrays of one shape, rad and rad/s): the end values and the
    segment's interior turning points, where its derivative's quadratic in s in (0, 1) has a
    root. A segment from rest that must end moving winds up against its end velocity by up to
    4/27 of qd1 * duration_s, which is how a swing from a posture near a joint limit passes the
    limit."""
    q0, qd0, q1, qd1 = (np.asarray(a, float) for a in (q0, qd0, q1, qd1))
    T = float(duration_s)
    m0, m1, d = T * qd0, T * qd1, q1 - q0
    # p(s) = q0 + m0 s + (3d - 2m0 - m1) s^2 + (m0 + m1 - 2d) s^3; p'(s) = a s^2 + b s + c
    a, b, c = 3.0 * (m0 + m1 - 2.0 * d), 2.0 * (3.0 * d - 2.0 * m0 - m1), m0
    lo, hi = np.minimum(q0, q1), np.maximum(q0, q1)
    disc = b * b - 4.0 * a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(np.maximum(disc, 0.0))
        quad = np.abs(a) > 1e-12
        cands = [np.where(quad, (-b + root) / (2.0 * a), np.where(np.abs(b) > 1e-12, -c / b, -1.0)),
                 np.where(quad, (-b - root) / (2.0 * a), -1.0)]
    for s in cands:
        ok = (disc >= 0.0) & (s > 0.0) & (s < 1.0)
        s = np.where(ok, s, 0.0)
        p = q0 + s * (m0 + s * ((3.0 * d - 2.0 * m0 - m1) + s * (m0 + m1 - 2.0 * d)))
        lo, hi = np.where(ok, np.minimum(lo, p), lo), np.where(ok, np.maximum(hi, p), hi)
    return lo, hi


def wind_up_bound(q0, qd0, q1, qd1, duration_s: float, lo, hi, iterations: int = 30):
    """The largest a * ``qd1`` (a in [0, 1], per joint) whose cubic Hermite segment from (q0,
    qd0) to (q1, a qd1) stays inside [lo, hi] (0 where even a = 0 does not): by bisection on a,
    the segment's range growing with a past the end velocity's wind-up."""
    a_in, a_out = np.zeros_like(qd1), np.ones_like(qd1)
    for _ in range(iterations):
        a = 0.5 * (a_in + a_out)
        seg_lo, seg_hi = hermite_range(q0, qd0, q1, a * qd1, duration_s)
        inside = (seg_lo >= lo - 1e-9) & (seg_hi <= hi + 1e-9)
        a_in, a_out = np.where(inside, a, a_in), np.where(inside, a_out, a)
    return a_in * qd1


class JointTrajectory:
    """q(t) of the 29 joints (JOINT_NAMES order, rad) as a C1 cubic Hermite spline, read-only.

    Built from knots (``breaks_s`` (K,), ``q`` (29, K), ``qd`` (29, K)); evaluated with Drake's
    ``PiecewisePolynomial`` held privately (its mutating methods are not exposed).
    """

    __slots__ = ("_pp", "_dpp", "_ddpp", "_knots")

    def __init__(self, breaks_s, q_knots, qd_knots):
        self._knots = tuple(frozen_array(a) for a in (breaks_s, q_knots, qd_knots))
        self._pp = PiecewisePolynomial.CubicHermite(list(breaks_s), np.asarray(q_knots, float),
                                                    np.asarray(qd_knots, float))  # fmt: skip
        self._dpp = self._pp.MakeDerivative(1)
        self._ddpp = None  # the second derivative, made on first use

    def __eq__(self, other) -> bool:
        """Equal knots (bit for bit): the same spline."""
        if not isinstance(other, JointTrajectory):
            return NotImplemented
        return all(a.shape == b.shape and a.tobytes() == b.tobytes()
                   for a, b in zip(self._knots, other._knots))  # fmt: skip

    __hash__ = None

    @classmethod
    def rest_to_rest(cls, q0, q1, t0_s: float, t1_s: float) -> JointTrajectory:
        """Rest at ``q0`` at ``t0_s`` to rest at ``q1`` at ``t1_s``."""
        z = np.zeros((len(q0), 2))
        return cls([t0_s, t1_s], np.column_stack([q0, q1]), z)

    def __deepcopy__(self, memo):
        return self

    def __copy__(self):
        return self

    def start_time(self) -> float:
        return self._pp.start_time()

    def end_time(self) -> float:
        return self._pp.end_time()

    def value(self, t_s: float) -> np.ndarray:
        """q(t) (29,), t clamped to the spline's span by Drake."""
        return self._pp.value(t_s)[:, 0]

    def derivative(self, t_s: float) -> np.ndarray:
        """q̇(t) (29,) rad/s (the spline's, also past its end: callers zero it there)."""
        return self._dpp.value(t_s)[:, 0]

    def second_derivative(self, t_s: float) -> np.ndarray:
        """q̈(t) (29,) rad/s^2."""
        if self._ddpp is None:
            self._ddpp = self._pp.MakeDerivative(2)
        return self._ddpp.value(t_s)[:, 0]

    def vector_values(self, ts) -> tuple[np.ndarray, np.ndarray]:
        """(q (N, 29), q̇ (N, 29)) at times ``ts`` (N,) (clamped to the span)."""
        return self._pp.vector_values(ts).T, self._dpp.vector_values(ts).T

    def second_derivative_values(self, ts) -> np.ndarray:
        """q̈ (N, 29) at times ``ts`` (N,)."""
        if self._ddpp is None:
            self._ddpp = self._pp.MakeDerivative(2)
        return self._ddpp.vector_values(ts).T


@dataclass(frozen=True)
class CommandTable:
    """A plan's command sampled at t0_s + k period_s (k = 0 .. N-1): q (N, 29) rad, v (N, 29)
    rad/s and q̈ (N, 29) rad/s^2 (the feedforward's acceleration), read-only."""

    t0_s: float = 0.0
    period_s: float = 1.0
    q: np.ndarray = field(default_factory=lambda: frozen_array(np.zeros((0, NUM_JOINTS))))
    v: np.ndarray = field(default_factory=lambda: frozen_array(np.zeros((0, NUM_JOINTS))))
    vdot: np.ndarray = field(default_factory=lambda: frozen_array(np.zeros((0, NUM_JOINTS))))

    def index(self, t_s: float) -> int | None:
        """The row of tick time ``t_s`` (within 1 ns), else None."""
        k = (t_s - self.t0_s) / self.period_s
        i = int(round(k))
        if 0 <= i < len(self.q) and abs(k - i) * self.period_s < 1e-9:
            return i
        return None

    def lookup(self, t_s: float):
        """(q, v) at a tick time ``t_s`` (within 1 ns), else (None, None)."""
        i = self.index(t_s)
        return (None, None) if i is None else (self.q[i], self.v[i])

    def __deepcopy__(self, memo):
        return self


@dataclass(frozen=True)
class StrikePlan:
    """The striker's plan. Times are absolute sim times (s); vectors in the court frame C = W.

    Attributes:
        traj: q_d(t) of the 29 joints (JOINT_NAMES order), C1 cubic Hermite (read-only).
        t_hit_s: planned hit time (nan when resting).
        p_cross_C_m: the predicted crossing the plan was made for (3,).
        t_cross_s: the predicted crossing time the plan was made for.
        face: "forehand" | "backhand" | "" (resting).
        n_hit_W: planned face normal (3,) at the hit.
        v_racket_W_mps: planned racket-centre velocity (3,) at the hit.
        ik_success: whether the IK met every constraint.
        n_plans: plans made so far in this run (IK solves).
        v_out_C_mps: planned shuttle exit velocity (3,).
        ik_info: read-only diagnostics of the chosen IK solution (errors, face, postures).
        t_planned_s: when the plan was made.
        table: the command ticks (``StrikerController.with_table``).
        swing: whether the plan swings at the shuttle (else it rests at the ready posture).
        p_hit_C_m: the chosen hit point (3,) (nan before the first plan).
        p_target_C_m: the return's landing target (3,) (nan before the first plan).
        serve_number: serves planned for so far in this run, this one included (0: none).
        jump_apex_s: a jump return's apex time (the legs' jump is asked for it; the arm is
            planned on the standing body for the hit point lowered by the jump's rise), nan
            for a standing stroke.
        last_jump_apex_s: the apex of the last serve's jump return before this serve (nan:
            none): the legs are busy until it has landed and stood up.
    """

    traj: JointTrajectory
    t_hit_s: float = float("nan")
    p_cross_C_m: np.ndarray = field(default_factory=lambda: frozen_array(np.full(3, np.nan)))
    t_cross_s: float = float("nan")
    face: str = ""
    n_hit_W: np.ndarray = field(default_factory=lambda: frozen_array(np.full(3, np.nan)))
    v_racket_W_mps: np.ndarray = field(default_factory=lambda: frozen_array(np.full(3, np.nan)))
    ik_success: bool = False
    n_plans: int = 0
    v_out_C_mps: np.ndarray = field(default_factory=lambda: frozen_array(np.full(3, np.nan)))
    ik_info: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    t_planned_s: float = float("-inf")
    table: CommandTable | None = None
    swing: bool = False
    p_hit_C_m: np.ndarray = field(default_factory=lambda: frozen_array(np.full(3, np.nan)))
    p_target_C_m: np.ndarray = field(default_factory=lambda: frozen_array(np.full(3, np.nan)))
    serve_number: int = 0
    jump_apex_s: float = float("nan")
    last_jump_apex_s: float = float("nan")

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray) and v.flags.writeable:
                object.__setattr__(self, f.name, frozen_array(v))
            elif isinstance(v, dict):
                object.__setattr__(self, f.name, frozen_mapping(v))

    def __deepcopy__(self, memo):
        # Immutable (see the module docstring): a copy may share this object.
        return self

    def sample(self, t):
        """(q (29,), v (29,)) of the trajectory at ``t``, or (q (N, 29), v (N, 29)) at times
        (N,); held at rest after the trajectory's end."""
        traj = self.traj
        if np.ndim(t) == 1:
            tt = np.clip(t, traj.start_time(), traj.end_time())
            q, v = traj.vector_values(tt)
            v[np.asarray(t) >= traj.end_time()] = 0.0
            return q, v
        t_end = traj.end_time()
        if t >= t_end:
            return traj.value(t_end), np.zeros(NUM_JOINTS)
        t = max(t, traj.start_time())
        return traj.value(t), traj.derivative(t)

    def reference(self, t_s: float):
        """(q (29,) rad, v (29,) rad/s, vdot (29,) rad/s^2) of the trajectory at ``t_s``: the
        arm plan a whole-body controller tracks (rest outside the span)."""
        q, v = self.sample(t_s)
        traj = self.traj
        inside = traj.start_time() <= t_s < traj.end_time()
        vdot = traj.second_derivative(t_s) if inside else np.zeros(NUM_JOINTS)
        return q, v, vdot

    @property
    def jump_return(self) -> bool:
        """A swing from the air: the legs are asked to jump with their apex at
        ``jump_apex_s``."""
        return self.swing and bool(np.isfinite(self.jump_apex_s))
