"""Whether the floor can hold a planned swing: the zero-moment point (ZMP) and the yaw moment the
swing's own momentum needs, with the stance held still (a fixed-base check, before the swing).

For the robot's momentum about a fixed world point O on the floor (H_O angular, P linear), the
floor's wrench (a force F at the ZMP z on the floor plus a free moment tau_z about the vertical)
satisfies Newton-Euler:

    F = P_dot - m g,     H_O_dot = (c - O) x m g + (z - O) x F + tau_z e_z

so with M = H_O_dot - (c - O) x m g:  z_x = -M_y / F_z, z_y = M_x / F_z,
tau_z = M_z - (z_x F_y - z_y F_x). A swing whose ZMP leaves the planted soles' support polygon
would need a heel, toe or side to lift; one whose tau_z exceeds what the soles' friction can
hold spins them. The balance controller meets both by letting the body sway (its QP keeps the
centre of pressure inside). The striker's stroke planner rejects a swing whose ZMP leaves the
polygon by more than ``StrikerConfig.max_swing_zmp_out_m``; tau_z is logged per serve.
The shuttle's free body shares the robot's model instance; the check leaves it out
(``DrakeBalanceModel.com_state``).

The momentum comes from Drake (``CalcSpatialMomentumInWorldAboutPoint``) at the sampled
postures and joint velocities of the plan, the floating base at rest; the rates are finite
differences of those samples (the plan is C1, its momentum rate piecewise smooth).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hb_drake.control.balance_qp import NUM_BASE_V
from hb_drake.physics.drag import GRAVITY_C_MPS2 as GRAVITY_W_MPS2  # court frame = world frame
# Sample spacing of the check along the plan (s): the momentum rates are finite differences.
SAMPLE_STEP_S = 0.02


@dataclass(frozen=True)
class SwingBalance:
    """The check's result (W frame, SI units).

    Attributes:
        zmp_out_m: the largest signed distance of the ZMP outside the support polygon over the
            window (negative: inside all the time, by that margin at the worst sample).
        yaw_moment_Nm: the largest |tau_z|, the free moment about the vertical.
        t_worst_s: the time of the largest ``zmp_out_m``.
    """

    zmp_out_m: float
    yaw_moment_Nm: float
    t_worst_s: float


def zmp_from_momentum(ts, H_O, P, p_com, mass_kg: float) -> tuple[np.ndarray, np.ndarray]:
    """(ZMP xy (N, 2), free moment tau_z (N,)) from samples at times ``ts`` (N,) of the angular
    momentum about the floor origin H_O (N, 3), the linear momentum P (N, 3) and the CoM p_com
    (N, 3) of a body of ``mass_kg`` (see the module docstring)."""
    ts = np.asarray(ts, float)
    if ts.ndim != 1 or ts.size < 3 or np.any(np.diff(ts) <= 0):
        raise ValueError("ts must be increasing with at least 3 samples")
    H_dot = np.gradient(np.asarray(H_O, float), ts, axis=0)
    F = np.gradient(np.asarray(P, float), ts, axis=0) - mass_kg * GRAVITY_W_MPS2
    M = H_dot - np.cross(np.asarray(p_com, float), mass_kg * GRAVITY_W_MPS2)
    z_x, z_y = -M[:, 1] / F[:, 2], M[:, 0] / F[:, 2]
    tau_z = M[:, 2] - (z_x * F[:, 1] - z_y * F[:, 0])
    return np.column_stack([z_x, z_y]), tau_z


def hull_halfplanes(points_xy) -> tuple[np.ndarray, np.ndarray]:
    """The convex hull of points (k, 2) as ``A p <= b``: (A (m, 2) outward unit normals,
    b (m,)), by scipy's Qhull (as ``hb_drake.kinematics.racket_ik.support_polygon_W`` builds
    the IK's support polygon)."""
    from scipy.spatial import ConvexHull

    xy = np.asarray(points_xy, float)
    if len(np.unique(xy, axis=0)) < 3:
        raise ValueError("a support polygon needs at least 3 distinct points")
    hull = ConvexHull(xy)
    return hull.equations[:, :2], -hull.equations[:, 2]


def outside_distance_m(A, b, p_xy) -> np.ndarray:
    """The signed distance (N,) of points p_xy (N, 2) outside the polygon ``A p <= b`` with
    unit rows of A (:func:`hull_halfplanes`): negative inside, exact there; outside, the
    distance past the farthest edge line, a lower bound."""
    return (np.atleast_2d(p_xy) @ np.asarray(A, float).T - np.asarray(b, float)).max(axis=1)


def swing_balance(model, ctx, q_full, traj, ts, corners_xy) -> SwingBalance:
    """The check over the sample times ``ts`` of the joint plan ``traj`` (a
    ``JointTrajectory``): the robot's positions ``q_full`` with its joints from the plan, the
    base at rest and the joint velocities from the plan; ``corners_xy`` the planted sole
    corners. ``model``: the ``DrakeBalanceModel`` of the plant, whose ``com_state`` gives the
    robot's CoM and momentum without the shuttle. Overwrites the positions and velocities in
    ``ctx``."""
    plant, mass_kg = model.plant, model.mass_kg
    q_idx, v_idx = model.q_idx, model.v_idx[NUM_BASE_V:]
    ts = np.asarray(ts, float)
    Q, Qd = traj.vector_values(ts)
    q = np.array(q_full, float)
    v = np.zeros(plant.num_velocities())
    H, P, C = (np.zeros((ts.size, 3)) for _ in range(3))
    for i in range(ts.size):
        q[q_idx], v[v_idx] = Q[i], Qd[i]
        plant.SetPositions(ctx, q)
        plant.SetVelocities(ctx, v)
        c, cd, L = model.com_state(ctx)
        C[i], P[i] = c, mass_kg * cd
        H[i] = L + np.cross(c, P[i])  # about the world origin
    zmp, tau_z = zmp_from_momentum(ts, H, P, C, mass_kg)
    d = outside_distance_m(*hull_halfplanes(corners_xy), zmp)
    i = int(np.argmax(d))
    return SwingBalance(float(d[i]), float(np.max(np.abs(tau_z))), float(ts[i]))


class SwingSupportCheck:
    """:func:`swing_balance` from a robot state, on a scratch context of ``plant``: the support
    polygon of the feet planted in that state (``DrakeBalanceModel``'s sole corners)."""

    def __init__(self, plant, handles, step_s: float = SAMPLE_STEP_S):
        from hb_drake.control.balance_model import DrakeBalanceModel

        if not step_s > 0.0:
            raise ValueError(f"step_s must be positive, got {step_s}")
        self._plant, self._h, self._step_s = plant, handles, float(step_s)
        self._ctx = plant.CreateDefaultContext()
        self._model = DrakeBalanceModel(plant, handles)

    def __call__(self, x_robot, traj, t0_s: float, t1_s: float) -> SwingBalance | None:
        """The check of ``traj`` over [t0_s, t1_s] from the robot state ``x_robot`` (its
        positions and velocities); None when no foot is planted."""
        plant, ctx = self._plant, self._ctx
        plant.SetPositionsAndVelocities(ctx, self._h.model_instance, x_robot)
        corners = self._model.corners_W(ctx)
        planted = self._model.planted(ctx, corners)
        if not any(planted):
            return None
        corners_xy = np.vstack([k[:, :2] for k, on in zip(corners, planted) if on])
        n = max(3, int(np.ceil((t1_s - t0_s) / self._step_s)) + 1)
        return swing_balance(self._model, ctx, plant.GetPositions(ctx), traj,
                             np.linspace(t0_s, t1_s, n), corners_xy)  # fmt: skip
