"""Leg motion plans shared by footwork and jumps: a time grid of leg joint targets, support
weights and a CoM reference, and the leg inverse kinematics that makes the joint targets.

A :class:`LegPlan` is what the legs' controller plays back: at each grid time the 12 leg joint
targets (JOINT_NAMES order) and their rates, the support weights (left, right; a foot with
weight > 0 is planted, the weights share the CoM's xy target; see BalanceController) and the
CoM reference p, v, a (W). Between grid times it holds the sample at or before t.

Leg IK (:func:`leg_ik`): Newton's method on each leg's 6 joints, the pelvis pose given, to
put each foot body at a wanted pose (position and orientation). Why not Drake's
InverseKinematics (SNOPT): a plan needs one solve per grid time (~60-200), and each 6x6 Newton
solve converges in a few Jacobian evaluations (~0.1 ms each) where an SNOPT program costs
milliseconds to set up; the G1 leg is a 6-DoF chain, so the square Jacobian is invertible away
from the straight knee, which the plans keep clear of.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable

LEG_COLS = (np.arange(0, 6), np.arange(6, 12))  # JOINT_NAMES columns of the left, right leg
KNEE = 3  # the knee's place among each leg's six joints (JOINT_NAMES order)
# leg_ik with the knee at its bound: 1 rad of sole tilt weighs as much as 10 m of position, so
# the foot lands flat where its position cannot be reached.
_SOLE_ORIENTATION_WEIGHT = 10.0
_STALLED_STEP_RAD = 1e-7  # leg_ik stops when no joint moves more than this in an iteration


@dataclass(frozen=True)
class Step:
    """One foot move: ``foot`` 0 = left, 1 = right; lift and land times (s, absolute); the foot
    body origin before and after (W, m)."""

    foot: int
    t_lift_s: float
    t_land_s: float
    p_from_W: np.ndarray
    p_to_W: np.ndarray

    def as_log_dict(self) -> dict:
        return {"foot": "left" if self.foot == 0 else "right", "t_lift_s": self.t_lift_s,
                "t_land_s": self.t_land_s, "from_W_m": [float(x) for x in self.p_from_W],
                "to_W_m": [float(x) for x in self.p_to_W]}  # fmt: skip


@dataclass(frozen=True)
class LegPlan:
    """Leg targets on a time grid (see the module docstring). ``kind`` names the plan
    ("step", "lean", "jump", "return", "stand"); ``t_contact_s`` is the hit time it was planned
    for (nan: none); ``steps`` the foot moves (footwork) and ``events`` named times and numbers
    (a jump's take-off, apex, landing; a lean's offset)."""

    kind: str
    t_s: np.ndarray  # (N,)
    q_legs: np.ndarray  # (N, 12) rad
    v_legs: np.ndarray  # (N, 12) rad/s
    support: np.ndarray  # (N, 2)
    com_p_W: np.ndarray  # (N, 3)
    com_v_W: np.ndarray  # (N, 3)
    com_a_W: np.ndarray  # (N, 3)
    t_contact_s: float = float("nan")
    steps: tuple[Step, ...] = ()
    events: dict = field(default_factory=dict)
    pelvis_pitch_rad: np.ndarray | None = None  # (N,) the planned pelvis pitch (None: upright)
    # A jump's landing: the feet's planned touch-down poses (W; left, right), the CoM (W, m)
    # they were planned around (the standing CoM at planning) and the landing posture's pelvis
    # height over the foot bodies (m); None / nan for other plans.
    landing_X_WF: tuple | None = None
    landing_com_W: np.ndarray | None = None
    landing_pelvis_height_m: float = float("nan")  # the landing posture's pelvis over the feet

    def __deepcopy__(self, memo):  # immutable: shared by Drake's abstract-state clones
        return self

    @property
    def end_s(self) -> float:
        return float(self.t_s[-1])

    def index(self, t_s: float) -> int:
        """The grid sample held at ``t_s`` (the last at or before it, clamped)."""
        return int(np.clip(np.searchsorted(self.t_s, t_s + 1e-9) - 1, 0, len(self.t_s) - 1))

    def summary(self, shift_W=(0.0, 0.0, 0.0)) -> dict:
        """The plan's record for the log (``Legwork.history``): kind, its span and hit time (s),
        the body's planned displacement at the hit ``shift_W`` (m, W), the foot moves and the
        named events."""
        d = {"kind": self.kind, "t_contact_s": self.t_contact_s, "t_start_s": float(self.t_s[0]),
             "t_end_s": self.end_s, "shift_W_m": [float(x) for x in shift_W],
             "steps": [s.as_log_dict() for s in self.steps]}  # fmt: skip
        d.update({k: float(v) for k, v in self.events.items() if v is not None})
        return d

    def pelvis_pitch(self, t_s: float) -> float:
        """The planned pelvis pitch (rad, + leaning forward) at ``t_s`` (0: upright)."""
        if self.pelvis_pitch_rad is None:
            return 0.0
        return float(self.pelvis_pitch_rad[self.index(t_s)])

    def com_reference(self, t_s: float) -> np.ndarray:
        """[p (3), v (3), a (3), active] at ``t_s`` (the BalanceController's com_reference).
        Inactive where the support follows the feet (a landing: touch-down comes when it comes,
        so the controller's standing target, not a timed path, catches the body)."""
        i = self.index(t_s)
        active = 0.0 if np.any(self.support[i] < 0.0) else 1.0
        return np.concatenate([self.com_p_W[i], self.com_v_W[i], self.com_a_W[i], [active]])


def foot_poses(plant, ctx, handles) -> list[RigidTransform]:
    """The two foot bodies' poses in W (left, right)."""
    return [plant.EvalBodyPoseInWorld(ctx, b) for b in handles.feet]


def left_axis_W(X_WP: RigidTransform) -> np.ndarray:
    """The unit horizontal left axis (3,) W of a body pose: its y axis with z removed."""
    y_W = X_WP.rotation().matrix()[:, 1].copy()
    y_W[2] = 0.0
    return y_W / np.linalg.norm(y_W)


def lateral_offset(plant, ctx, handles, p_W) -> tuple[float, np.ndarray]:
    """(y_B m, y_W (3,)): the point ``p_W``'s offset from the pelvis in ``ctx`` along the
    pelvis' horizontal left axis (+ = left of the robot), and that unit axis (W)."""
    X_WP = plant.EvalBodyPoseInWorld(ctx, handles.pelvis)
    y_W = left_axis_W(X_WP)
    return float((np.asarray(p_W, float) - X_WP.translation()) @ y_W), y_W


def feet_heading_rad(X_feet) -> float:
    """The feet's mean heading (rad, about z in W) from their poses (left, right): the
    direction of the sum of their x axes."""
    heading = sum(X.rotation().matrix()[:2, 0] for X in X_feet)
    return float(np.arctan2(heading[1], heading[0]))


def leg_ik(plant, ctx, handles, X_WP: RigidTransform, X_WF_targets, q_seed_legs: np.ndarray,
           iterations: int = 12, tol_m: float = 1e-5,
           knee_min_rad: float | None = None) -> tuple[np.ndarray, float]:  # fmt: skip
    """Leg joints (12,) putting each foot body at ``X_WF_targets`` (left, right) with the pelvis
    at ``X_WP``; ``ctx`` is a scratch plant context (its q is overwritten). ``knee_min_rad``:
    a lower bound on both knees above their joint limit (the feet then fall short of targets
    that need straighter legs). Returns (q_legs, worst residual: position m + orientation rad)."""
    W = plant.world_frame()
    q_idx = handles.joint_position_indices(plant)
    v_idx = handles.joint_velocity_indices(plant)
    plant.SetFreeBodyPose(ctx, handles.pelvis, X_WP)
    q = plant.GetPositions(ctx)
    q[q_idx[:12]] = q_seed_legs
    lo = plant.GetPositionLowerLimits()[q_idx[:12]]
    hi = plant.GetPositionUpperLimits()[q_idx[:12]]
    if knee_min_rad is not None:
        knees = [LEG_COLS[0][KNEE], LEG_COLS[1][KNEE]]
        lo = lo.copy()
        lo[knees] = np.maximum(lo[knees], knee_min_rad)
    worst = 0.0
    for _ in range(iterations):
        plant.SetPositions(ctx, q)
        worst = 0.0
        moved = 0.0  # the iteration's largest joint step (rad)
        for side, (body, X_t) in enumerate(zip(handles.feet, X_WF_targets)):
            X = plant.EvalBodyPoseInWorld(ctx, body)
            aa = AngleAxis((X_t.rotation() @ X.rotation().inverse()).matrix())
            err = np.concatenate([aa.axis() * aa.angle(), X_t.translation() - X.translation()])
            worst = max(worst, float(np.abs(err).max()))
            cols = LEG_COLS[side]
            J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, body.body_frame(),
                                                  np.zeros(3), W, W)[:, v_idx[cols]]  # fmt: skip
            if knee_min_rad is not None and q[q_idx[cols[KNEE]]] <= lo[cols[KNEE]] + 1e-9:
                # The knee at its bound: the other five joints keep the sole's orientation
                # (its rows weighted by _SOLE_ORIENTATION_WEIGHT) and give up on its position.
                J, err = J.copy(), err.copy()
                J[:, KNEE] = 0.0
                J[:3] *= _SOLE_ORIENTATION_WEIGHT
                err[:3] *= _SOLE_ORIENTATION_WEIGHT
            # Damped least squares: the Newton step near a solution, bounded near the limits.
            dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), err)
            dq *= min(1.0, 0.3 / max(float(np.abs(dq).max()), 1e-12))  # a bounded Newton step
            q_new = np.clip(q[q_idx[cols]] + dq, lo[cols], hi[cols])
            moved = max(moved, float(np.abs(q_new - q[q_idx[cols]]).max()))
            q[q_idx[cols]] = q_new
        # Done at the target, or where the bounds stop every joint (a knee at knee_min_rad
        # leaves the foot short of its target for good).
        if worst < tol_m or moved < _STALLED_STEP_RAD:
            break
    return q[q_idx[:12]].copy(), worst


def smoothstep(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic 0 -> 1 on s in [0, 1] with zero rate and curvature at both ends: (y, dy/ds,
    d2y/ds2)."""
    s = np.clip(s, 0.0, 1.0)
    return (10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 - 60 * s**3 + 30 * s**4,
            60 * s - 180 * s**2 + 120 * s**3)  # fmt: skip
